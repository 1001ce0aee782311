"""The paper's co-creation claims measured on a study, and the expert-consistency check.

A clip's score is the mean of all its ratings (every rater, every axis of its kind). Conditions
are "<policy>|<planner>|<kind>", and each (planner, session) plan is performed by every policy,
so differences are paired on what is compared:

- *anchoring helps*: anchored − unanchored for the same policy and session (the paper: F-Qwen
  above Qwen-vl for every policy), per policy and pooled over policies;
- *GMP above a baseline*: GMP − baseline on the same plan (planner, session);
- *consistency*: a policy performing a plan cannot be rated above the scripted expert performing
  the same plan cleanly — on the plans that both struck without a miss, policy − expert must not be
  above zero (the CI's lower bound ≤ 0). A panel that rewards something outside the plan (timing,
  dynamics, extra notes) fails it.

Each difference's 95 % CI resamples the pairs (bootstrap); the rows carry their rating source.
"""

from __future__ import annotations

import numpy as np

from cocreation.controls import CONTROL_PREFIX

EXPERT = "expert"


def clip_scores(ratings: list[dict], condition_of: dict[str, str], session_of: dict[str, str]) -> dict[tuple[str, str, str], float]:
    """(policy, planner, session) -> the mean of the clip's ratings."""
    sums: dict[tuple[str, str, str], list[float]] = {}
    for r in ratings:
        policy, planner, _ = condition_of[r["clip_id"]].split("|")
        sums.setdefault((policy, planner, session_of[r["clip_id"]]), []).append(r["score"])
    return {k: float(np.mean(sorted(v))) for k, v in sums.items()}  # sorted: the same sum whatever order the study stored


def _difference(pairs: list[tuple[float, float]], n_boot: int, seed: int) -> tuple[float, tuple[float, float]]:
    d = np.array([a - b for a, b in pairs], dtype=np.float64)
    boots = d[np.random.default_rng(seed).integers(0, len(d), (n_boot, len(d)))].mean(axis=1)
    return float(d.mean()), (float(np.quantile(boots, 0.025)), float(np.quantile(boots, 0.975)))


def _row(claim: str, paper: str, pairs: list[tuple[float, float]], source: str, n_boot: int, seed: int) -> dict | None:
    if len(pairs) < 2:
        return None
    mean, ci = _difference(pairs, n_boot, seed)
    return {"claim": claim, "paper": paper, "mean": mean, "ci95": list(ci), "n_pairs": len(pairs), "source": source}


def cocreation_claims(
    scores: dict[tuple[str, str, str], float],
    clean: dict[tuple[str, str, str], bool],
    labels: dict[str, str],
    source: str,
    n_boot: int,
    seed: int = 0,
) -> dict:
    """{"claims": rows for the report's claims table, "consistency": per policy vs the expert}.
    `clean[(policy, planner, session)]`: every response note of that performance struck cleanly."""
    policies = sorted({p for p, _, _ in scores if not p.startswith(CONTROL_PREFIX)})
    sessions = sorted({s for _, _, s in scores})
    rows = []
    anchored_pairs = []
    for policy in [p for p in policies if p != EXPERT]:
        pairs = [
            (scores[(policy, "anchored", s)], scores[(policy, "unanchored", s)])
            for s in sessions
            if (policy, "anchored", s) in scores and (policy, "unanchored", s) in scores
        ]
        anchored_pairs += pairs
        if policy == "gmp":
            rows.append(
                _row(
                    "Anchored planner rated above the unanchored one (GMP performing)",
                    "74.8 vs 61.6 (semantic)",
                    pairs,
                    source,
                    n_boot,
                    seed,
                )
            )
    rows.append(
        _row(
            "Anchored planner rated above the unanchored one (every policy)",
            "+3.5 to +13.3 % per policy",
            anchored_pairs,
            source,
            n_boot,
            seed,
        )
    )
    plans = sorted({(q, s) for _, q, s in scores})
    for baseline in [p for p in policies if p not in ("gmp", EXPERT)]:
        pairs = [
            (scores[("gmp", q, s)], scores[(baseline, q, s)]) for q, s in plans if ("gmp", q, s) in scores and (baseline, q, s) in scores
        ]
        rows.append(
            _row(
                f"GMP's performances rated above {labels.get(baseline, baseline)}'s (same plans)",
                "74.8 vs 61.6 (DP, semantic)",
                pairs,
                source,
                n_boot,
                seed,
            )
        )
    consistency = []
    for policy in [p for p in policies if p != EXPERT]:
        pairs = [
            (scores[(policy, q, s)], scores[(EXPERT, q, s)])
            for q, s in plans
            if clean.get((policy, q, s)) and clean.get((EXPERT, q, s)) and (policy, q, s) in scores and (EXPERT, q, s) in scores
        ]
        if len(pairs) >= 2:
            mean, ci = _difference(pairs, n_boot, seed)
            consistency.append({"policy": policy, "mean": mean, "ci95": list(ci), "n_pairs": len(pairs), "passed": ci[0] <= 0.0})
    return {"claims": [r for r in rows if r is not None], "consistency": consistency}
