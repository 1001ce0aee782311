"""`copolicy dataset info`: what a built dataset holds."""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import pyarrow.parquet as pq

from pipeline.dataset.build import SIDE_TABLE, SPLITS_FILE
from pipeline.dataset.splits import SPLITS


def dataset_info(root: Path | str) -> dict:
    """Episodes, frames, fps, features, splits, mode/arm histograms and stats (mean/std/min/max)."""
    root = Path(root)
    try:
        info = json.loads((root / "meta" / "info.json").read_text())
        stats = json.loads((root / "meta" / "stats.json").read_text())
        splits = json.loads((root / SPLITS_FILE).read_text())
        side = pq.read_table(root / SIDE_TABLE).to_pylist()
    except FileNotFoundError as exc:
        raise FileNotFoundError(f"{root}: not a copolicy dataset ({exc.filename} is missing)") from None
    features = {k: {"dtype": v["dtype"], "shape": list(v["shape"])} for k, v in info["features"].items()}
    summary = {}
    for key in ("observation.state", "action", "observation.environment_state"):
        s = stats.get(key, {})
        if s:
            summary[key] = {stat: [round(float(x), 4) for x in s[stat]][:12] for stat in ("mean", "std", "min", "max") if stat in s}
    return {
        "root": str(root),
        "codebase_version": info.get("codebase_version"),
        "episodes": info["total_episodes"],
        "frames": info["total_frames"],
        "fps": info["fps"],
        "features": features,
        "splits": {k: len(splits["episodes"][k]) for k in SPLITS if k in splits["episodes"]},
        "split_ranges": info.get("splits", {}),
        "modes": dict(sorted(Counter(r["mode"] for r in side).items())),
        "arms": dict(sorted(Counter(r["arm"] for r in side).items())),
        "notes": dict(sorted(Counter(r["target_note"] for r in side).items())),
        "expert_success": sum(r["expert_success"] for r in side) / max(len(side), 1),
        "stats": summary,
    }


def format_info(info: dict) -> str:
    """`dataset_info`'s result as the text `copolicy info` prints: sizes, features, modes, state statistics."""
    lines = [
        f"{info['root']}: LeRobot {info['codebase_version']}, {info['episodes']} episodes, {info['frames']} frames at {info['fps']} fps",
        "features:",
        *(f"  {k:32s} {v['dtype']:8s} {tuple(v['shape'])}" for k, v in info["features"].items()),
        "splits: " + ", ".join(f"{k} {v} ({info['split_ranges'].get(k, '-')})" for k, v in info["splits"].items()),
        "modes: " + ", ".join(f"{k} {v}" for k, v in info["modes"].items()),
        "arms: " + ", ".join(f"{k} {v}" for k, v in info["arms"].items()),
        "target notes: " + ", ".join(f"{k} {v}" for k, v in info["notes"].items()),
        f"expert success: {info['expert_success']:.1%}",
        "stats (first 12 dims):",
    ]
    for key, stats in info["stats"].items():
        for stat, values in stats.items():
            lines.append(f"  {key}.{stat}: {values}")
    return "\n".join(lines)
