"""Tuning accuracy, literally as the paper writes it:

    Acc_t = clip_[0,1]( 1 - |F_s - F_t| / |F_s - F_n| )

F_s: detected striking frequency; F_t: the target note's frequency; F_n: the instrument's note
adjacent to the target on the side of F_s (the next higher note when F_s > F_t, the next lower
when F_s < F_t). Acc_t = 0 when nothing is detected or F_s = F_n; Acc_t = 1 when F_s = F_t.
At the ends of the instrument, where the target has no neighbour on F_s's side, F_n mirrors
the neighbour on the other side (same interval in cents), so an out-of-range miss still scores
by the instrument's own step size.
"""

from __future__ import annotations

import math


def adjacent_frequency(target_hz: float, detected_hz: float, instrument_hz: tuple[float, ...]) -> float:
    """F_n: the instrument's neighbour of the target on the side of the detection."""
    freqs = sorted(instrument_hz)
    i = min(range(len(freqs)), key=lambda k: abs(freqs[k] - target_hz))
    if detected_hz >= target_hz:
        return freqs[i + 1] if i + 1 < len(freqs) else target_hz * target_hz / freqs[i - 1]
    return freqs[i - 1] if i > 0 else target_hz * target_hz / freqs[i + 1]


def tuning_accuracy(detected_hz: float | None, target_hz: float, instrument_hz: tuple[float, ...]) -> float:
    """Acc_t in [0, 1]; `detected_hz` None (or non-finite) means nothing was detected."""
    if detected_hz is None or not math.isfinite(detected_hz) or detected_hz <= 0:
        return 0.0
    if detected_hz == target_hz:
        return 1.0
    neighbour = adjacent_frequency(target_hz, detected_hz, instrument_hz)
    if detected_hz == neighbour:
        return 0.0
    return min(1.0, max(0.0, 1.0 - abs(detected_hz - target_hz) / abs(detected_hz - neighbour)))
