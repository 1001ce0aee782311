"""Uncertainty about a *method*: training seeds and scenes resampled together.

A method's striking accuracy varies with the scene and with the training run. A bootstrap that
resamples trials alone treats one training run as the method and understates the spread. Here
the trials of a method form a matrix (training seed x scene; every seed runs the same scenes of
a suite), and each resample draws seeds with replacement and, independently, scenes with
replacement: the two-level (hierarchical) bootstrap, the analogue of rliable's stratified
bootstrap over runs (Agarwal et al., NeurIPS 2021).

Method differences are paired on the scenes (both methods ran the same scenes) but not on the
seeds: seed 0 of one method and seed 0 of another are unrelated training runs, so each
method's seeds are resampled on their own. The probability of improvement P(A > B) is the
chance that a random training run of A scores above a random run of B on a random scene (ties
count one half), as rliable defines it per task. `resolving_design` turns the measured
variance components into the seeds and scenes a difference of the measured size would need.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from evaluation.trial_row import TrialRow

Z_95, Z_POWER_80 = 1.959964, 0.841621  # two-sided 95 % and 80 % power quantiles of N(0, 1)


@dataclass(frozen=True)
class SeedScene:
    """One method's trials as (seeds, scenes) matrices of Acc_a and Acc_t (each in [0, 1]).

    `seeds` are the training seeds (row order); `scenes` the trial indices (column order);
    the scripted expert and other deterministic controllers have one row (`seeds` = (None,))."""

    seeds: tuple[int | None, ...]
    scenes: tuple[int, ...]
    acc_a: np.ndarray  # (k, m)
    acc_t: np.ndarray  # (k, m)

    @property
    def acc(self) -> np.ndarray:
        """(k, m) per-trial Acc_a x Acc_t."""
        return self.acc_a * self.acc_t

    def restrict(self, scenes: tuple[int, ...]) -> SeedScene:
        """The same seeds on the listed scenes only (in that order)."""
        where = {s: j for j, s in enumerate(self.scenes)}
        cols = [where[s] for s in scenes]
        return SeedScene(self.seeds, tuple(scenes), self.acc_a[:, cols], self.acc_t[:, cols])


def seed_scene(rows: Sequence[TrialRow]) -> SeedScene:
    """The (training seed x scene) matrix of the trials (`training_seed` x `trial`; one row of
    None for a scripted controller). Every seed must have run the same scenes: a seed missing a
    scene is an error naming both."""
    if not rows:
        raise ValueError("no trials")
    seeds = tuple(sorted({r.training_seed for r in rows}, key=lambda s: (s is None, s)))
    scenes = tuple(sorted({r.trial for r in rows}))
    k, m = len(seeds), len(scenes)
    row_of, col_of = {s: i for i, s in enumerate(seeds)}, {t: j for j, t in enumerate(scenes)}
    acc_a, acc_t = np.full((k, m), np.nan), np.full((k, m), np.nan)
    for r in rows:
        i, j = row_of[r.training_seed], col_of[r.trial]
        acc_a[i, j], acc_t[i, j] = r.acc_a, r.acc_t
    missing = np.argwhere(np.isnan(acc_a))
    if len(missing):
        i, j = missing[0]
        raise ValueError(
            f"training seed {seeds[i]} has no trial {scenes[j]} ({len(missing)} (seed, scene) cells missing): "
            "every seed of a method must run the same scenes"
        )
    return SeedScene(seeds, scenes, acc_a, acc_t)


def _indices(rng: np.random.Generator, n_boot: int, n: int) -> np.ndarray:
    return rng.integers(0, n, (n_boot, n))


def _resampled(x: np.ndarray, seeds: np.ndarray | None, scenes: np.ndarray | None) -> np.ndarray:
    """(B,) means of x (k, m) over resampled rows (B, k) and columns (B, m); None keeps that axis."""
    if seeds is not None:
        x = x[seeds]  # (B, k, m)
    else:
        x = np.broadcast_to(x, (len(scenes), *x.shape))
    if scenes is not None:
        x = np.take_along_axis(x, scenes[:, None, :], axis=2)
    return x.mean(axis=(1, 2))


@dataclass(frozen=True)
class Estimate:
    """A point value, its 95 % percentile CI, and the bootstrap variance (for `resolving_design`)."""

    mean: float
    ci95: tuple[float, float]
    var: float

    def as_dict(self) -> dict:
        """The estimate as JSON values: mean and 95% CI."""
        return {"mean": self.mean, "ci95": list(self.ci95)}


def _estimate(value: float, boots: np.ndarray) -> Estimate:
    return Estimate(float(value), (float(np.quantile(boots, 0.025)), float(np.quantile(boots, 0.975))), float(np.var(boots)))


def _acc(a_mean: np.ndarray | float, t_mean: np.ndarray | float) -> np.ndarray | float:
    return a_mean * t_mean  # the paper's Acc: product of the two means


def method_summary(data: SeedScene, n_boot: int = 2000, seed: int = 0) -> dict:
    """Acc_a, Acc_t, Acc (product of means) and the mean of per-trial products, each with a CI
    that resamples training seeds and scenes; `per_seed` lists each seed's own values (its
    scenes' means); `seed_variance` says whether the CI could include seed variance (>= 2 seeds)."""
    rng = np.random.default_rng(seed)
    k, m = data.acc_a.shape
    rows = _indices(rng, n_boot, k) if k > 1 else None
    cols = _indices(rng, n_boot, m)
    a_b, t_b = _resampled(data.acc_a, rows, cols), _resampled(data.acc_t, rows, cols)
    p_b = _resampled(data.acc, rows, cols)
    a, t = data.acc_a.mean(), data.acc_t.mean()
    return {
        "n_seeds": k,
        "n_scenes": m,
        "n": k * m,
        "seed_variance": k > 1,
        "acc_a": _estimate(a, a_b).as_dict(),
        "acc_t": _estimate(t, t_b).as_dict(),
        "acc": _estimate(_acc(a, t), _acc(a_b, t_b)).as_dict(),
        "acc_trial_mean": _estimate(data.acc.mean(), p_b).as_dict(),
        "per_seed": [
            {"seed": s, "acc_a": float(data.acc_a[i].mean()), "acc": float(_acc(data.acc_a[i].mean(), data.acc_t[i].mean()))}
            for i, s in enumerate(data.seeds)
        ],
    }


def _common(a: SeedScene, b: SeedScene) -> tuple[SeedScene, SeedScene]:
    shared = tuple(sorted(set(a.scenes) & set(b.scenes)))
    if not shared:
        raise ValueError("the two methods share no scene")
    return a.restrict(shared), b.restrict(shared)


def _difference_boots(
    a: SeedScene, b: SeedScene, rng: np.random.Generator, n_boot: int, resample_seeds: bool, resample_scenes: bool
) -> np.ndarray:
    """(B,) Acc(a) - Acc(b) over resamples: scenes shared (paired), each method's seeds on their own."""
    (ka, m), kb = a.acc_a.shape, b.acc_a.shape[0]
    cols = _indices(rng, n_boot, m) if resample_scenes else None
    rows_a = _indices(rng, n_boot, ka) if resample_seeds and ka > 1 else None
    rows_b = _indices(rng, n_boot, kb) if resample_seeds and kb > 1 else None
    if cols is None and rows_a is None and rows_b is None:
        return np.full(n_boot, _acc(a.acc_a.mean(), a.acc_t.mean()) - _acc(b.acc_a.mean(), b.acc_t.mean()))
    if cols is None:  # seeds only: every resample keeps all scenes
        cols = np.broadcast_to(np.arange(m), (n_boot, m))
    return _acc(_resampled(a.acc_a, rows_a, cols), _resampled(a.acc_t, rows_a, cols)) - _acc(
        _resampled(b.acc_a, rows_b, cols), _resampled(b.acc_t, rows_b, cols)
    )


def probability_of_improvement(a: SeedScene, b: SeedScene) -> float:
    """P(X_a > X_b) + P(X_a = X_b) / 2 for per-trial Acc of a random seed of each method on the
    same random scene (scenes both ran)."""
    a, b = _common(a, b)
    xa, xb = a.acc[:, None, :], b.acc[None, :, :]  # (ka, 1, m), (1, kb, m)
    return float(((xa > xb) + 0.5 * (xa == xb)).mean())


def _poi_boots(a: SeedScene, b: SeedScene, rng: np.random.Generator, n_boot: int) -> np.ndarray:
    (ka, m), kb = a.acc.shape, b.acc.shape[0]
    cols = _indices(rng, n_boot, m)
    out = np.empty(n_boot)
    for i in range(n_boot):
        ra = rng.integers(0, ka, ka) if ka > 1 else np.arange(ka)
        rb = rng.integers(0, kb, kb) if kb > 1 else np.arange(kb)
        xa, xb = a.acc[ra][:, None, cols[i]], b.acc[rb][None, :, cols[i]]
        out[i] = ((xa > xb) + 0.5 * (xa == xb)).mean()
    return out


def paired_difference(a: SeedScene, b: SeedScene, n_boot: int = 2000, seed: int = 0) -> dict:
    """Acc(a) - Acc(b) on the scenes both ran, CI from the two-level bootstrap; the variance
    components (seeds alone, scenes alone) for `resolving_design`; P(a > b) with its CI."""
    a, b = _common(a, b)
    rng = np.random.default_rng(seed)
    value = _acc(a.acc_a.mean(), a.acc_t.mean()) - _acc(b.acc_a.mean(), b.acc_t.mean())
    both = _estimate(value, _difference_boots(a, b, rng, n_boot, True, True))
    seeds_only = float(np.var(_difference_boots(a, b, rng, n_boot, True, False)))
    scenes_only = float(np.var(_difference_boots(a, b, rng, n_boot, False, True)))
    poi = _estimate(probability_of_improvement(a, b), _poi_boots(a, b, rng, min(n_boot, 500)))
    return {
        **both.as_dict(),
        "n_scenes": a.acc.shape[1],
        "seeds_a": list(a.seeds),
        "seeds_b": list(b.seeds),
        "n_pairs": a.acc.shape[1] * min(a.acc.shape[0], b.acc.shape[0]),
        "seed_variance": a.acc.shape[0] > 1 or b.acc.shape[0] > 1,
        "var_seeds": seeds_only,
        "var_scenes": scenes_only,
        "p_improvement": poi.as_dict(),
        "resolves_at": resolving_design(value, seeds_only, scenes_only, min(a.acc.shape[0], b.acc.shape[0]), a.acc.shape[1]),
    }


def resolving_design(
    delta: float, var_seeds: float, var_scenes: float, seeds: int, scenes: int, max_seeds: int = 100, max_scenes: int = 100_000
) -> dict:
    """How many training seeds (per method) and scenes would put a true difference of `delta` outside
    zero's 95 % CI with 80 % power, from the variance of the estimate measured with `seeds` seeds
    and `scenes` scenes: Var(k, m) ~ var_seeds x seeds / k + var_scenes x scenes / m.

    Returns `resolved_now` (the current CI would already exclude zero at 80 % power), `seeds_at_scenes`
    (k needed at the current m; None if no k <= max_seeds suffices), `scenes_at_seeds` (m needed at the
    current k; None if impossible because the seed term alone is too large) and `seeds_at_5x_scenes`.
    A seed term measured from one seed (var_seeds 0) is unknown: `seed_term_known` False."""
    target = (abs(delta) / (Z_95 + Z_POWER_80)) ** 2  # the variance the estimate must reach
    seed_term, scene_term = var_seeds * seeds, var_scenes * scenes

    def var(k: float, m: float) -> float:
        return seed_term / k + scene_term / m

    def seeds_needed(m: float) -> int | None:
        if delta == 0 or scene_term / m >= target:
            return None
        k = seed_term / (target - scene_term / m) if seed_term > 0 else 1.0
        return max(1, math.ceil(k)) if k <= max_seeds else None

    scenes_at_seeds = None
    if delta != 0 and seed_term / seeds < target:
        m = scene_term / (target - seed_term / seeds) if scene_term > 0 else 1.0
        scenes_at_seeds = max(1, math.ceil(m)) if m <= max_scenes else None
    return {
        "delta": float(delta),
        "resolved_now": bool(delta != 0 and var(seeds, scenes) <= target),
        "seed_term_known": var_seeds > 0,
        "seeds_at_scenes": seeds_needed(scenes),
        "scenes": scenes,
        "scenes_at_seeds": scenes_at_seeds,
        "seeds": seeds,
        "seeds_at_5x_scenes": seeds_needed(5 * scenes),
    }


def verdict(ci95: tuple[float, float] | list[float], direction: int = 1) -> str:
    """ "reproduces" if the CI lies on the claimed side of zero (`direction` +1: a > b), "does not
    reproduce" if it lies on the other side, else "unresolved at this n"."""
    low, high = (direction * c for c in ci95)
    low, high = min(low, high), max(low, high)
    if low > 0:
        return "reproduces"
    if high < 0:
        return "does not reproduce"
    return "unresolved at this n"
