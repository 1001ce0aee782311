"""Collection throughput (render frames/s, physics steps/s, demos/s on 1 and 2 workers) and the
scripted expert's success per strike mode (each mode forced in turn).

Run: `make bench` or `.venv/bin/python benchmarks/collect.py [--episodes N]`. Prints numbers only;
no thresholds (targets are read off these numbers, never asserted in unit tests).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

os.environ.setdefault("MUJOCO_GL", "egl")

from collections import Counter
from multiprocessing import get_context

import mujoco
import numpy as np

from pipeline.record.collect import collect
from pipeline.sim.config import WorldConfig
from pipeline.sim.scene import Scene
from pipeline.sim.world import ChimeWorld
from pipeline.teleop.config import TeleopConfig
from pipeline.teleop.demo import run_demonstration
from pipeline.teleop.modes import STRIKE_MODES
from pipeline.teleop.operator import home_pose


def render_fps(config: WorldConfig, frames: int = 300) -> float:
    with ChimeWorld(config, Scene.nominal(len(config.rack.notes))) as world:
        world.reset(home_pose(TeleopConfig()))
        world.render()  # context creation is not part of the rate
        start = time.perf_counter()
        for _ in range(frames):
            world.render()
        return frames / (time.perf_counter() - start)


def physics_rates(config: WorldConfig, steps: int = 20000) -> tuple[float, float]:
    """(bare mj_step/s, mj_step/s with the contact monitor)."""
    with ChimeWorld(config, Scene.nominal(len(config.rack.notes))) as world:
        world.reset(home_pose(TeleopConfig()))
        for _ in range(2000):  # warm-up
            mujoco.mj_step(world.model, world.data)
        start = time.perf_counter()
        for _ in range(steps):
            mujoco.mj_step(world.model, world.data)
        bare = steps / (time.perf_counter() - start)
        start = time.perf_counter()
        for _ in range(steps):
            mujoco.mj_step(world.model, world.data)
            world.monitor.step(world.data)
        monitored = steps / (time.perf_counter() - start)
        return bare, monitored


def demos_per_s(config: WorldConfig, episodes: int, workers: int) -> tuple[float, float]:
    with tempfile.TemporaryDirectory() as out:
        result = collect(out, range(episodes), 0, config, TeleopConfig(), workers=workers, progress=False)
        return episodes / result.seconds, result.manifest["expert"]["success_rate"]


def _forced_mode_outcome(job: tuple[str, int]) -> tuple[str, str, float]:
    mode, index = job
    demo = run_demonstration(WorldConfig(), TeleopConfig(modes=(mode,)), seed=100, episode_index=index)
    return mode, demo.outcome.reason, demo.outcome.impulse_ns


def success_per_mode(episodes: int, workers: int = 2) -> dict[str, tuple[Counter, float]]:
    """Per mode: outcome reasons over `episodes` demos with only that mode allowed, median impulse (N·s)."""
    jobs = [(mode, i) for mode in STRIKE_MODES for i in range(episodes)]
    with get_context("spawn").Pool(workers) as pool:
        results = pool.map(_forced_mode_outcome, jobs)
    out = {}
    for mode in STRIKE_MODES:
        mine = [(r, x) for m, r, x in results if m == mode]
        out[mode] = (Counter(r for r, _ in mine), float(np.median([x for _, x in mine])))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--episodes", type=int, default=20, help="episodes per throughput run")
    parser.add_argument("--per-mode", type=int, default=20, help="episodes per forced strike mode (0 skips)")
    args = parser.parse_args()
    config = WorldConfig()
    print(f"machine: {os.cpu_count()} cores, MUJOCO_GL={os.environ['MUJOCO_GL']}, camera {config.camera.width}x{config.camera.height}")
    print(f"render: {render_fps(config):.0f} frames/s (egocentric camera, 1 process)")
    bare, monitored = physics_rates(config)
    print(f"physics: {bare:,.0f} mj_step/s bare, {monitored:,.0f} mj_step/s with contact monitoring (dt {config.physics.timestep_s} s)")
    for workers in (1, 2):
        rate, success = demos_per_s(config, args.episodes, workers)
        print(f"collect: {rate:.2f} demos/s with {workers} worker(s), {args.episodes} episodes, expert success {success:.1%}")
    if args.per_mode:
        for mode, (reasons, impulse) in success_per_mode(args.per_mode).items():
            print(
                f"expert[{mode}]: {reasons['ok']}/{sum(reasons.values())} clean strikes, median impulse {impulse:.4f} N·s, failures { {k: v for k, v in reasons.items() if k != 'ok'} }"
            )


if __name__ == "__main__":
    main()
