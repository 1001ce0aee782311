"""Aggregation of ratings: per condition × axis mean with a bootstrap 95% CI (no trimming: every
rating is kept, as in the paper) and inter-rater agreement (Krippendorff's alpha)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from cocreation.ratings.study import KEY_FILE, RATINGS_FILE, read_table


@dataclass(frozen=True)
class CellSummary:
    """One (condition, axis) cell of the ratings: mean with its 95% CI and the numbers of ratings, clips and
    raters."""

    condition: str
    axis: str
    mean: float
    ci_low: float
    ci_high: float
    n_ratings: int
    n_clips: int
    n_raters: int


def bootstrap_mean_ci(values: np.ndarray, n_boot: int = 2000, seed: int = 0, level: float = 0.95) -> tuple[float, float, float]:
    """(mean, low, high): percentile bootstrap over the individual ratings. The values are sorted
    first, so the result depends on the ratings alone, not on the order a study's secret
    permutation stored them in (the same study rebuilt gives the same CIs)."""
    values = np.sort(np.asarray(values, dtype=np.float64))
    if len(values) == 0:
        raise ValueError("bootstrap of an empty sample")
    rng = np.random.default_rng(seed)
    means = values[rng.integers(0, len(values), (n_boot, len(values)))].mean(axis=1)
    alpha = (1.0 - level) / 2.0
    return float(values.mean()), float(np.quantile(means, alpha)), float(np.quantile(means, 1.0 - alpha))


def summarize(root, n_boot: int = 2000, seed: int = 0) -> list[CellSummary]:
    """Join ratings with the key and summarise every condition × axis cell."""
    ratings = read_table(root, RATINGS_FILE).to_pylist()
    condition_of = {r["clip_id"]: r["condition"] for r in read_table(root, KEY_FILE).to_pylist()}
    cells: dict[tuple[str, str], list[dict]] = {}
    for r in ratings:
        cells.setdefault((condition_of[r["clip_id"]], r["axis"]), []).append(r)
    out = []
    for (condition, axis), rows in sorted(cells.items()):
        mean, low, high = bootstrap_mean_ci(np.array([r["score"] for r in rows]), n_boot, seed)
        out.append(
            CellSummary(condition, axis, mean, low, high, len(rows), len({r["clip_id"] for r in rows}), len({r["rater_id"] for r in rows}))
        )
    return out


def krippendorff_alpha(data: np.ndarray, metric: str = "interval") -> float:
    """Krippendorff's alpha for a (raters, units) array with NaN for missing values.

    alpha = 1 - D_o / D_e over pairable values (units rated by at least two raters), with the
    squared-difference (interval) or mismatch (nominal) distance.
    """
    data = np.asarray(data, dtype=np.float64)
    units = [col[~np.isnan(col)] for col in data.T]
    units = [u for u in units if len(u) >= 2]
    if not units:
        raise ValueError("Krippendorff's alpha needs at least one unit rated twice")

    def distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        if metric == "interval":
            return (a - b) ** 2
        if metric == "nominal":
            return (a != b).astype(np.float64)
        raise ValueError(f"metric must be 'interval' or 'nominal', got {metric!r}")

    n = sum(len(u) for u in units)
    observed = sum(distance(u[:, None], u[None, :]).sum() / (len(u) - 1) for u in units) / n
    pooled = np.concatenate(units)
    expected = distance(pooled[:, None], pooled[None, :]).sum() / (n * (n - 1))
    return 1.0 if expected == 0 else float(1.0 - observed / expected)


PROXY_PREFIX = "proxy:"  # ratings from computational listeners carry source "proxy:<panel>"


def is_human(row: dict) -> bool:
    """Whether a rating row came from a person (not a proxy listener)."""
    return not row["source"].startswith(PROXY_PREFIX)


def agreement_per_axis(root, human: bool | None = None) -> dict[str, float]:
    """Interval alpha per axis, raters × clips; `human` True / False: the human or the
    computational raters alone (the two are never pooled in a report), None: every rating."""
    ratings = [r for r in read_table(root, RATINGS_FILE).to_pylist() if human is None or is_human(r) == human]
    out = {}
    for axis in sorted({r["axis"] for r in ratings}):
        rows = [r for r in ratings if r["axis"] == axis]
        raters = sorted({r["rater_id"] for r in rows})
        clips = sorted({r["clip_id"] for r in rows})
        grid = np.full((len(raters), len(clips)), np.nan)
        for r in rows:
            grid[raters.index(r["rater_id"]), clips.index(r["clip_id"])] = r["score"]
        out[axis] = krippendorff_alpha(grid)
    return out


def rater_screen(root, reference: str, anchor: str) -> list[dict]:
    """Post-screening of each human rater (BS.1534 practice): their mean score on the hidden
    reference's clips (conditions starting with `reference`) against the low anchor's (`anchor`);
    a rater who does not score the reference above the anchor is flagged, never dropped."""
    condition_of = {r["clip_id"]: r["condition"] for r in read_table(root, KEY_FILE).to_pylist()}
    out = []
    ratings = [r for r in read_table(root, RATINGS_FILE).to_pylist() if is_human(r)]
    for rater in sorted({r["rater_id"] for r in ratings}):
        mine = [r for r in ratings if r["rater_id"] == rater]
        ref = [r["score"] for r in mine if condition_of[r["clip_id"]].startswith(reference)]
        low = [r["score"] for r in mine if condition_of[r["clip_id"]].startswith(anchor)]
        if ref and low:
            out.append(
                {
                    "rater_id": rater,
                    "reference": float(np.mean(ref)),
                    "anchor": float(np.mean(low)),
                    "passed": bool(np.mean(ref) > np.mean(low)),
                }
            )
    return out
