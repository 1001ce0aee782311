"""Convert collected MCAP sessions into a LeRobot v3 dataset with LeRobot's own writer.

Every session is validated before anything is written (count against the manifests, frames
against the recorded control steps, strictly increasing timestamps, finite values, state and
action inside the joint limits); a failure names the session file and the field. The dataset is
built in a temporary directory beside the output and swapped in only when complete.
"""

from __future__ import annotations

import json
import os
import shutil
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
from tqdm import tqdm

from infra.atomic import atomic_write_json
from infra.outputs import claim_output, mark_output
from pipeline.dataset.card import dataset_card
from pipeline.dataset.config import BuildConfig
from pipeline.dataset.layout import ACTION_KEY, ENV_KEY, IMAGE_KEY, STATE_KEY, STRIKE_KEY, environment_state, features, task_string
from pipeline.dataset.splits import SPLITS, assign_split
from pipeline.record.mcap_io import EpisodeRecord, read_episode
from pipeline.sim.mjcf import JOINT_RANGES_DEG
from pipeline.teleop.strike import STRIKE_DIM

SIDE_TABLE = "meta/copolicy_episodes.parquet"
SPLITS_FILE = "meta/splits.json"
STATE_LIMIT_TOLERANCE_RAD = 0.05  # measured joints may press slightly past a soft limit
ACTION_LIMIT_TOLERANCE_RAD = 1e-6


class DatasetBuildError(ValueError):
    """A session cannot go into the dataset; the message names the file and the field."""


@dataclass(frozen=True)
class BuildReport:
    """What `build_dataset` wrote: the dataset root, episodes, frames, episodes per split and the wall time (s)."""

    root: Path
    episodes: int
    frames: int
    split_sizes: dict[str, int]
    seconds: float

    def summary_line(self) -> str:
        """The one line `copolicy build` prints."""
        splits = ", ".join(f"{k} {v}" for k, v in self.split_sizes.items())
        return f"build: {self.episodes} episodes, {self.frames} frames ({splits}) -> {self.root} in {self.seconds:.1f} s ({self.seconds / max(self.episodes, 1):.2f} s/episode)"


def joint_limits_rad() -> np.ndarray:
    """(12, 2) joint ranges of both arms."""
    return np.radians(np.array(JOINT_RANGES_DEG * 2, dtype=np.float64))


def discover_sessions(raw: Path) -> list[Path]:
    """All episode files listed by the manifests under `raw`, checked against what is on disk."""
    manifests = sorted(raw.rglob("manifest.json"))
    if not manifests:
        raise DatasetBuildError(f"{raw}: no manifest.json found; run `copolicy collect` first")
    listed: list[Path] = []
    for path in manifests:
        try:
            manifest = json.loads(path.read_text())
            entries = manifest["episodes"]
            files = [path.parent / e["source_file"] for e in entries]
        except (json.JSONDecodeError, KeyError, TypeError) as exc:
            raise DatasetBuildError(f"{path}: not a copolicy manifest ({type(exc).__name__}: {exc})") from exc
        if manifest.get("n_episodes") != len(files):
            raise DatasetBuildError(f"{path}: n_episodes={manifest.get('n_episodes')} but {len(files)} episodes are listed")
        for f in files:
            if not f.exists():
                raise DatasetBuildError(f"{f}: listed in {path} but missing")
        listed += files
    on_disk = set(raw.rglob("*.mcap"))
    unlisted = sorted(on_disk - set(listed))
    if unlisted:
        raise DatasetBuildError(f"{unlisted[0]}: session is not listed in any manifest under {raw} ({len(unlisted)} such files)")
    if len(set(listed)) != len(listed):
        raise DatasetBuildError(f"{raw}: a session is listed by two manifests")
    return listed


def validate_session(record: EpisodeRecord, limits: np.ndarray) -> None:
    """Checks beyond `read_episode`'s: control-step count, joint limits, plan consistency."""
    path, meta = record.path, record.meta
    H = int(meta["horizon_steps"])
    if record.commands.shape[0] != H or len(record.jpeg_frames) != H:
        raise DatasetBuildError(
            f"{path}: {len(record.jpeg_frames)} frames / {record.commands.shape[0]} commands, expected horizon_steps={H}"
        )
    if not np.all(np.diff(record.times_s) > 0):
        raise DatasetBuildError(f"{path}: /camera/ego timestamps are not strictly increasing")
    for name, values, tol in (
        (STATE_KEY, record.joint_positions, STATE_LIMIT_TOLERANCE_RAD),
        (ACTION_KEY, record.commands, ACTION_LIMIT_TOLERANCE_RAD),
    ):
        low = values < limits[:, 0] - tol
        high = values > limits[:, 1] + tol
        if low.any() or high.any():
            step, joint = np.argwhere(low | high)[0]
            raise DatasetBuildError(
                f"{path}: {name}[{step}][{meta['joint_names'][joint]}] = {values[step, joint]:.4f} rad is outside the joint range {limits[joint].round(4).tolist()}"
            )
    c = np.asarray(meta["constraints"], dtype=np.float64)
    if not np.isfinite(c).all():
        raise DatasetBuildError(f"{path}: /episode/meta.constraints contains NaN or inf")
    strike = np.asarray(meta["strike"].get("vector", []), dtype=np.float64)
    if strike.shape != (STRIKE_DIM,) or not np.isfinite(strike).all():
        raise DatasetBuildError(
            f"{path}: /episode/meta.strike.vector must hold {STRIKE_DIM} finite numbers, got {meta['strike'].get('vector')!r}"
        )
    if not 0 <= meta["target_tube"] < len(meta["notes"]):
        raise DatasetBuildError(f"{path}: /episode/meta.target_tube={meta['target_tube']} is not a tube of {meta['notes']}")


def _side_row(record: EpisodeRecord, episode_index: int, split: str) -> dict:
    """The side table's row: the episode's `summary()` with its dataset index and split, the scene as JSON."""
    summary = record.summary()
    scene = summary.pop("scene")
    return {"episode_index": episode_index, "split": split, **summary, "scene_json": json.dumps(scene, sort_keys=True)}


def build_dataset(
    raw: Path | str, out: Path | str, config: BuildConfig = BuildConfig(), progress: bool = True, force: bool = False
) -> BuildReport:
    """Validate every session under `raw`, then write the dataset to `out`, replaced atomically.
    `out` must not be or contain `raw`, and an existing non-empty `out` must be a previous build
    output unless `force` (`infra.outputs.claim_output`)."""
    os.environ.setdefault("SVT_LOG", "1")  # SVT-AV1 logs every encoder setting unless told errors only
    raw, out = Path(raw), Path(out)
    claim_output(out, "build", inputs=[raw], force=force)
    start = time.perf_counter()
    records = _read_sessions(raw, progress)
    splits = [assign_split(r.meta["seed"], r.meta["episode_index"], config.split_fractions, config.split_seed) for r in records]
    order = sorted(range(len(records)), key=lambda i: (SPLITS.index(splits[i]), records[i].meta["seed"], records[i].meta["episode_index"]))
    tmp = out.parent / f".{out.name}.building"
    shutil.rmtree(tmp, ignore_errors=True)
    side_rows, frames = _write_episodes(tmp, config, records, order, splits, progress)
    split_indices = _write_side_files(tmp, config, side_rows, records[0].meta)
    mark_output(tmp, "build")
    _replace(out, tmp)
    return BuildReport(out, len(records), frames, {k: len(v) for k, v in split_indices.items()}, time.perf_counter() - start)


def _read_sessions(raw: Path, progress: bool) -> list[EpisodeRecord]:
    """Every session under `raw`, each validated, all recorded at one rate, horizon and joint set."""
    limits = joint_limits_rad()
    records = []
    for path in tqdm(discover_sessions(raw), desc="validate", unit="session", disable=not progress):
        record = read_episode(path)
        validate_session(record, limits)
        records.append(record)
    first = records[0].meta
    for record in records[1:]:
        for key in ("control_hz", "horizon_steps", "joint_names"):  # the rack (notes, spacing) may vary: world.layouts
            if record.meta[key] != first[key]:
                raise DatasetBuildError(
                    f"{record.path}: /episode/meta.{key}={record.meta[key]!r} differs from {records[0].path} ({first[key]!r})"
                )
    fps = first["control_hz"]
    if abs(fps - round(fps)) > 1e-9:
        raise DatasetBuildError(f"{records[0].path}: control_hz={fps} must be a whole number for LeRobot")
    return records


def _write_episodes(
    tmp: Path, config: BuildConfig, records: list[EpisodeRecord], order: list[int], splits: list[str], progress: bool
) -> tuple[list[dict], int]:
    """The LeRobot dataset at `tmp`, episodes in `order`: (the side table's rows, frames written)."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset  # heavy import, only when building

    height, width = records[0].frame(0).shape[:2]
    dataset = LeRobotDataset.create(
        config.repo_id,
        fps=int(round(records[0].meta["control_hz"])),
        features=features(height, width),
        root=tmp,
        robot_type=config.robot_type,
        use_videos=True,
        vcodec=config.vcodec,
        streaming_encoding=True,
    )
    side_rows, frames = [], 0
    for new_index, i in enumerate(tqdm(order, desc="build", unit="episode", disable=not progress)):
        record = records[i]
        meta = record.meta
        note = meta["plan"]["notes"][0]
        env = environment_state(
            meta["target_tube"], note["velocity"], meta["plan"]["lead_in_s"], np.asarray(meta["constraints"]), record.times_s
        )
        task = task_string(meta["target_note"], meta["strike"]["arm"])
        strike = np.asarray(meta["strike"]["vector"], dtype=np.float32)
        for k in range(len(record.jpeg_frames)):
            dataset.add_frame(
                {
                    IMAGE_KEY: record.frame(k),
                    STATE_KEY: record.joint_positions[k].astype(np.float32),
                    ACTION_KEY: record.commands[k].astype(np.float32),
                    ENV_KEY: env[k],
                    STRIKE_KEY: strike,
                    "task": task,
                }
            )
        dataset.save_episode()
        frames += len(record.jpeg_frames)
        side_rows.append(_side_row(record, new_index, splits[i]))
    dataset.finalize()
    return side_rows, frames


def _write_side_files(tmp: Path, config: BuildConfig, side_rows: list[dict], first: dict) -> dict[str, list[int]]:
    """The splits (in `meta/info.json` and `meta/splits.json`), the side table and the card beside
    LeRobot's files, and `meta/stats.json` rewritten with its keys sorted (LeRobot's
    `aggregate_stats` collects them in a set, so their order followed the interpreter's hash
    seed: E-057). Returns each split's episode indices."""
    split_indices = {name: [r["episode_index"] for r in side_rows if r["split"] == name] for name in SPLITS}
    info_path = tmp / "meta" / "info.json"
    info = json.loads(info_path.read_text())
    info["splits"] = {name: f"{idx[0]}:{idx[-1] + 1}" for name, idx in split_indices.items() if idx}
    atomic_write_json(info_path, info)
    stats_path = tmp / "meta" / "stats.json"
    atomic_write_json(stats_path, json.loads(stats_path.read_text()))  # sort_keys: the same bytes for the same sessions
    atomic_write_json(
        tmp / SPLITS_FILE,
        {
            "fractions": config.split_fractions,
            "split_seed": config.split_seed,
            "by": "scene (collection seed, episode index)",
            "episodes": split_indices,
        },
    )
    pq.write_table(pa.Table.from_pylist(side_rows), tmp / SIDE_TABLE)
    (tmp / "README.md").write_text(dataset_card(tmp, config, side_rows, first))
    return split_indices


def _replace(out: Path, tmp: Path) -> None:
    """`tmp` becomes `out`; a previous `out` is moved aside first and removed once `tmp` is in place."""
    if out.exists():
        old = out.parent / f".{out.name}.old"
        shutil.rmtree(old, ignore_errors=True)
        out.rename(old)
        tmp.rename(out)
        shutil.rmtree(old)
    else:
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp.rename(out)
