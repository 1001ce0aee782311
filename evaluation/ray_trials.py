"""Closed-loop trials on a Ray cluster (`evaluate.ray_address`, `copolicy evaluate --ray ADDRESS`).

The trials of one `evaluate` call are cut into chunks of `ray_chunk`; each chunk is a Ray task
(1 CPU) that builds the controller and one shared renderer in its worker and runs
`evaluation.trial_worker.run_one` on every trial, exactly as a local worker process does: each
trial seeds torch from its scenario, so the rows and audio do not depend on where or in which
order a trial ran (tested against the local run). The driver writes each finished trial as it
arrives, so an interrupted run resumes like a local one.

Every worker process keeps librosa's numba kernels in a cache directory of its own
(`<NUMBA_CACHE_DIR or tmp>/ray-<pid>`): two processes writing one cache at once can crash with
SIGSEGV. The worker's directory starts as a copy of the base cache (what the driver's machine
already compiled), so a fresh worker loads the kernels instead of compiling them again (minutes
on a loaded 2-core machine). The task's arguments therefore travel as one pickled payload that the worker opens
only after setting that directory (unpickling them imports librosa, and numba reads the
variable once, on import).
"""

from __future__ import annotations

import os
import pickle
import shutil
import sys
import tempfile
from collections.abc import Iterator

from infra.ray_cluster import connect


def _run_chunk(payload: bytes) -> list:
    """[(row, audio)] of the trials in `payload` = pickle of (spec, world, teleop, rollout, threads, scenarios)."""
    if "numba" not in sys.modules:
        base = os.environ.get("NUMBA_CACHE_DIR") or os.path.join(tempfile.gettempdir(), "copolicy-numba")
        own = os.path.join(base, f"ray-{os.getpid()}")
        if os.path.isdir(base) and not os.path.exists(own):
            shutil.copytree(base, own, ignore=shutil.ignore_patterns("ray-*"), dirs_exist_ok=True)
        os.environ["NUMBA_CACHE_DIR"] = own
    spec, world, teleop, rollout, threads, chunk = pickle.loads(payload)
    from evaluation.trial_worker import init_worker, release_renderer, run_one

    init_worker(spec, world, teleop, rollout, threads)
    try:
        return [run_one(s) for s in chunk]
    finally:
        release_renderer()


def ray_results(address: str, spec, world, teleop, rollout, threads: int, todo: list, chunk: int) -> Iterator[tuple]:
    """(row, audio) of every trial in `todo` (scenarios), in completion order, computed on the cluster at `address`."""
    import ray

    connect(address)
    task = ray.remote(num_cpus=1, max_retries=1)(_run_chunk)
    pending = [task.remote(pickle.dumps((spec, world, teleop, rollout, threads, todo[i : i + chunk]))) for i in range(0, len(todo), chunk)]
    while pending:
        ready, pending = ray.wait(pending, num_returns=1)
        yield from ray.get(ready[0])
