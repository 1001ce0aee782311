"""Dataset benchmarks: build time per episode, size on disk, and loader throughput (samples/s)
in the two training modes, for both LeRobot video backends, at 1 torch thread.

- keyframe: the pre-action frame of an episode with its whole H-step segment tau
- chunk: any frame with the next 16 actions (receding horizon)

Run: `.venv/bin/python benchmarks/dataset.py --raw datasets/raw [--episodes 40]`.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import tempfile
import time
from pathlib import Path

os.environ.setdefault("HF_HUB_OFFLINE", "1")

import numpy as np
import torch


def dir_size_mb(root: Path) -> float:
    return sum(p.stat().st_size for p in root.rglob("*") if p.is_file()) / 2**20


def subset_raw(raw: Path, episodes: int, out: Path) -> Path:
    """Copy the first `episodes` sessions of the first manifest under `raw`, with a matching manifest."""
    manifest_path = sorted(raw.rglob("manifest.json"))[0]
    manifest = json.loads(manifest_path.read_text())
    entries = manifest["episodes"][:episodes]
    out.mkdir(parents=True)
    for e in entries:
        shutil.copy(manifest_path.parent / e["file"], out / e["file"])
    (out / "manifest.json").write_text(json.dumps({**manifest, "episodes": entries, "n_episodes": len(entries)}))
    return out


def loader_rate(root: Path, backend: str, mode: str, horizon: int, samples: int) -> float:
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    chunk = horizon if mode == "keyframe" else 16
    ds = LeRobotDataset(
        "copolicy/chime", root=root, delta_timestamps={"action": [k / ds_fps(root) for k in range(chunk)]}, video_backend=backend
    )
    rng = np.random.default_rng(0)
    if mode == "keyframe":
        indices = [int(i) * horizon for i in rng.integers(0, ds.num_episodes, samples)]
    else:
        indices = [int(i) for i in rng.integers(0, len(ds), samples)]
    ds[indices[0]]  # open the decoder
    start = time.perf_counter()
    for i in indices:
        ds[i]
    return samples / (time.perf_counter() - start)


def ds_fps(root: Path) -> int:
    return json.loads((root / "meta" / "info.json").read_text())["fps"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--raw", type=Path, default=Path("datasets/raw"))
    parser.add_argument("--episodes", type=int, default=40)
    parser.add_argument("--samples", type=int, default=200)
    args = parser.parse_args()
    torch.set_num_threads(1)
    from pipeline.dataset.build import build_dataset

    with tempfile.TemporaryDirectory() as tmp:
        raw = subset_raw(args.raw, args.episodes, Path(tmp) / "raw")
        report = build_dataset(raw, Path(tmp) / "chime", progress=False)
        horizon = report.frames // report.episodes
        print(
            f"build: {report.episodes} episodes in {report.seconds:.1f} s = {report.seconds / report.episodes:.3f} s/episode; {dir_size_mb(report.root):.2f} MiB on disk ({dir_size_mb(report.root) / report.episodes * 1024:.0f} KiB/episode)"
        )
        for backend in ("pyav", "torchcodec"):
            for mode in ("keyframe", "chunk"):
                try:
                    rate = loader_rate(report.root, backend, mode, horizon, args.samples)
                    print(f"loader[{backend}, {mode}]: {rate:.1f} samples/s (1 thread, {args.samples} random samples)")
                except Exception as exc:  # e.g. torchcodec without FFmpeg's shared libraries
                    print(f"loader[{backend}, {mode}]: unavailable ({type(exc).__name__}: {str(exc)[:120]})")


if __name__ == "__main__":
    main()
