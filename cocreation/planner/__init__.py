"""Semantic planning: Parse (instruction + seed + observation -> structured plan Z_t) and the
constrained variation f_plan (Z_t, seed, constraints -> robot response N^r)."""
