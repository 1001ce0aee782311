"""Reproduce the pipeline with several stages at once where they fit the cores (`make repro`).

`python -m copolicy.repro [--root .] [--cores N] [--dry] [TARGET ...]`

`dvc repro` runs one stage at a time. A training stage at `train.threads: 1` keeps one core busy,
and two such runs side by side train more samples an hour than one after the other at two threads
(E-051: GMP 1.65x; E-054 measures the default profile). This runner hands every stage to DVC
itself, as `dvc --wait-for-lock repro --single-item STAGE`, so checking a stage, restoring it from
the run cache, running it and recording it in `dvc.lock` and the cache are exactly `dvc repro`'s
(DVC releases its repository lock while a stage's command runs and locks each stage's outputs on
their own). What this adds is the order: a stage starts once every stage it depends on has
finished, and only while enough cores are free — a `copolicy train` stage needs `train.threads`
cores, every other stage (collection and evaluation run worker processes) all of them. Same params,
same outputs as `dvc repro`: concurrency changes when a stage runs, never what it computes.

Every line it prints is time-stamped (`2026-12-20T01:02:03Z ...`); a stage's own output is prefixed
with `[STAGE]`, and each stage ends with one `Stage 'NAME' finished: ran in S s` (or `restored from
the run cache`, `up to date`, `failed (rc N) after S s`) line, which `copolicy.publish_report`
reads the report's stage times from. A stage that fails stops the run: no new stage starts, the
running ones finish, and the exit status is the failed stage's. Interrupted, a rerun resumes: the
stages that finished are up to date (or restored from the run cache in a fresh clone), and a
training stage that was cut off continues from its newest checkpoint, which it kept outside the
work tree under the stage's run-cache key (`--resume-root`; `infra.resume_store`), rather than
from step 0. While stages run, a `running: ...` line a minute says which, so that a log cut off
shows when.
"""

from __future__ import annotations

import argparse
import os
import re
import shlex
import shutil
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import TextIO

from copolicy.stage_deps import private_repo
from infra.resume_store import RESUME_ENV, latest_copy

HEARTBEAT_S = 60.0  # s between the `running: ...` lines
DEFAULT_RESUME_ROOT = Path("~/.cache/copolicy/resume")
STAMP_FORMAT = "%Y-%m-%dT%H:%M:%SZ"  # UTC; every line of the log starts with one (copolicy.publish_report reads them)
OUTCOMES = (
    (re.compile(r"Running stage '"), "ran"),
    (re.compile(r"Stage '[^']+' is cached"), "restored from the run cache"),
    (re.compile(r"Stage '[^']+' didn't change"), "up to date"),
)


@dataclass(frozen=True)
class PlannedStage:
    """One DVC stage in the run: its address, the stages it depends on, the cores it keeps busy and
    whether its command keeps its partial work in a resume store (`infra.resume_store`)."""

    name: str  # DVC stage name in the root dvc.yaml, e.g. `train@gmp-0`
    upstream: frozenset[str]
    cores: int
    resumable: bool = False


def stage_cores(cmd: str, train_threads: int, total: int) -> int:
    """Cores a stage's command keeps busy: `train.threads` for `copolicy train`, else all `total`."""
    argv = shlex.split(cmd)
    if argv[:2] == ["copolicy", "train"]:
        return max(1, min(train_threads, total))
    return total


def keeps_partial_work(cmd: str) -> bool:
    """Whether a stage's command keeps its partial work in the folder `RESUME_ENV` names: `copolicy train`."""
    return shlex.split(cmd)[:2] == ["copolicy", "train"]


def stage_key(root: Path, name: str) -> str | None:
    """DVC's run-cache key of stage `name` of the project at `root` as it would run now (its command,
    the hashes of its dependencies in the work tree, its params), or None where DVC keeps no run
    cache for it. Reads `dvc.lock`, which a stage finishing beside may be rewriting: tried three times."""
    from dvc.repo import Repo
    from dvc.stage.cache import _can_hash, _get_stage_hash

    for attempt in range(3):
        try:
            with Repo(str(root)) as repo:
                (stage,) = repo.stage.collect(f"{repo.root_dir}/dvc.yaml:{name}")
                stage.save_deps()
                return _get_stage_hash(stage) if _can_hash(stage) else None
        except Exception:  # a half-written dvc.lock, or a dependency not there yet: DVC reports either when it runs the stage
            if attempt == 2:
                return None
            time.sleep(1.0)


def plan(
    root: Path, targets: Sequence[str], cores_of: Callable[[str, str], int], resumable: Callable[[str], bool] = keeps_partial_work
) -> list[PlannedStage]:
    """The stages `dvc repro TARGETS` would visit (every stage when none), upstream first in
    `dvc.yaml`'s order; `cores_of(name, cmd)` gives each stage's cores, `resumable(cmd)` whether it
    keeps partial work."""
    import networkx as nx

    with private_repo(root) as repo:
        graph = repo.index.graph  # edge stage -> a stage whose output it depends on
        order = {stage: i for i, stage in enumerate(repo.index.stages)}
        wanted = set(graph) if not targets else {s for t in targets for s in repo.stage.collect(f"{repo.root_dir}/dvc.yaml:{t}")}
        needed = wanted | {up for s in wanted for up in nx.descendants(graph, s)}
        sub = graph.subgraph(needed).reverse(copy=True)  # edge upstream -> downstream
        return [
            PlannedStage(s.name, frozenset(u.name for u in graph.successors(s)), cores_of(s.name, s.cmd or ""), resumable(s.cmd or ""))
            for s in nx.lexicographical_topological_sort(sub, key=lambda s: order[s])
        ]


def startable(pending: Sequence[PlannedStage], finished: set[str], busy: int, cores: int) -> list[PlannedStage]:
    """The pending stages to start now, in their order: every upstream stage finished and the cores
    free (`busy` of `cores` in use); a stage wider than the machine starts alone."""
    chosen: list[PlannedStage] = []
    free = cores - busy
    for stage in pending:
        if stage.upstream <= finished and (stage.cores <= free or (busy == 0 and not chosen)):
            chosen.append(stage)
            free -= stage.cores
    return chosen


class StampedOutput:
    """Writes whole lines, each prefixed with its UTC time, from several threads at once."""

    def __init__(self, out: TextIO) -> None:
        self._out = out
        self._lock = threading.Lock()

    def line(self, text: str) -> None:
        """Write `text` as one time-stamped line (thread-safe)."""
        with self._lock:
            self._out.write(f"{datetime.now(UTC).strftime(STAMP_FORMAT)} {text.rstrip(chr(10))}\n")
            self._out.flush()


@dataclass
class _Running:
    stage: PlannedStage
    process: subprocess.Popen
    reader: threading.Thread
    started: float
    outcome: list[str]  # what DVC said it did, filled by the reader
    store: Path | None  # the folder its partial work is kept in (`infra.resume_store`), if any


def _read(process: subprocess.Popen, name: str, out: StampedOutput, outcome: list[str]) -> None:
    for text in process.stdout:
        out.line(f"[{name}] {text}")
        if not outcome:
            outcome.extend(how for pattern, how in OUTCOMES if pattern.search(text))


def run_plan(
    stages: list[PlannedStage],
    cores: int,
    command: Callable[[str], list[str]],
    out: StampedOutput,
    cwd: Path,
    resume_root: Path | None = None,
) -> int:
    """Run `command(stage name)` in `cwd` for every stage, each once its upstream stages finished and its
    cores are free (at most `cores` in use); 0 when all succeeded, else the first failure's status.
    A resumable stage gets `resume_root/<its run-cache key>` to keep its partial work in (removed
    once it succeeded); no store when `resume_root` is None."""
    pending = list(stages)
    running: list[_Running] = []
    finished: set[str] = set()
    failure = 0
    beat = time.monotonic() + HEARTBEAT_S
    try:
        while pending or running:
            if not failure:
                for stage in startable(pending, finished, sum(r.stage.cores for r in running), cores):
                    pending.remove(stage)
                    store = _resume_store(stage, cwd, resume_root, out)
                    running.append(_start(stage, command(stage.name), cwd, out, f"{len(stages) - len(pending)}/{len(stages)}", store))
            elif not running:
                break
            time.sleep(0.2)
            if running and time.monotonic() >= beat:  # so that a run cut off shows, to a minute, when it stopped
                beat = time.monotonic() + HEARTBEAT_S
                out.line("running: " + ", ".join(f"{r.stage.name} ({(time.monotonic() - r.started) / 60:.0f} min)" for r in running))
            for r in [r for r in running if r.process.poll() is not None]:
                running.remove(r)
                r.reader.join()
                rc, seconds = r.process.returncode, time.monotonic() - r.started
                if rc == 0:
                    finished.add(r.stage.name)
                    if r.store is not None:
                        shutil.rmtree(r.store, ignore_errors=True)  # the finished outputs are in DVC's cache now
                    how = r.outcome[0] if r.outcome else "ran"
                    out.line(f"Stage '{r.stage.name}' finished: " + (f"ran in {seconds:.1f} s" if how == "ran" else how))
                else:
                    out.line(f"Stage '{r.stage.name}' finished: failed (rc {rc}) after {seconds:.1f} s")
                    failure = failure or rc
    finally:
        for r in running:  # interrupted: stop what still runs, as Ctrl-C stops `dvc repro`
            r.process.terminate()
            r.process.wait()
    if failure and pending:
        out.line(f"not started after the failure: {', '.join(s.name for s in pending)}")
    return failure


def _resume_store(stage: PlannedStage, cwd: Path, resume_root: Path | None, out: StampedOutput) -> Path | None:
    """The folder a resumable stage keeps its partial work in, said in the log (`RESUMES` when it
    holds some already), or None."""
    if resume_root is None or not stage.resumable:
        return None
    key = stage_key(cwd, stage.name)
    if key is None:
        out.line(f"Stage '{stage.name}' has no run-cache key now; its partial work is not kept")
        return None
    store = resume_root / key
    kept = latest_copy(store) is not None
    out.line(f"Stage '{stage.name}' {'resumes the partial work kept' if kept else 'keeps its partial work'} in {store}")
    return store


def _start(stage: PlannedStage, argv: list[str], cwd: Path, out: StampedOutput, position: str, store: Path | None = None) -> _Running:
    out.line(f"Stage '{stage.name}' started ({position}, {stage.cores} core{'s' if stage.cores > 1 else ''})")
    env = {**os.environ, RESUME_ENV: str(store)} if store is not None else None
    process = subprocess.Popen(argv, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, bufsize=1)
    outcome: list[str] = []
    reader = threading.Thread(target=_read, args=(process, stage.name, out, outcome), daemon=True)
    reader.start()
    return _Running(stage, process, reader, time.monotonic(), outcome, store)


def dvc_command(name: str) -> list[str]:
    """The command that checks, restores or runs one stage, waiting for DVC's lock while another
    stage's DVC holds it."""
    return [sys.executable, "-m", "dvc", "--wait-for-lock", "repro", "--single-item", name]


def main(argv: list[str] | None = None) -> int:
    """`python -m copolicy.repro`: run the pipeline's stages side by side where the cores allow; the exit status
    of the first failure."""
    parser = argparse.ArgumentParser(prog="python -m copolicy.repro", description=__doc__.split("\n\n")[0])
    parser.add_argument("targets", nargs="*", help="DVC stages to reproduce with everything upstream of them (default: all)")
    parser.add_argument("--cores", type=int, default=os.cpu_count() or 1, help="cores to keep busy (default: this machine's)")
    parser.add_argument("--root", type=Path, default=Path("."), help="the project checkout (default: .)")
    parser.add_argument("--dry", action="store_true", help="print the plan and exit")
    parser.add_argument(
        "--resume-root",
        type=Path,
        default=DEFAULT_RESUME_ROOT,
        help="where training stages keep their newest checkpoint, one folder per run-cache key, so that a stage "
        f"cut off resumes in any clone on this machine (default: {DEFAULT_RESUME_ROOT})",
    )
    parser.add_argument("--no-resume", action="store_true", help="keep no partial work: an interrupted stage restarts")
    args = parser.parse_args(argv)
    if args.cores < 1:
        parser.error(f"--cores {args.cores}: expected at least 1")
    from copolicy.params import load_params

    root = args.root.resolve()
    threads = load_params(root / "params.yaml").train.threads
    stages = plan(root, args.targets, lambda name, cmd: stage_cores(cmd, threads, args.cores))
    out = StampedOutput(sys.stdout)
    if args.dry:
        for s in stages:
            out.line(f"{s.name}: {s.cores} core(s), after {', '.join(sorted(s.upstream)) or 'nothing'}")
        return 0
    commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True).stdout.strip()
    out.line(f"START commit {commit or 'unversioned'}")
    rc = run_plan(stages, args.cores, dvc_command, out, root, None if args.no_resume else args.resume_root.expanduser())
    out.line(f"END rc {rc}")
    return rc


if __name__ == "__main__":
    sys.exit(main())
