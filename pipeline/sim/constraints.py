"""The constraint vector c_t: what the robot may play right now.

Layout (float32, length CONSTRAINT_DIM = 8 * 5 + 3 = 43):
  for each tube slot i in 0..7 (slots past the rack's tube count are all zero):
    [5*i + 0] present          1 if slot i holds a tube
    [5*i + 1] reachable_left   1 if the left arm can strike it head-on
    [5*i + 2] reachable_right  1 if the right arm can strike it head-on
    [5*i + 3] occluded         1 if a panel blocks it
    [5*i + 4] vibrating        1 if it is still swinging/ringing (residual vibration)
  [40] hand_left, [41] hand_right   one-hot of the arm assigned to the next note
  [42] tempo_limit_bpm              fastest single-arm repetition rate the operator sustains (BPM)
"""

from __future__ import annotations

import numpy as np

from pipeline.sim.config import MAX_TUBES

TUBE_FIELDS = ("present", "reachable_left", "reachable_right", "occluded", "vibrating")
CONSTRAINT_DIM = MAX_TUBES * len(TUBE_FIELDS) + 3


def constraint_names() -> list[str]:
    """Name of every entry of c, e.g. 'tube3.occluded', in layout order."""
    names = [f"tube{i}.{f}" for i in range(MAX_TUBES) for f in TUBE_FIELDS]
    return names + ["hand_left", "hand_right", "tempo_limit_bpm"]


def estimate_constraints(
    n_tubes: int,
    reachable: dict[str, list[bool]],
    occluded: tuple[int, ...],
    vibrating: tuple[int, ...],
    hand: str,
    tempo_limit_bpm: float,
) -> np.ndarray:
    """Build c (CONSTRAINT_DIM,) float32.

    Reads simulator ground truth, not pixels: reachability comes from the operator's IK in the
    true scene, occlusion and vibration from the scene's randomisation record. A perception-based
    estimator can replace this function behind the same signature and layout.
    """
    if not 0 < n_tubes <= MAX_TUBES:
        raise ValueError(f"n_tubes must be in 1..{MAX_TUBES}, got {n_tubes}")
    if hand not in ("left", "right"):
        raise ValueError(f"hand must be 'left' or 'right', got {hand!r}")
    c = np.zeros(CONSTRAINT_DIM, dtype=np.float32)
    k = len(TUBE_FIELDS)
    for i in range(n_tubes):
        c[k * i : k * (i + 1)] = (1.0, reachable["left"][i], reachable["right"][i], i in occluded, i in vibrating)
    c[MAX_TUBES * k + (0 if hand == "left" else 1)] = 1.0
    c[-1] = tempo_limit_bpm
    return c
