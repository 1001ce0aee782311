"""E-060, step 2: a panel scores the cached control features (`controls.py`) under a listener
variant, and the study's validity checks are read off its ratings.

  .venv/bin/python docs/experiments/e060/score.py runs/e060/features-sel-strike.json [--variant NAME ...]

A variant changes one thing of `cocreation.listeners` for this process only; "as-is" is the
listener of the checkout, on the features as `controls.py` cached them: E-060's own caches were
made before its change (the raw-distance novelty); a cache made at E-060's commit or later carries
the chance-corrected novelty, so there "as-is" and "novelty-chance-0.6-0.4" agree. The panel is the study's (10 listeners, panel seed 0), each clip's noise
drawn from (panel seed, listener, clip) as `rate_study` does.
"""

import argparse
import hashlib
import json
from collections.abc import Callable
from pathlib import Path

import numpy as np

from cocreation import listeners
from cocreation.controls import CONTROL_PREFIX
from cocreation.features import COPY_MARGIN, chance_distance
from cocreation.planner.variation import _edit_distance
from cocreation.validity import checks, control_cells


def _gated_on_time(rhythm_at: float) -> Callable[[dict], float]:
    """The answer gate with a fourth factor: an answer is in time (`rhythm` full at `rhythm_at`)."""
    plain = listeners.answer_gate

    def gate(feats: dict[str, float]) -> float:
        base = (plain(feats) - listeners.GATE_FLOOR) / (1.0 - listeners.GATE_FLOOR)
        return listeners.GATE_FLOOR + (1.0 - listeners.GATE_FLOOR) * base * min(1.0, feats["rhythm"] / rhythm_at)

    return gate


def _chance_novelty(peak: float, half_width: float) -> Callable[[dict], dict]:
    """Novelty on the edit distance relative to chance, r = d / E[d of a random line]: a tent
    peaked at r = `peak`, zero at |r - peak| >= `half_width` (r = 1: no more related than chance)."""

    def recompute(clip: dict) -> dict:
        feats = dict(clip["features"])
        robot = sorted((float(t), n) for t, n in clip["heard"])
        inst = clip["brief"]["instrument"]
        seed = [inst.index(n) for n in clip["brief"]["seed_notes"] if n in inst]
        if not robot or not seed:
            return feats
        steps = [inst.index(n) for _, n in robot]
        r = _edit_distance(tuple(seed), tuple(steps[: len(seed)])) / max(chance_distance(tuple(seed), len(steps), len(inst)), 1e-9)
        copy = feats["copy"]
        feats["novelty"] = float(max(0.0, 1.0 - abs(r - peak) / half_width)) * min(1.0, (1.0 - copy) / COPY_MARGIN)
        return feats

    return recompute


VARIANTS: dict[str, dict] = {
    "as-is": {},
    "gate-rhythm-0.5": {"answer_gate": _gated_on_time(0.5)},
    "gate-rhythm-0.3": {"answer_gate": _gated_on_time(0.3)},
    "novelty-axis-rhythm": {"AXIS_WEIGHTS": {**listeners.AXIS_WEIGHTS, "novelty": {"novelty": 0.7, "variety": 0.1, "rhythm": 0.2}}},
    "novelty-axis-motif": {"AXIS_WEIGHTS": {**listeners.AXIS_WEIGHTS, "novelty": {"novelty": 0.7, "variety": 0.1, "motif": 0.2}}},
    "novelty-chance-0.6-0.4": {"features": _chance_novelty(0.6, 0.4)},
    "novelty-chance-0.6-0.5": {"features": _chance_novelty(0.6, 0.5)},
    "novelty-chance-0.7-0.3": {"features": _chance_novelty(0.7, 0.3)},
}


def ratings_of(clips: list[dict], recompute=None, raters: int = 10, panel_seed: int = 0) -> tuple[list[dict], dict[str, str]]:
    """Every listener's ratings of every clip (features recomputed by `recompute` when given), and
    the condition of each clip id."""
    panel = listeners.make_panel(raters, panel_seed)
    rows, condition_of = [], {}
    for clip in clips:
        clip_id = f"{clip['set']}|{clip['session']}|{clip['planner']}|{clip['control']}"
        condition_of[clip_id] = f"{CONTROL_PREFIX}{clip['control']}|{clip['planner']}|{clip['kind']}"
        salt = int(hashlib.sha256(clip_id.encode()).hexdigest()[:12], 16)
        for listener in panel:
            rng = np.random.default_rng([panel_seed, int(listener.rater_id.split("-")[1]), salt])
            feats = recompute(clip) if recompute is not None else clip["features"]
            for axis, score in listener.rate(feats, clip["kind"], rng).items():
                rows.append({"clip_id": clip_id, "axis": axis, "score": score})
    return rows, condition_of


def score(clips: list[dict], variant: str) -> dict:
    """{variant, passed, failing checks, cells} of the panel under `variant`."""
    changes = {k: v for k, v in VARIANTS[variant].items() if k != "features"}
    saved = {name: getattr(listeners, name) for name in changes}
    try:
        for name, value in changes.items():
            setattr(listeners, name, value)
        rows, condition_of = ratings_of(clips, VARIANTS[variant].get("features"))
    finally:
        for name, value in saved.items():
            setattr(listeners, name, value)
    cells = control_cells(rows, condition_of, 2000, 0)
    results = checks(cells)
    return {
        "variant": variant,
        "passed": sum(c.passed for c in results),
        "checks": len(results),
        "failing": [f"{c.name} ({c.detail})" for c in results if not c.passed],
        "cells": {f"{c.control}/{c.group}": round(c.mean, 1) for c in cells.values()},
    }


def main() -> None:
    """Score the cached features under each variant asked for (all by default) and print the checks."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("features")
    parser.add_argument("--variant", nargs="*", default=list(VARIANTS))
    parser.add_argument("--out")
    args = parser.parse_args()
    data = json.loads(Path(args.features).read_text())
    results = [score(data["clips"], v) for v in args.variant]
    for r in results:
        print(f"{r['variant']}: {r['passed']}/{r['checks']} checks; failing: {r['failing'] or 'none'}")
        print("   ", {k: v for k, v in r["cells"].items() if k.split("/")[0] in ("planned_clean", "off_beat", "flail", "echo")})
    if args.out:
        with open(args.out, "w") as handle:
            json.dump({"features": args.features, "hearing": data["hearing"], "sets": data["sets"], "results": results}, handle, indent=1)


if __name__ == "__main__":
    main()
