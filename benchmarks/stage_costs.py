"""Unit costs for benchmarks/cost_model.py from a run's own stage times.

A `make repro` log (`copolicy.repro`'s `Stage 'NAME' finished: ran in S s` lines) gives each stage's
wall time; divided by the stage's work (benchmarks/cost_model.py's `stage_work`: episodes, scenes,
training steps, trials over workers) it is a unit cost that already holds everything the stage did
(start-up, data loading, validation, checkpoints, DVC's hashing), so `train_overhead` is 0 and the
file stands alone (do not merge it with a benchmark's). A policy trained or evaluated by several
stages gets the mean. Training stages are costed under `--variant`, which names how they ran
(`bf16/foreach/1 thread, side by side`: two one-thread runs sharing two cores). Run:
`.venv/bin/python -m benchmarks.stage_costs --log ~/.cache/copolicy/logs/repro-<commit>.log
--cpu "AMD EPYC, 2 cores, AVX512-BF16" --measured "2026-12-20 (E-054)" --variant "bf16/foreach/1 thread, side by side"
--out benchmarks/costs/<name>.json`.
"""

from __future__ import annotations

import argparse
import statistics
from collections import defaultdict
from pathlib import Path

from benchmarks.cost_model import PER_ITEM_KEYS, Work, stage_work
from copolicy.params import load_params
from copolicy.publish_report import stage_times
from copolicy.stage_deps import dvc_stages
from infra.atomic import atomic_write_json


def unit_costs(work: list[Work], seconds: dict[str, float], variant: str) -> dict:
    """The cost model's unit-cost dict from `seconds` (stage -> wall s) and each stage's `work`."""
    per_unit: dict[str, list[float]] = defaultdict(list)
    for item in work:
        if item.stage in seconds and item.count:
            per_unit[item.unit].append(seconds[item.stage] * max(1, item.parallel) / item.count)
    units: dict = {"train_overhead": 0.0, "seconds_per_step": {}, "trial_s": {}, "run_s": {}}
    for unit, values in sorted(per_unit.items()):
        kind, _, name = unit.partition(":")
        mean = statistics.fmean(values)
        if kind == "step":
            units["seconds_per_step"][name] = {variant: mean}
        elif kind == "trial":
            units["trial_s"][name] = mean
        elif kind == "run":
            units["run_s"][name] = mean
        else:
            units[PER_ITEM_KEYS[kind]] = mean
    return units


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--log", type=Path, required=True, help="the run's `make repro` log")
    parser.add_argument("--params", type=Path, default=Path("params.yaml"))
    parser.add_argument("--profile", default=None, help="the profile the run used (default: the params file's)")
    parser.add_argument("--variant", required=True, help="how the training stages ran, e.g. 'bf16/foreach/1 thread, side by side'")
    parser.add_argument("--cpu", required=True, help="the machine, as `lscpu` names it")
    parser.add_argument("--measured", required=True, help="date and experiment ID")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    seconds = {t.stage: t.seconds for t in stage_times(args.log.read_text().splitlines()) if t.how == "ran" and t.seconds}
    if not seconds:
        parser.error(f"{args.log}: no `Stage '...' finished: ran in S s` lines (a `make repro` log is expected)")
    params = load_params(args.params, args.profile)
    units = unit_costs(stage_work(params, dvc_stages(args.params.resolve().parent)), seconds, args.variant)
    atomic_write_json(
        args.out, {"cpu": args.cpu, "measured": args.measured, "sources": {"all": f"stage times of {args.log.name}"}, **units}
    )
    print(f"stage_costs: {len(seconds)} stage times -> {args.out}")


if __name__ == "__main__":
    main()
