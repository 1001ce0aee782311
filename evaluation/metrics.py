"""Striking metrics over one run's trials, with percentile-bootstrap 95% CIs (resampling trials).

Acc_a: mean action success; Acc_t: mean tuning accuracy; Acc: Acc_a x Acc_t as the paper
computes it (product of the two means), and the mean of the per-trial products; Freq:
1 / median post-command latency (s) of one policy call.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence

import numpy as np

from evaluation.errors import LABELS
from evaluation.trial_row import TrialRow


def _ci(stat, columns: list[np.ndarray], n_boot: int, seed: int) -> tuple[float, float, float]:
    n = len(columns[0])
    value = float(stat(*columns))
    if n < 2:
        return value, value, value
    idx = np.random.default_rng(seed).integers(0, n, (n_boot, n))
    boots = np.array([stat(*(c[i] for c in columns)) for i in idx])
    return value, float(np.quantile(boots, 0.025)), float(np.quantile(boots, 0.975))


def _cell(value: tuple[float, float, float]) -> dict:
    return {"mean": value[0], "ci95": [value[1], value[2]]}


def trial_breakdown(rows: Sequence[TrialRow]) -> dict:
    """What the trials' outcomes were, without intervals: n, error labels, failure reasons,
    realised strike modes, Acc_a per realised mode, median |timing error| of the clean strikes."""
    if not rows:
        raise ValueError("no trials to summarise")
    labels = Counter(r.label for r in rows)
    modes = Counter(r.realised_mode for r in rows)
    success_by_mode = {m: float(np.mean([r.acc_a for r in rows if r.realised_mode == m])) for m in modes}
    timing = np.array([r.timing_error_s for r in rows if r.acc_a > 0], dtype=np.float64)
    return {
        "n": len(rows),
        "labels": {k: labels.get(k, 0) for k in LABELS},
        "reasons": dict(Counter(r.reason for r in rows).most_common()),
        "realised_modes": dict(sorted(modes.items())),
        "acc_a_by_realised_mode": dict(sorted(success_by_mode.items())),
        "median_abs_timing_error_s": float(np.median(np.abs(timing))) if len(timing) else None,
    }


def striking_metrics(rows: Sequence[TrialRow], n_boot: int = 2000, seed: int = 0) -> dict:
    """Summary of the trials (Acc_a, Acc_t, Acc with 95% CIs and `trial_breakdown`), CIs
    resampling trials (one run's uncertainty; `evaluation.seed_stats` adds training seeds)."""
    breakdown = trial_breakdown(rows)
    a = np.array([r.acc_a for r in rows], dtype=np.float64)
    t = np.array([r.acc_t for r in rows], dtype=np.float64)
    return {
        "n": breakdown["n"],
        "acc_a": _cell(_ci(np.mean, [a], n_boot, seed)),
        "acc_t": _cell(_ci(np.mean, [t], n_boot, seed + 1)),
        "acc": _cell(_ci(lambda x, y: x.mean() * y.mean(), [a, t], n_boot, seed + 2)),
        "acc_trial_mean": _cell(_ci(lambda x, y: (x * y).mean(), [a, t], n_boot, seed + 3)),
        **{k: v for k, v in breakdown.items() if k != "n"},
    }


def latency_summary(latencies_s: list[float], threads: int) -> dict:
    """Freq and the latency distribution of one controller's calls (s in, ms out): median, p90, Freq = 1 / median
    (Hz), every sample."""
    x = np.asarray(latencies_s, dtype=np.float64)
    median = float(np.median(x))
    return {
        "calls": len(x),
        "threads": threads,
        "median_ms": median * 1e3,
        "p90_ms": float(np.percentile(x, 90)) * 1e3,
        "freq_hz": 1.0 / median,
        "samples_ms": [float(v) * 1e3 for v in x],
    }
