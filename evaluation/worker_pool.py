"""Spawned worker processes for closed-loop trials (`evaluate`, `cocreate`): a pool that fails
loudly when a process dies, and a numba cache per process.

A `multiprocessing.Pool` whose worker dies (killed, or a crash in native code) replaces it and
waits for the lost task forever; a `ProcessPoolExecutor` raises `BrokenProcessPool` instead, which
the callers turn into an error naming what was kept. Every trial transcribes its audio with
librosa, whose numba kernels JIT-compile into `NUMBA_CACHE_DIR` on first use: two processes
compiling into one fresh cache folder at the same time crashed with a null-pointer segfault (E-051:
`copolicy evaluate --workers 2` on an empty cache hung 2 of 2 times). Each process therefore takes
a worker slot and a cache folder of its own before librosa is first imported (it is imported
lazily, by the first transcription), reused by the next run's process of that slot.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path


def numba_cache_of_slot(slot: int) -> Path:
    """Worker slot `slot`'s numba cache: `$NUMBA_CACHE_DIR/worker-<slot>` (default base `~/.cache/copolicy/numba`)."""
    base = os.environ.get("NUMBA_CACHE_DIR") or str(Path.home() / ".cache" / "copolicy" / "numba")
    return Path(base) / f"worker-{slot}"


def _start_process(slots, initializer: Callable | None, initargs: tuple) -> None:
    os.environ["NUMBA_CACHE_DIR"] = str(numba_cache_of_slot(slots.get()))
    if initializer is not None:
        initializer(*initargs)


def spawn_pool(workers: int, initializer: Callable | None = None, initargs: tuple = ()) -> ProcessPoolExecutor:
    """`workers` spawned processes, each with its own numba cache, then `initializer(*initargs)`.
    A process that dies makes the pool's results raise `BrokenProcessPool`."""
    context = multiprocessing.get_context("spawn")
    slots = context.Queue()
    for slot in range(workers):
        slots.put(slot)
    return ProcessPoolExecutor(workers, mp_context=context, initializer=_start_process, initargs=(slots, initializer, initargs))
