"""Collect demonstrations into `DIR/episode_XXXXXX.mcap` plus `DIR/manifest.json`.

Episode i's content depends only on (seed, i), so shards, worker counts and resumed runs all
produce byte-identical files. Complete episodes are skipped on resume; partial temp files are
removed; an existing file that fails validation is reported and collected again.
"""

from __future__ import annotations

import multiprocessing
import sys
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

from infra.atomic import atomic_write_json, remove_stale_partials
from infra.config_loading import config_to_dict
from infra.outputs import own_output
from pipeline.record.mcap_io import CorruptRecordingError, EpisodeRecord, read_episode, write_episode
from pipeline.sim.config import WorldConfig
from pipeline.teleop.config import TeleopConfig
from pipeline.teleop.demo import run_demonstration

MANIFEST_FORMAT = "copolicy-raw-manifest/1"


def episode_filename(index: int) -> str:
    """The MCAP file name of episode `index` in a collection folder."""
    return f"episode_{index:06d}.mcap"


def shard_indices(n_episodes: int, shard: int, n_shards: int) -> range:
    """Contiguous block of global episode indices for `shard` of `n_shards`."""
    if not 0 <= shard < n_shards:
        raise ValueError(f"shard must be in 0..{n_shards - 1}, got {shard}")
    return range(shard * n_episodes // n_shards, (shard + 1) * n_episodes // n_shards)


@dataclass(frozen=True)
class _Job:
    out_dir: Path
    index: int
    seed: int
    world: WorldConfig
    teleop: TeleopConfig


def _collect_one(job: _Job) -> int:
    demo = run_demonstration(job.world, job.teleop, job.seed, job.index)
    write_episode(job.out_dir / episode_filename(job.index), demo, job.world, job.teleop)
    return job.index


@dataclass(frozen=True)
class CollectResult:
    """What `collect` did: its manifest, episodes generated and reused from an earlier run, wall time (s)."""

    manifest: dict
    generated: int
    reused: int
    seconds: float

    def summary_line(self) -> str:
        """The one line `copolicy collect` prints."""
        expert = self.manifest["expert"]
        rate = self.generated / self.seconds if self.seconds > 0 and self.generated else 0.0
        return (
            f"collect: {self.manifest['n_episodes']} episodes ({self.generated} new, {self.reused} reused), "
            f"expert success {expert['successes']}/{self.manifest['n_episodes']} = {expert['success_rate']:.1%}, "
            f"{len(expert['per_mode'])} strike modes, {rate:.2f} demos/s"
        )


def expert_summary(entries: list[dict]) -> dict:
    """Success overall, per strike mode, per arm, and failure reasons."""

    def rates(key: str) -> dict:
        groups: dict[str, list[bool]] = {}
        for e in entries:
            groups.setdefault(e[key], []).append(e["expert_success"])
        return {k: {"n": len(v), "successes": sum(v), "rate": sum(v) / len(v)} for k, v in sorted(groups.items())}

    successes = sum(e["expert_success"] for e in entries)
    return {
        "successes": successes,
        "success_rate": successes / len(entries) if entries else 0.0,
        "per_mode": rates("mode"),
        "per_arm": rates("arm"),
        "failure_reasons": dict(sorted(Counter(e["expert_reason"] for e in entries if not e["expert_success"]).items())),
    }


def collect(
    out_dir: Path | str,
    indices: range | list[int],
    seed: int,
    world: WorldConfig,
    teleop: TeleopConfig,
    workers: int = 1,
    progress: bool = True,
    force: bool = False,
) -> CollectResult:
    """Record demonstrations `indices` of collection `seed` as MCAP sessions in `out_dir` (resumes its own
    folder; sessions already written are kept), in `workers` processes, and write the manifest."""
    out_dir = own_output(out_dir, "collect", force=force)  # resumes its own collection; never writes into another folder
    for stale in remove_stale_partials(out_dir):
        print(f"collect: removed partial file {stale} from an interrupted run", file=sys.stderr)
    start = time.perf_counter()
    records: dict[int, EpisodeRecord] = {}
    todo: list[int] = []
    for index in indices:
        path = out_dir / episode_filename(index)
        if not path.exists():
            todo.append(index)
            continue
        try:
            record = read_episode(path)
        except CorruptRecordingError as exc:
            print(f"collect: {exc}; collecting it again", file=sys.stderr)
            todo.append(index)
            continue
        if record.meta["seed"] != seed or record.meta["episode_index"] != index:
            raise ValueError(
                f"{path}: recorded with seed {record.meta['seed']}, index {record.meta['episode_index']}; this run uses seed {seed}. Use another --out or remove it."
            )
        records[index] = record
    jobs = [_Job(out_dir, i, seed, world, teleop) for i in todo]
    bar = tqdm(total=len(jobs), desc="collect", unit="demo", disable=not progress)
    if workers > 1 and len(jobs) > 1:
        with multiprocessing.get_context("spawn").Pool(workers) as pool:
            for _ in pool.imap_unordered(_collect_one, jobs):
                bar.update()
    else:
        for job in jobs:
            _collect_one(job)
            bar.update()
    bar.close()
    for index in todo:
        records[index] = read_episode(out_dir / episode_filename(index))
    entries = [records[i].summary() for i in sorted(records)]
    manifest = {
        "format": MANIFEST_FORMAT,
        "seed": seed,
        "n_episodes": len(entries),
        "indices": sorted(records),
        "world_config": config_to_dict(world),
        "teleop_config": config_to_dict(teleop),
        "expert": expert_summary(entries),
        "episodes": entries,
    }
    atomic_write_json(out_dir / "manifest.json", manifest)
    return CollectResult(manifest, len(todo), len(records) - len(todo), time.perf_counter() - start)
