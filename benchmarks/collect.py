"""Collection throughput: render frames/s, physics steps/s and demos/s on 1 and 2 workers.

Run: `make bench` or `.venv/bin/python benchmarks/collect.py [--episodes N]`. Prints numbers only;
no thresholds (targets are read off these numbers, never asserted in unit tests).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np

from pipeline.record.collect import collect
from pipeline.sim.config import WorldConfig
from pipeline.sim.scene import Scene
from pipeline.sim.world import ChimeWorld
from pipeline.teleop.operator import ScriptedOperator, TeleopConfig


def render_fps(config: WorldConfig, frames: int = 300) -> float:
    with ChimeWorld(config, Scene.nominal(len(config.rack.notes))) as world:
        world.reset(ScriptedOperator(world, TeleopConfig(), np.random.default_rng(0)).home)
        world.render()  # context creation is not part of the rate
        start = time.perf_counter()
        for _ in range(frames):
            world.render()
        return frames / (time.perf_counter() - start)


def physics_rates(config: WorldConfig, steps: int = 20000) -> tuple[float, float]:
    """(bare mj_step/s, mj_step/s with the contact monitor)."""
    with ChimeWorld(config, Scene.nominal(len(config.rack.notes))) as world:
        world.reset(ScriptedOperator(world, TeleopConfig(), np.random.default_rng(0)).home)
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--episodes", type=int, default=20)
    args = parser.parse_args()
    config = WorldConfig()
    print(f"machine: {os.cpu_count()} cores, MUJOCO_GL={os.environ['MUJOCO_GL']}, camera {config.camera.width}x{config.camera.height}")
    print(f"render: {render_fps(config):.0f} frames/s (egocentric camera, 1 process)")
    bare, monitored = physics_rates(config)
    print(f"physics: {bare:,.0f} mj_step/s bare, {monitored:,.0f} mj_step/s with contact monitoring (dt {config.physics.timestep_s} s)")
    for workers in (1, 2):
        rate, success = demos_per_s(config, args.episodes, workers)
        print(f"collect: {rate:.2f} demos/s with {workers} worker(s), {args.episodes} episodes, expert success {success:.1%}")


if __name__ == "__main__":
    main()
