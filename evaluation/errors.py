"""Error labels of a failed trial, from simulator ground truth (paper: semantic, perceptual
localisation and execution failures are inspected separately).

E_sem  the action does not realise the plan's symbols: the wrong arm struck first, a tube two or
       more slots from the target was struck first, or the planned arm never approached the
       rack (it stayed > `approach_m` from every tube).
E_vis  the plan was followed but the target was mislocalised: an adjacent tube was struck first,
       or the planned arm came within `approach_m` of the rack without touching the target.
E_exec the target was struck first but the strike failed: muted, outside the audible impulse
       band, struck twice, another tube touched, or the frame / an occluder hit.
A successful trial is labelled "none".
"""

from __future__ import annotations

from pipeline.sim.outcome import StrikeOutcome

LABELS = ("none", "E_sem", "E_vis", "E_exec")


def error_label(outcome: StrikeOutcome, target_tube: int, planned_arm: str, min_rack_distance_m: float, approach_m: float = 0.06) -> str:
    """`min_rack_distance_m`: closest approach (m) of the planned arm's mallet surface to any tube."""
    if outcome.success:
        return "none"
    if outcome.first_tube == -1:
        return "E_vis" if min_rack_distance_m <= approach_m else "E_sem"
    if outcome.arm != planned_arm:
        return "E_sem"
    if outcome.first_tube == target_tube:
        return "E_exec"
    return "E_vis" if abs(outcome.first_tube - target_tube) == 1 else "E_sem"
