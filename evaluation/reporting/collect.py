"""Read what the pipeline wrote: striking trials per row x suite x seed, the expert, the
co-creation summary, training metrics. Missing inputs are reported by path."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import pyarrow.parquet as pq

from evaluation.trial_row import TrialRow


@dataclass
class EvalRun:
    """One `copolicy evaluate` output: evaluation row, suite, training seed (None: the expert), its trials and metrics."""

    row: str
    suite: str
    seed: int | None
    trials: list[TrialRow]
    metrics: dict


@dataclass
class ScalingPoint:
    """One point of the data-scaling curve: `policy` trained with `seed` on `demos` demonstrations
    (the first `percent` % of the train split) and evaluated on `suite`."""

    policy: str
    percent: int
    demos: int
    seed: int
    suite: str
    trials: list[TrialRow]


@dataclass
class RunData:
    """Everything the report reads: the evaluations, the co-creation summary, training metrics and curves, the
    ladder, the perception diagnostics, the scaling points."""

    evals: list[EvalRun] = field(default_factory=list)
    cocreate: dict | None = None
    training: dict[str, list[dict]] = field(default_factory=dict)  # policy -> metrics per seed
    curves: dict[str, dict[int, list[dict]]] = field(default_factory=dict)  # policy -> seed -> rows
    ladder: dict | None = None  # `copolicy diagnose ladder` output (ladder.json)
    perception: dict[str, dict] = field(default_factory=dict)  # name -> `copolicy diagnose perception` output (perception.json)
    scaling: list[ScalingPoint] = field(default_factory=list)

    def rows(self, suite: str) -> list[str]:
        """The evaluation rows run on `suite`, in first-seen order."""
        return list(dict.fromkeys(e.row for e in self.evals if e.suite == suite))

    def runs(self, row: str, suite: str) -> list[EvalRun]:
        """The runs (one a training seed) of `row` on `suite`."""
        return [e for e in self.evals if e.row == row and e.suite == suite]


def _read_json(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: unreadable JSON ({exc})") from None


def read_trials(path: Path, training_seed: int | None) -> list[TrialRow]:
    """The trial rows of a `trials.parquet`, each checked to be of this version and of the
    training seed its folder says (`seed-<s>`, or none for the expert)."""
    rows = [TrialRow.from_dict(values, str(path)) for values in pq.read_table(path).to_pylist()]
    stray = sorted({r.training_seed for r in rows} - {training_seed}, key=str)
    if stray:
        raise ValueError(
            f"{path}: trials of training seed(s) {stray} in the folder of seed {training_seed}; evaluate each checkpoint into its own folder"
        )
    return rows


def read_evals(root: Path) -> list[EvalRun]:
    """`<root>/<row>/<suite>/seed-<s>/` (policies) or `<root>/expert/<suite>/` (no seed)."""
    out = []
    for metrics_path in sorted(Path(root).glob("*/*/**/metrics.json")):
        run_dir = metrics_path.parent
        trials_path = run_dir / "trials.parquet"
        if not trials_path.exists():
            raise FileNotFoundError(f"{trials_path}: missing beside {metrics_path}; re-run `copolicy evaluate`")
        metrics = _read_json(metrics_path)
        relative = run_dir.relative_to(root).parts
        seed = int(relative[2].split("-")[1]) if len(relative) == 3 and relative[2].startswith("seed-") else None
        out.append(EvalRun(relative[0], relative[1], seed, read_trials(trials_path, seed), metrics))
    return out


def read_training(root: Path, timing_root: Path | None = None) -> tuple[dict[str, list[dict]], dict[str, dict[int, list[dict]]]]:
    """(policy -> `metrics.json` of each seed, policy -> seed -> curve rows) of `<root>/<policy>/<seed>/`;
    each metrics dict gets `timing` from `<timing_root>/<policy>/<seed>.json` (`copolicy train
    --timing`) where that file exists, else None."""
    import csv

    metrics, curves = {}, {}
    for path in sorted(Path(root).glob("*/*/metrics.json")):
        timing = None if timing_root is None else Path(timing_root) / path.parent.parent.name / f"{path.parent.name}.json"
        m = {**_read_json(path), "timing": _read_json(timing) if timing is not None and timing.exists() else None}
        metrics.setdefault(m["policy"], []).append(m)
        with open(path.parent / "curve.csv", newline="") as handle:
            curves.setdefault(m["policy"], {})[int(m["seed"])] = list(csv.DictReader(handle))
    return metrics, curves


def scaling_run_name(policy: str, percent: int) -> str:
    """Directory name of one data-scaling point under runs/scaling and runs/eval_scaling (dvc.yaml's pattern)."""
    return f"{policy}-{percent}"


def read_scaling(scaling_root: Path, splits_path: Path, scaling, evals: list[EvalRun]) -> list[ScalingPoint]:
    """The points `scaling` (params `data_scaling`) names: `<scaling_root>/<policy>-<percent>/` (a
    `copolicy evaluate --checkpoint` output) and, for 100 %, the evaluation row `<policy>`'s run of
    `scaling.seed`; demonstrations counted from the dataset's `meta/splits.json` as the trainer cuts them."""
    from training.data import subset_size

    n_train = len(_read_json(Path(splits_path))["episodes"]["train"])
    points = []
    for policy in scaling.policies:
        for percent in scaling.train_percent:
            run_dir = Path(scaling_root) / scaling_run_name(policy, percent)
            trials_path = run_dir / "trials.parquet"
            if not trials_path.exists():
                raise FileNotFoundError(
                    f"{trials_path}: missing (data_scaling point {policy} at {percent} %); run `dvc repro evaluate_scaling`"
                )
            points.append(
                ScalingPoint(
                    policy, percent, subset_size(n_train, percent), scaling.seed, scaling.suite, read_trials(trials_path, scaling.seed)
                )
            )
        full = [e for e in evals if e.row == policy and e.suite == scaling.suite and e.seed == scaling.seed]
        if not full:
            raise FileNotFoundError(
                f"no evaluation of row {policy!r} on suite {scaling.suite!r} with seed {scaling.seed} (the data-scaling 100 % point); "
                f"run `dvc repro evaluate@{policy}`"
            )
        points.append(ScalingPoint(policy, 100, n_train, scaling.seed, scaling.suite, full[0].trials))
    return points


def read_all(
    eval_root: Path,
    cocreate_root: Path | None,
    train_root: Path | None,
    ladder_root: Path | None = None,
    scaling_root: Path | None = None,
    splits_path: Path | None = None,
    scaling=None,
    perception_root: Path | None = None,
    timing_root: Path | None = None,
) -> RunData:
    """Everything the report reads; the data-scaling curve when `scaling` (params `data_scaling`) names policies."""
    data = RunData(evals=read_evals(eval_root))
    if not data.evals:
        raise FileNotFoundError(f"{eval_root}: no evaluation runs found; run `dvc repro evaluate` (or `copolicy evaluate`) first")
    if scaling is not None and scaling.policies:
        data.scaling = read_scaling(scaling_root, splits_path, scaling, data.evals)
    if ladder_root is not None and (Path(ladder_root) / "ladder.json").exists():
        data.ladder = _read_json(Path(ladder_root) / "ladder.json")
    if perception_root is not None and Path(perception_root).is_dir():
        for path in sorted(Path(perception_root).glob("*/perception.json")):
            data.perception[path.parent.name] = _read_json(path)
    if cocreate_root is not None and (Path(cocreate_root) / "summary.json").exists():
        data.cocreate = _read_json(Path(cocreate_root) / "summary.json")
    if train_root is not None and Path(train_root).exists():
        data.training, data.curves = read_training(Path(train_root), timing_root)
    return data
