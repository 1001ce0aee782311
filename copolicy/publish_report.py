"""Publish the pipeline's report as the project's reference report: one commit, one report.

`python -m copolicy.publish_report --out docs/default-report [--log RUN.log]` (`make default-report`)
copies `evaluation/reports/` and `dvc.lock` into `--out` with a provenance header (commit, profile,
CPU, training precision, stage times), but only when the report is this commit's: the work tree is
clean (`git status`) and `dvc status` finds every stage up to date, so every number in the report
comes from runs whose inputs DVC recorded at this commit. Otherwise it exits 2 naming what is stale.
Not a DVC stage: its output names the commit, which no stage may depend on.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
import tempfile
from dataclasses import asdict, dataclass
from datetime import UTC, datetime
from pathlib import Path

from copolicy.params import load_params
from copolicy.repro import HEARTBEAT_S, STAMP_FORMAT

STAGE_STARTED = re.compile(r"^(\S+) Stage '([^']+)' started")
STAGE_RESUMES = re.compile(r"^(\S+) Stage '([^']+)' resumes the partial work kept")
STAGE_FINISHED = re.compile(
    r"^(\S+) Stage '([^']+)' finished: (?:ran in ([0-9.]+) s|(restored from the run cache|up to date)|failed(?: \(rc -?\d+\) after ([0-9.]+) s)?)"
)
LOG_START = re.compile(r"^(\S+) START ")
LOG_END = re.compile(r"^(\S+) END rc (\d+)")
STAMP = re.compile(r"^(\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ) ")
HEARTBEAT = re.compile(r"^\S+ running: ")
STOPPED_GAP_S = 3 * HEARTBEAT_S  # no line for this long while stages ran: the run was stopped (SIGSTOP, a suspended machine)


class PublishError(RuntimeError):
    """The report is not this commit's (or an input is missing): nothing was written."""


@dataclass(frozen=True)
class StageTime:
    """One stage of a run's log: its name, how it ended, and its wall time (s) when it ran to the end."""

    stage: str
    how: str  # "ran" | "interrupted" | "failed" | "restored from the run cache" | "up to date"
    seconds: float | None  # wall time of a stage that ran to its end, the interrupted attempts it resumed included
    resumed_s: float = 0.0  # of `seconds`: the interrupted attempts whose kept work it resumed (each to its run's last line)
    stopped_s: float = 0.0  # left out of `seconds`: the time the run was stopped while the stage ran (gaps in the log)


def stage_times(log_lines: list[str]) -> list[StageTime]:
    """Stage times from the log of `python -m copolicy.repro` (`make repro`; every line
    `<ISO-8601 UTC> <text>`), which ends every stage with a `Stage 'NAME' finished: ...` line.
    A log may hold several runs (a run resumed after an interruption appends its own START ... END):
    a stage that started in a run that ended before it finished is "interrupted", and a later run's
    entry for the same stage replaces an earlier one, except that a stage an earlier run ran stays
    "ran" when the resumed run finds it up to date. A stage that `resumes the partial work kept` by
    an interrupted attempt adds that attempt's time, from its start to the last line of its run
    (the runner writes a line a minute), or a failed one's, to its own. Where a run that writes that
    line has none for longer than `STOPPED_GAP_S` while stages ran, it was stopped: that gap, less the
    heartbeat's minute, is left out of the stages running across it."""
    times: dict[str, StageTime] = {}
    began: dict[str, datetime] = {}
    interrupted_s: dict[str, float] = {}
    resuming: set[str] = set()
    stopped: dict[str, float] = {}
    last: datetime | None = None
    beating = False  # this run writes the runner's `running: ...` line (logs before it had none)

    def record(time: StageTime) -> None:
        if time.how in ("up to date", "restored from the run cache") and times.get(time.stage, time).how == "ran":
            return  # a resumed run finds up to date what an earlier run of this log ran
        times.pop(time.stage, None)
        times[time.stage] = time

    def cut_off() -> None:
        for stage in sorted(began):
            attempt = (last - began[stage]).total_seconds() - stopped.pop(stage, 0.0)
            interrupted_s[stage] = interrupted_s.get(stage, 0.0) * (stage in resuming) + attempt
            record(StageTime(stage, "interrupted", None))
        began.clear()
        resuming.clear()

    for line in log_lines:
        stamp = STAMP.match(line)
        now = _utc(stamp.group(1)) if stamp is not None else last
        if beating and began and not LOG_START.match(line) and (now - last).total_seconds() > STOPPED_GAP_S:
            for stage in began:
                stopped[stage] = stopped.get(stage, 0.0) + (now - last).total_seconds() - HEARTBEAT_S
        beating = (beating or HEARTBEAT.match(line) is not None) and not LOG_START.match(line)
        if (m := STAGE_RESUMES.match(line)) is not None:
            resuming.add(m.group(2))
        elif (m := STAGE_STARTED.match(line)) is not None:
            began[m.group(2)] = _utc(m.group(1))
        elif (m := STAGE_FINISHED.match(line)) is not None:
            name, ran, other, failed_after = m.group(2), m.group(3), m.group(4), m.group(5)
            began.pop(name, None)
            carried = interrupted_s.pop(name, 0.0) if name in resuming else 0.0
            paused = stopped.pop(name, 0.0)
            resuming.discard(name)
            if failed_after is not None:  # a failed attempt's kept work may be resumed, as a cut-off one's
                interrupted_s[name] = carried + float(failed_after) - paused
            if ran:
                record(StageTime(name, "ran", float(ran) - paused + carried, carried, paused))
            else:
                record(StageTime(name, other or "failed", None))
        elif LOG_START.match(line) or LOG_END.match(line):
            cut_off()
        last = now
    cut_off()
    return list(times.values())


def run_wall_seconds(log_lines: list[str]) -> float:
    """Wall time of the run(s) in a log: each START to its END (or to the last line before the next
    START, for a run cut off), summed over the runs a resumed log holds, less the time a run that
    writes the runner's minute line was stopped (as in `stage_times`)."""
    total, begun, last, beating = 0.0, None, None, False
    for line in log_lines:
        if (m := STAMP.match(line)) is None:
            continue
        t = _utc(m.group(1))
        if beating and begun is not None and not LOG_START.match(line) and (t - last).total_seconds() > STOPPED_GAP_S:
            total -= (t - last).total_seconds() - HEARTBEAT_S
        beating = (beating or HEARTBEAT.match(line) is not None) and not LOG_START.match(line)
        if LOG_START.match(line):
            if begun is not None:
                total += (last - begun).total_seconds()
            begun = t
        elif LOG_END.match(line) and begun is not None:
            total += (t - begun).total_seconds()
            begun = None
        last = t
    if begun is not None:
        total += (last - begun).total_seconds()
    return total


def _utc(stamp: str) -> datetime:
    return datetime.strptime(stamp, STAMP_FORMAT).replace(tzinfo=UTC)


def cpu_description(cpuinfo: str) -> str:
    """`<model name>, <n> logical CPUs, <native bf16 / AMX flags or "AVX2 only">` from /proc/cpuinfo's text."""
    models = re.findall(r"^model name\s*:\s*(.+)$", cpuinfo, flags=re.M)
    flags = set((re.search(r"^flags\s*:\s*(.+)$", cpuinfo, flags=re.M) or [None, ""])[1].split())
    native = [f for f in ("avx512_bf16", "amx_bf16", "amx_tile") if f in flags]
    isa = ", ".join(native) if native else ("AVX2 only (no native bf16)" if "avx2" in flags else "no AVX2")
    return f"{models[0].strip() if models else 'unknown CPU'}, {len(models)} logical CPUs, {isa}"


def _run(cmd: list[str], cwd: Path) -> str:
    done = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    if done.returncode != 0:
        raise PublishError(f"`{' '.join(cmd)}` failed (rc {done.returncode}): {done.stderr.strip()[-2000:]}")
    return done.stdout


def check_one_commit(root: Path, out: Path) -> str:
    """The commit the report belongs to; PublishError naming what is uncommitted or stale."""
    commit = _run(["git", "rev-parse", "HEAD"], root).strip()
    try:
        rel_out = out.resolve().relative_to(root.resolve()).as_posix()
    except ValueError:
        rel_out = None
    dirty = [
        line
        for line in _run(["git", "status", "--porcelain", "--untracked-files=no"], root).splitlines()
        if rel_out is None or not line[3:].startswith(rel_out + "/")
    ]
    if dirty:
        raise PublishError("the work tree differs from the commit (commit dvc.lock and the code first):\n" + "\n".join(dirty))
    status = json.loads(_run([sys.executable, "-m", "dvc", "status", "--json"], root) or "{}")
    if status:
        stale = ", ".join(sorted(status))
        raise PublishError(f"dvc status: stages not up to date at {commit[:12]}: {stale} (run `dvc repro` first)")
    return commit


def training_precisions(train_dir: Path) -> dict[str, str]:
    """`{policy/seed: precision}` of every training run (runs/train/<policy>/<seed>/metrics.json)."""
    return {
        f"{m.parent.parent.name}/{m.parent.name}": json.loads(m.read_text()).get("precision", "?")
        for m in sorted(train_dir.glob("*/*/metrics.json"))
    }


def provenance_lines(commit: str, profile: str, cpu: str, precisions: dict[str, str], times: list[StageTime], wall_s: float) -> list[str]:
    """The header, as markdown lines: what ran, where, and how long each stage and the run took."""
    used = ", ".join(f"{p} ({sum(v == p for v in precisions.values())} runs)" for p in sorted(set(precisions.values())))
    lines = [
        f"**Provenance.** Commit `{commit}`, profile `{profile}`, one `make repro` (`python -m copolicy.repro`: DVC's stages, "
        f"side by side where their cores allow) whose `dvc.lock` is beside this report (`dvc status` clean at that commit). "
        f"CPU: {cpu}. Training precision: {used or 'no training runs'}.",
        "",
    ]
    ran = [t for t in times if t.how == "ran" and t.seconds is not None]
    if times:
        total = sum(t.seconds for t in ran)
        restored = [t.stage for t in times if t.how in ("restored from the run cache", "up to date")]
        lines += [
            f"Stage times of the run ({len(ran)} stages ran, {total / 3600:.2f} h summed over stages, {wall_s / 3600:.2f} h wall"
            + (f"; {len(restored)} restored from the cache of an earlier run at the same inputs: {', '.join(restored)}" if restored else "")
            + "):",
            "",
            "| stage | s |",
            "|---|---|",
            *[
                f"| `{t.stage}` | {t.seconds:.0f}"
                + (f" ({t.resumed_s:.0f} of them before an interruption)" if t.resumed_s else "")
                + (f" (and {t.stopped_s:.0f} stopped, left out)" if t.stopped_s else "")
                + " |"
                for t in ran
            ],
            "",
        ]
    return lines


def publish(root: Path, out: Path, log: Path | None, cpuinfo: str) -> Path:
    """Write `out` (report.md, report.html, figures/, dvc.lock, provenance.json) atomically."""
    reports = root / "evaluation" / "reports"
    for needed in (reports / "report.md", reports / "report.html", root / "dvc.lock"):
        if not needed.is_file():
            raise PublishError(f"{needed}: missing (run `dvc repro` first)")
    commit = check_one_commit(root, out)
    profile = load_params(root / "params.yaml").profile
    log_lines = log.read_text().splitlines() if log is not None else []
    times, wall_s = stage_times(log_lines), run_wall_seconds(log_lines)
    precisions = training_precisions(root / "runs" / "train")
    header = provenance_lines(commit, profile, cpu_description(cpuinfo), precisions, times, wall_s)
    out.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    try:
        shutil.copytree(reports, staging, dirs_exist_ok=True)
        md = (staging / "report.md").read_text().split("\n", 1)
        (staging / "report.md").write_text(md[0] + "\n\n" + "\n".join(header) + "\n" + (md[1] if len(md) > 1 else ""))
        html_text = (staging / "report.html").read_text()
        block = "<p>" + header[0].replace("**Provenance.**", "<strong>Provenance.</strong>") + "</p>"
        (staging / "report.html").write_text(html_text.replace("</h1>", "</h1>\n" + re.sub(r"`([^`]*)`", r"<code>\1</code>", block), 1))
        shutil.copy2(root / "dvc.lock", staging / "dvc.lock")
        record = {"commit": commit, "profile": profile, "cpu": cpu_description(cpuinfo), "training_precision": precisions}
        record["stage_times"] = [asdict(t) for t in times]
        record["wall_s"] = wall_s
        (staging / "provenance.json").write_text(json.dumps(record, indent=2) + "\n")
        if out.exists():
            old = out.with_name(f".{out.name}.old")
            shutil.rmtree(old, ignore_errors=True)
            out.rename(old)
            staging.rename(out)
            shutil.rmtree(old)
        else:
            staging.rename(out)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    return out


def main(argv: list[str] | None = None) -> int:
    """`python -m copolicy.publish_report`: publish evaluation/reports as the default report."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--root", type=Path, default=Path("."), help="the project checkout (default: .)")
    parser.add_argument("--out", type=Path, default=Path("docs/default-report"))
    parser.add_argument("--log", type=Path, help="the log of `make repro` (copolicy.repro), for the stage-time table")
    args = parser.parse_args(argv)
    try:
        out = publish(args.root, args.out if args.out.is_absolute() else args.root / args.out, args.log, Path("/proc/cpuinfo").read_text())
    except PublishError as e:
        print(f"publish_report: {e}", file=sys.stderr)
        return 2
    print(f"publish_report: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
