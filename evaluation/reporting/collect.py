"""Read what the pipeline wrote: striking trials per row x suite x seed, the expert, the
co-creation summary, training metrics. Missing inputs are reported by path."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import pyarrow.parquet as pq


@dataclass
class EvalRun:
    row: str
    suite: str
    seed: int | None
    trials: list[dict]
    metrics: dict


@dataclass
class RunData:
    evals: list[EvalRun] = field(default_factory=list)
    cocreate: dict | None = None
    training: dict[str, list[dict]] = field(default_factory=dict)  # policy -> metrics per seed
    curves: dict[str, dict[int, list[dict]]] = field(default_factory=dict)  # policy -> seed -> rows
    ladder: dict | None = None  # `copolicy diagnose ladder` output (ladder.json)

    def rows(self, suite: str) -> list[str]:
        return list(dict.fromkeys(e.row for e in self.evals if e.suite == suite))

    def runs(self, row: str, suite: str) -> list[EvalRun]:
        return [e for e in self.evals if e.row == row and e.suite == suite]


def _read_json(path: Path) -> dict:
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path}: unreadable JSON ({exc})") from None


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
        out.append(EvalRun(relative[0], relative[1], seed, pq.read_table(trials_path).to_pylist(), metrics))
    return out


def read_training(root: Path) -> tuple[dict[str, list[dict]], dict[str, dict[int, list[dict]]]]:
    import csv

    metrics, curves = {}, {}
    for path in sorted(Path(root).glob("*/*/metrics.json")):
        m = _read_json(path)
        metrics.setdefault(m["policy"], []).append(m)
        with open(path.parent / "curve.csv", newline="") as handle:
            curves.setdefault(m["policy"], {})[int(m["seed"])] = list(csv.DictReader(handle))
    return metrics, curves


def read_all(eval_root: Path, cocreate_root: Path | None, train_root: Path | None, ladder_root: Path | None = None) -> RunData:
    data = RunData(evals=read_evals(eval_root))
    if ladder_root is not None and (Path(ladder_root) / "ladder.json").exists():
        data.ladder = _read_json(Path(ladder_root) / "ladder.json")
    if cocreate_root is not None and (Path(cocreate_root) / "summary.json").exists():
        data.cocreate = _read_json(Path(cocreate_root) / "summary.json")
    if train_root is not None and Path(train_root).exists():
        data.training, data.curves = read_training(Path(train_root))
    return data
