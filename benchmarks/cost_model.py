"""What a profile costs on this machine class: every DVC stage's work, times measured unit costs.

The work comes from the params and dvc.yaml (the stages DVC would run, templates resolved): a
collection shard is episodes, `build` episodes, `perception` scenes, a training stage steps of
its policy, an evaluation stage trials of its policy (every seed its checkpoints train with, every
suite of its row), the other stages one run each. The unit costs come from JSON files (merged
left to right) that the benchmarks and measured stage times write:

    {"cpu": "...", "measured": "2026-12-19, ...",
     "collect_s_per_episode": 0.3, "build_s_per_episode": 0.7, "perception_s_per_scene": 0.02,
     "seconds_per_step": {"gmp": {"fp32/foreach": 0.8}, ...},      # benchmarks/train_step.py --json
     "train_overhead": 0.1,          # validation, checkpoints and data loading, a share of the steps' time
     "trial_s": {"expert": 1.2, "gmp": 1.3, ...},                   # one closed-loop trial, one process
     "run_s": {"anchors": 300, "cocreate": 900, ...}}               # stages costed as a whole

Trials spread over `evaluate.workers` processes. Prints one row per stage (seconds, or `?` where
a unit cost is missing), the sum per stage group, the stage-summed total (`dvc repro`, one stage at
a time) and the wall time of `make repro` on `--cores` cores: `copolicy.repro`'s own order replayed
with these stage times (a training stage on `train.threads` cores, every other stage on all of
them). Training on one core beside another run is its own unit cost (a `--variant` such as
`bf16/foreach/1 thread, side by side`). Run:
`.venv/bin/python benchmarks/cost_model.py --units benchmarks/costs/<cpu>.json [--profile default] [--variant fp32/foreach] [--cores 2]`.
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from copolicy.params import ProjectParams, load_params
from copolicy.repro import PlannedStage, plan, stage_cores, startable
from copolicy.stage_deps import ROOT, Stage, dvc_stages
from evaluation.scenarios import load_suite
from training.registry import policy_spec


@dataclass(frozen=True)
class Work:
    """One stage's work: `count` units of kind `unit` (e.g. 1000 `step:gmp`, 100 `trial:gmp`)."""

    stage: str
    unit: str
    count: float
    parallel: int = 1  # processes sharing the work


def _item(stage: Stage, flag: str) -> str:
    words = stage.cmd.split()
    return words[words.index(flag) + 1]


def _suite_trials(params: ProjectParams, suite: str) -> int:
    limited = load_suite(suite).limited(params.evaluate.max_trials_per_group)
    return sum(group.trials for group in limited.groups)


def _collect(params: ProjectParams, stage: Stage) -> list[Work]:
    return [Work(stage.address, "collect_episode", params.collect.episodes / len(params.collect.shards))]


def _build(params: ProjectParams, stage: Stage) -> list[Work]:
    return [Work(stage.address, "build_episode", params.collect.episodes)]


def _perception(params: ProjectParams, stage: Stage) -> list[Work]:
    return [Work(stage.address, "perception_scene", params.perception.scenes)]


def _train(params: ProjectParams, stage: Stage) -> list[Work]:
    return [Work(stage.address, f"step:{_item(stage, '--policy')}", params.train.steps)]


def _evaluate_row(params: ProjectParams, stage: Stage) -> list[Work]:
    name = _item(stage, "--row")
    if name == "expert":
        suites, seeds, policy = params.scenario_suites, (0,), "expert"
    else:
        row = params.evaluation_rows[name]
        suites, policy = row.suites, row.policy
        seeds = params.train_matrix.seeds_of(policy_spec(policy).trained_as)
    trials = sum(_suite_trials(params, suite) for suite in suites) * len(seeds)
    return [Work(stage.address, f"trial:{policy}", trials, params.evaluate.workers)]


def _evaluate_scaling(params: ProjectParams, stage: Stage) -> list[Work]:
    policy = Path(_item(stage, "--checkpoint")).name.rsplit("-", 1)[0]
    return [Work(stage.address, f"trial:{policy}", _suite_trials(params, params.data_scaling.suite), params.evaluate.workers)]


def _whole(params: ProjectParams, stage: Stage) -> list[Work]:
    return [Work(stage.address, f"run:{stage.address}", 1)]


WORK_OF: dict[str, Callable[[ProjectParams, Stage], list[Work]]] = {
    "collect": _collect,
    "build": _build,
    "perception": _perception,
    "train": _train,
    "train_single": _train,
    "train_scaling": _train,
    "evaluate": _evaluate_row,
    "evaluate_expert": _evaluate_row,
    "evaluate_scaling": _evaluate_scaling,
}


def stage_work(params: ProjectParams, stages: list[Stage]) -> list[Work]:
    """The work of every stage, in dvc.yaml's order."""
    return [work for stage in stages for work in WORK_OF.get(stage.name, _whole)(params, stage)]


PER_ITEM_KEYS = {
    "collect_episode": "collect_s_per_episode",
    "build_episode": "build_s_per_episode",
    "perception_scene": "perception_s_per_scene",
}


def unit_seconds(units: dict, unit: str, variant: str) -> float | None:
    """Seconds for one `unit` from the merged unit costs; None when not measured."""
    kind, _, name = unit.partition(":")
    if kind == "step":
        per_step = units.get("seconds_per_step", {}).get(name, {}).get(variant)
        return None if per_step is None else per_step * (1.0 + units.get("train_overhead", 0.0))
    if kind == "trial":
        trial = units.get("trial_s", {})
        return trial.get(name, trial.get("policy"))
    if kind == "run":
        runs = units.get("run_s", {})
        return runs.get(name, runs.get(name.split("@")[0]))
    return units.get(PER_ITEM_KEYS[kind])


def estimate(work: list[Work], units: dict, variant: str) -> list[tuple[Work, float | None]]:
    """Each stage's seconds (None where a unit cost is missing)."""
    rows = []
    for item in work:
        seconds = unit_seconds(units, item.unit, variant)
        rows.append((item, None if seconds is None else seconds * item.count / max(1, item.parallel)))
    return rows


def repro_wall_seconds(stages: list[PlannedStage], seconds: dict[str, float], cores: int) -> float:
    """Wall time of `copolicy.repro` on `cores` cores when stage X takes `seconds[X]` (0 when absent)."""
    pending, running, finished, now = list(stages), [], set(), 0.0  # running: (end time, stage)
    while pending or running:
        for stage in startable(pending, finished, sum(s.cores for _, s in running), cores):
            pending.remove(stage)
            running.append((now + seconds.get(stage.name, 0.0), stage))
        if not running:
            raise ValueError(f"stages that can never start: {', '.join(s.name for s in pending)}")
        now, done = min(running, key=lambda item: item[0])
        running.remove((now, done))
        finished.add(done.name)
    return now


def _clock(seconds: float) -> str:
    minutes = math.ceil(seconds / 60)
    return f"{minutes // 60} h {minutes % 60:02d} min"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--params", type=Path, default=Path("params.yaml"))
    parser.add_argument("--profile", default=None, help="default: the params file's active profile")
    parser.add_argument("--units", type=Path, nargs="+", required=True, help="unit-cost JSON files, merged left to right")
    parser.add_argument("--variant", default="fp32/foreach", help="the train_step.py column to cost training with")
    parser.add_argument("--cores", type=int, default=2, help="cores of the machine `make repro` runs on")
    args = parser.parse_args()
    params = load_params(args.params, args.profile)
    units: dict = {}
    for path in args.units:
        for key, value in json.loads(path.read_text()).items():
            units[key] = {**units.get(key, {}), **value} if isinstance(value, dict) else value
    rows = estimate(stage_work(params, dvc_stages()), units, args.variant)
    print(f"profile {params.profile}; unit costs: {units.get('cpu', '?')} ({units.get('measured', '?')}); training as {args.variant}")
    print("| stage | work | time |\n|---|---|---|")
    groups: dict[str, float] = {}
    by_stage: dict[str, float] = {}
    missing = []
    for item, seconds in rows:
        cell = "?" if seconds is None else f"{seconds / 60:.1f} min"
        print(f"| {item.stage} | {item.count:g} {item.unit}{f' / {item.parallel} processes' if item.parallel > 1 else ''} | {cell} |")
        if seconds is None:
            missing.append(item.unit)
        else:
            group = item.stage.split("@")[0]
            groups[group] = groups.get(group, 0.0) + seconds
            by_stage[item.stage] = by_stage.get(item.stage, 0.0) + seconds
    print("\n| stage group | time |\n|---|---|")
    for group, seconds in groups.items():
        print(f"| {group} | {_clock(seconds)} |")
    print(f"\ntotal (stages with a unit cost), one stage at a time: {_clock(sum(groups.values()))}")
    stages = plan(ROOT, [], lambda name, cmd: stage_cores(cmd, params.train.threads, args.cores))
    print(
        f"wall of `make repro` on {args.cores} cores (train.threads {params.train.threads}): {_clock(repro_wall_seconds(stages, by_stage, args.cores))}"
    )
    if missing:
        print(f"not costed (no unit cost): {', '.join(sorted(set(missing)))}")


if __name__ == "__main__":
    main()
