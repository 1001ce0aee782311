"""`copolicy evaluate` core: every trial of a scenario list for one controller, then Freq.

Output (`out/`): `trials.parquet` (one row per trial: the full scenario, outcome, Acc_a, Acc_t,
label, realised mode, call latencies), `audio/<trial>.flac` (what was heard), `metrics.json`
(`evaluation.metrics.striking_metrics` + latency). Finished trials are kept in
`out/trials/<trial>.json` as they complete, so an interrupted run resumes where it stopped; a
trial file that cannot be read is reported, never skipped. Trials run in `workers` processes
with `threads` torch threads each; Freq is measured afterwards in this process alone
(batch 1, warm, `threads` threads) over `latency_calls` calls on the suite's first frames.
"""

from __future__ import annotations

import json
import time
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

import numpy as np

from evaluation.config import EvaluateConfig
from evaluation.controller_spec import ControllerSpec
from evaluation.metrics import latency_summary, striking_metrics
from evaluation.rollout import scenario_world
from evaluation.scenarios import Scenario
from evaluation.trial_row import TrialRow
from evaluation.trial_worker import init_worker, release_renderer, run_one
from evaluation.worker_pool import spawn_pool
from infra.atomic import atomic_open, atomic_write_json, remove_stale_partials
from infra.outputs import own_output
from pipeline.sim.config import WorldConfig
from pipeline.sim.world import ChimeWorld
from pipeline.teleop.config import TeleopConfig


def _trial_path(out: Path, index: int) -> Path:
    return out / "trials" / f"{index:05d}.json"


def _load_done(out: Path, scenarios: list[Scenario]) -> dict[int, TrialRow]:
    done = {}
    for s in scenarios:
        path = _trial_path(out, s.index)
        if not path.exists():
            continue
        try:
            row = TrialRow.from_dict(json.loads(path.read_text()), str(path))
        except json.JSONDecodeError as exc:
            raise ValueError(f"{path}: unreadable finished-trial file ({exc}); delete it to re-run trial {s.index}") from None
        if row.trial != s.index or row.seed != s.seed:
            raise ValueError(f"{path}: belongs to another scenario list (trial {row.trial}, seed {row.seed}); use a fresh --out")
        done[s.index] = row
    return done


def _save_trial(out: Path, row: TrialRow, audio: np.ndarray, sample_rate: int, save_audio: bool) -> None:
    if save_audio:
        import soundfile as sf

        with atomic_open(out / "audio" / f"{row.trial:05d}.flac", "wb") as handle:
            sf.write(handle, audio, sample_rate, format="FLAC", subtype="PCM_16")
    atomic_write_json(_trial_path(out, row.trial), row.to_dict())


def measure_latency(
    spec: ControllerSpec, scenarios: list[Scenario], world: WorldConfig, teleop: TeleopConfig, config: EvaluateConfig
) -> dict:
    """Post-command latency of `act` (batch 1, warm, `config.threads` threads, this process only)."""
    import torch

    from evaluation.controllers import Observation
    from pipeline.dataset.layout import environment_state
    from pipeline.teleop.operator import home_pose

    torch.set_num_threads(config.threads)
    controller = spec.build(teleop)
    times = []
    worlds, observations = [], []
    try:
        for s in scenarios[: min(10, len(scenarios))]:  # the frames of the first trials; worlds stay open for the expert's planner
            w = ChimeWorld(scenario_world(world, s), s.scene, s.distractors)
            worlds.append((w, s))
            w.reset(home_pose(teleop))
            observations.append(
                Observation(
                    w.render(),
                    w.joint_positions(),
                    environment_state(s.target_tube, s.velocity, s.onset_s, s.constraints, np.array([0.0]))[0],
                )
            )
        for k in range(config.latency_calls + config.latency_warmup):
            w, s = worlds[k % len(worlds)]
            controller.begin(w, s)
            torch.manual_seed(k)
            start = time.perf_counter()
            controller.act(observations[k % len(worlds)])
            if k >= config.latency_warmup:
                times.append(time.perf_counter() - start)
    finally:
        for w, _ in worlds:
            w.close()
    return {**latency_summary(times, config.threads), "parameters": controller.parameters}


def _pool_results(pool, todo: list[Scenario]):
    """`pool`'s (row, audio) for `todo` in trial order, submitted on the first `next()`: a worker
    that is already gone when the trials are submitted raises `BrokenProcessPool` inside the
    caller's loop, like one that dies later."""
    yield from pool.map(run_one, todo)


def evaluate(
    spec: ControllerSpec,
    scenarios: list[Scenario],
    world: WorldConfig,
    teleop: TeleopConfig,
    out: Path | str,
    config: EvaluateConfig = EvaluateConfig(),
    progress: bool = True,
    extra: dict | None = None,
    force: bool = False,
) -> dict:
    """Run (or resume) every trial, write trials.parquet / metrics.json under `out` (an evaluate
    output of its own, or a new folder: `infra.outputs.own_output`); returns the metrics."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    from tqdm import tqdm

    out = own_output(out, "evaluate", inputs=[spec.checkpoint], force=force)  # never into the checkpoint it reads
    for folder in (out, out / "trials", out / "audio"):
        if folder.exists():
            remove_stale_partials(folder)
    if not scenarios:
        raise ValueError("no scenarios to evaluate")
    spec.validate()
    done = _load_done(out, scenarios)
    todo = [s for s in scenarios if s.index not in done]
    name = spec.policy or (spec.perturbation.name if spec.perturbation else spec.kind)
    bar = tqdm(total=len(scenarios), initial=len(done), desc=f"evaluate {name}", unit="trial", disable=not progress)
    sample_rate = world.physics.audio_rate_hz
    if todo:
        if config.ray_address:
            from evaluation.ray_trials import ray_results

            results = ray_results(config.ray_address, spec, world, teleop, config.rollout, config.threads, todo, config.ray_chunk)
            pool = None
        elif config.workers == 1:
            init_worker(spec, world, teleop, config.rollout, config.threads)
            results = map(run_one, todo)
            pool = None
        else:
            pool = spawn_pool(min(config.workers, len(todo)), init_worker, (spec, world, teleop, config.rollout, config.threads))
            results = _pool_results(pool, todo)
        try:
            for row, audio in results:
                _save_trial(out, row, audio, sample_rate, config.save_audio)
                done[row.trial] = row
                bar.update()
        except BrokenProcessPool:
            raise RuntimeError(
                f"a trial worker process died (killed, or crashed in native code) after {len(done)} of {len(scenarios)} trials; "
                f"the finished trials are kept in {out / 'trials'} and the same command resumes from them"
            ) from None
        finally:
            if pool is not None:
                pool.shutdown(wait=True, cancel_futures=True)
            else:  # trials ran in this process (or on Ray): release its GL context
                release_renderer()
    bar.close()
    rows = [done[s.index] for s in scenarios]
    with atomic_open(out / "trials.parquet", "wb") as handle:
        pq.write_table(pa.Table.from_pylist([r.to_dict() for r in rows]), handle)
    metrics = {
        "controller": rows[0].controller,
        "suite": scenarios[0].suite,
        **(extra or {}),
        **striking_metrics(rows, config.bootstrap),
        "by_group": {
            g: striking_metrics([r for r in rows if r.group == g], config.bootstrap) for g in dict.fromkeys(r.group for r in rows)
        },
        "latency": measure_latency(spec, scenarios, world, teleop, config),
    }
    atomic_write_json(out / "metrics.json", metrics)
    return metrics
