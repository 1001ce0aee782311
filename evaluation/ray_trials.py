"""Closed-loop trials on a Ray cluster (`evaluate.ray_address`, `copolicy evaluate --ray ADDRESS`).

The trials of one `evaluate` call are cut into chunks of `ray_chunk`; each chunk is a Ray task
(1 CPU) that builds the controller and one shared renderer in its worker and runs
`evaluation.evaluate._run_one` on every trial, exactly as a local worker process does: each
trial seeds torch from its scenario, so the rows and audio do not depend on where or in which
order a trial ran (tested against the local run). The driver writes each finished trial as it
arrives, so an interrupted run resumes like a local one.
"""

from __future__ import annotations

import os
from typing import Iterator

import numpy as np

from evaluation.scenarios import Scenario


def _run_chunk(spec, world, teleop, rollout, threads: int, chunk: list[Scenario]) -> list[tuple[dict, np.ndarray]]:
    from evaluation import evaluate as local

    local._init_worker(spec, world, teleop, rollout, threads)
    try:
        return [local._run_one(s) for s in chunk]
    finally:
        if local._WORKER.get("renderer") is not None:
            local._WORKER["renderer"].close()
            local._WORKER["renderer"] = None


def ray_results(address: str, spec, world, teleop, rollout, threads: int, todo: list[Scenario], chunk: int) -> Iterator[tuple[dict, np.ndarray]]:
    """(row, audio) of every trial in `todo`, in completion order, computed on the cluster at `address`."""
    import ray

    if not ray.is_initialized():  # workers render headless like local ones, whatever the head's environment
        ray.init(address=address, log_to_driver=False, runtime_env={"env_vars": {"MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}})
    task = ray.remote(num_cpus=1, max_retries=1)(_run_chunk)
    pending = [task.remote(spec, world, teleop, rollout, threads, todo[i:i + chunk]) for i in range(0, len(todo), chunk)]
    while pending:
        ready, pending = ray.wait(pending, num_returns=1)
        yield from ray.get(ready[0])
