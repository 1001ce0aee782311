"""Joint-space keyframe trajectories sampled at the control rate."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Keyframe:
    """Reach joints `q` (6,) rad at time `t_s`; the segment ending here is `interp`."""

    t_s: float
    q: np.ndarray
    interp: str = "minjerk"  # "minjerk" (smooth, zero end velocity) or "linear" (constant speed)


def _blend(u: np.ndarray, interp: str) -> np.ndarray:
    if interp == "linear":
        return u
    return u**3 * (10.0 - 15.0 * u + 6.0 * u**2)


def sample(keyframes: list[Keyframe], times_s: np.ndarray) -> np.ndarray:
    """Joint positions (T, 6) at `times_s`; holds the first/last keyframe outside their span."""
    times_s = np.asarray(times_s, dtype=np.float64)
    out = np.empty((len(times_s), len(keyframes[0].q)))
    out[:] = keyframes[0].q
    for prev, nxt in zip(keyframes[:-1], keyframes[1:]):
        span = nxt.t_s - prev.t_s
        if span <= 0:
            raise ValueError(f"keyframes must have increasing times, got {prev.t_s} then {nxt.t_s}")
        mask = times_s >= prev.t_s
        u = np.clip((times_s[mask] - prev.t_s) / span, 0.0, 1.0)
        out[mask] = prev.q + _blend(u, nxt.interp)[:, None] * (nxt.q - prev.q)
    return out
