"""A warm numba cache of librosa's kernels: compiled once per machine, copied into each fresh cache.

librosa compiles its numba kernels into `NUMBA_CACHE_DIR` the first time a process imports or
calls them: ~25 s on the 2-core AVX2 EPYC (2.5 s when the cache holds them, E-057). Every process
that may compile at the same time as another keeps a cache directory of its own (two compiling
into one fresh directory crashed a worker, `evaluation/worker_pool.py`), so a fresh clone compiled
them once per pytest-xdist worker, per evaluation worker slot and once for the pipeline: seven
times in a CI run. `python -m copolicy.numba_cache warm DIR` compiles them once, in one process,
by running the recognisers the project listens with (`pipeline.music.transcribe` and
`pipeline.music.strike_hearing`) on a short synthesised clip; `seed TARGET...` copies that cache
into each target directory that is still empty. A copy holds exactly what that process would have
compiled itself (numba keys each entry by the source file and the argument types, and the copy
names the same librosa files), so a seeded cache changes how long a start takes, never what it
computes; an argument type the warm-up did not meet is compiled into the process's own copy, as
before.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
from pathlib import Path

from infra.atomic import atomic_directory

COMPLETE = ".copolicy-warm"  # written last into a finished warm cache; never copied into a seeded one
WARM_UP = """
import numpy as np
from pipeline.music.instrument import Instrument
from pipeline.music.strike_hearing import hear_strikes
from pipeline.music.transcribe import transcribe
from pipeline.sim.audio import synthesize
from pipeline.sim.config import WorldConfig
from pipeline.sim.contacts import ContactEvent

world = WorldConfig()
notes = world.rack.notes
instrument = Instrument.nominal(notes)
sr = world.physics.audio_rate_hz
strikes = [ContactEvent("strike", "left", k % len(notes), -1, 0.3 + 0.4 * k, 0.31 + 0.4 * k, 0.05, (0.0, 0.0, 0.0), 0.5, 1.0, False) for k in range(4)]
audio = synthesize(strikes, np.array(instrument.fundamentals_hz), (), 2.0, world.sound, sr, np.random.default_rng(0))
for clip in (audio, audio.astype(np.float64)):
    transcribe(clip, sr, 120.0, instrument)
    transcribe(clip, sr, 120.0, None)
    hear_strikes(clip, sr, 120.0, instrument)
"""


def warm(path: Path) -> bool:
    """Build the warm cache at `path` unless it is there already; True when it was built now."""
    if (path / COMPLETE).exists():
        return False
    # Not `infra.atomic.atomic_directory`: the clones of a machine share this cache, and two may
    # build it at once; each builds aside under a name of its own and the first to finish keeps it.
    partial = path.with_name(f"{path.name}.partial-{os.getpid()}")
    shutil.rmtree(partial, ignore_errors=True)
    partial.mkdir(parents=True)
    env = dict(os.environ, NUMBA_CACHE_DIR=str(partial))  # numba reads it when imported: a process of its own
    try:
        subprocess.run([sys.executable, "-c", WARM_UP], check=True, env=env)
    except subprocess.CalledProcessError:
        shutil.rmtree(partial, ignore_errors=True)
        raise
    (partial / COMPLETE).write_text("librosa's numba kernels, compiled by copolicy.numba_cache warm\n")
    try:
        partial.rename(path)
    except OSError:  # another clone finished first: its cache is as good
        shutil.rmtree(partial, ignore_errors=True)
        return False
    return True


def seed(target: Path, warm_cache: Path) -> bool:
    """Copy `warm_cache` into `target` when `target` is missing or empty and the warm cache is
    complete; True when it copied. A target that holds anything is left as it is."""
    if not (warm_cache / COMPLETE).exists() or (target.exists() and any(target.iterdir())):
        return False
    with atomic_directory(target) as partial:  # each target has one writer: the process that will use it
        shutil.copytree(warm_cache, partial, dirs_exist_ok=True, ignore=shutil.ignore_patterns(COMPLETE))
    return True


def main(argv: list[str] | None = None) -> int:
    """`python -m copolicy.numba_cache warm DIR | seed --from DIR TARGET...`."""
    parser = argparse.ArgumentParser(prog="python -m copolicy.numba_cache", description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="action", required=True)
    w = sub.add_parser("warm", help="compile librosa's kernels into DIR once")
    w.add_argument("dir", type=Path)
    s = sub.add_parser("seed", help="copy the warm cache into each empty TARGET")
    s.add_argument("--from", dest="warm_cache", type=Path, required=True)
    s.add_argument("targets", type=Path, nargs="+")
    args = parser.parse_args(argv)
    if args.action == "warm":
        built = warm(args.dir)
        print(f"numba cache: {'built' if built else 'already warm'}: {args.dir}", file=sys.stderr)
        return 0
    for target in args.targets:
        seed(target, args.warm_cache)
    return 0


if __name__ == "__main__":
    sys.exit(main())
