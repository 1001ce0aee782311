"""Does the panel rank the validity controls (`cocreation.controls`) as a listener must?

Ratings of each control are pooled over planners and sessions (n = sessions x planners x raters
per axis group); "answer" is intent (semantic) and complementarity (concerto) together. Checks,
each on bootstrap 95% CIs of the mean (non-overlapping = the lower bound of the better control
above the upper bound of the worse):

- on answer and on coherence: planned_clean > off_beat > each of {flail, monotone, wrong_key} > silence;
- on novelty: echo below every other control that plays (silence plays nothing);
- bands on every axis group (means): silence <= 5, flail <= 30, monotone <= 35.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from cocreation.controls import CONTROL_PREFIX, CONTROLS

AXIS_GROUPS = {"intent": "answer", "complementarity": "answer", "novelty": "novelty", "coherence": "coherence"}
BANDS = {"silence": 5.0, "flail": 30.0, "monotone": 35.0}
MIDDLE = ("flail", "monotone", "wrong_key")


@dataclass(frozen=True)
class ControlCell:
    """One validity control's rating in a check group: mean with its 95% CI and n."""

    control: str
    group: str  # answer | novelty | coherence
    mean: float
    ci_low: float
    ci_high: float
    n_ratings: int


@dataclass(frozen=True)
class Check:
    """One validity check of the panel: its name, whether it passed, and the numbers behind it."""

    name: str
    passed: bool
    detail: str


def control_cells(ratings: list[dict], condition_of: dict[str, str], n_boot: int, seed: int) -> dict[tuple[str, str], ControlCell]:
    """(control, axis group) -> pooled cell, from rating rows {clip_id, axis, score} and the study key."""
    from cocreation.ratings.aggregate import bootstrap_mean_ci

    scores: dict[tuple[str, str], list[float]] = {}
    for r in ratings:
        policy = condition_of[r["clip_id"]].split("|")[0]
        if policy.startswith(CONTROL_PREFIX):
            scores.setdefault((policy[len(CONTROL_PREFIX) :], AXIS_GROUPS[r["axis"]]), []).append(r["score"])
    cells = {}
    for (control, group), values in scores.items():
        mean, low, high = bootstrap_mean_ci(np.array(values), n_boot, seed)
        cells[(control, group)] = ControlCell(control, group, mean, low, high, len(values))
    return cells


def _above(cells, better: str, worse: str, group: str) -> Check:
    a, b = cells[(better, group)], cells[(worse, group)]
    return Check(
        f"{group}: {better} > {worse}",
        a.ci_low > b.ci_high,
        f"{a.mean:.1f} [{a.ci_low:.1f}, {a.ci_high:.1f}] vs {b.mean:.1f} [{b.ci_low:.1f}, {b.ci_high:.1f}]",
    )


def checks(cells: dict[tuple[str, str], ControlCell]) -> list[Check]:
    """Every ordering and band check whose controls are present in `cells`."""
    present = {c for c, _ in cells}
    out = []
    for group in ("answer", "coherence"):
        pairs = [("planned_clean", "off_beat")] + [("off_beat", m) for m in MIDDLE] + [(m, "silence") for m in MIDDLE]
        out += [_above(cells, a, b, group) for a, b in pairs if {a, b} <= present]
    if "echo" in present:
        out += [_above(cells, c, "echo", "novelty") for c in CONTROLS if c not in ("echo", "silence") and c in present]
    for control, limit in BANDS.items():
        for group in ("answer", "novelty", "coherence"):
            if (control, group) in cells:
                cell = cells[(control, group)]
                out.append(
                    Check(
                        f"{group}: {control} <= {limit:g}", cell.mean <= limit, f"{cell.mean:.1f} [{cell.ci_low:.1f}, {cell.ci_high:.1f}]"
                    )
                )
    return out


def validity_summary(ratings: list[dict], condition_of: dict[str, str], n_boot: int, seed: int) -> dict:
    """JSON-ready {cells, checks, passed} for summary.json (empty when the study has no controls)."""
    cells = control_cells(ratings, condition_of, n_boot, seed)
    if not cells:
        return {"cells": [], "checks": [], "passed": None}
    results = checks(cells)
    order = {c: i for i, c in enumerate(CONTROLS)}
    return {
        "cells": [asdict(c) for c in sorted(cells.values(), key=lambda c: (order[c.control], c.group))],
        "checks": [asdict(c) for c in results],
        "passed": all(c.passed for c in results),
    }
