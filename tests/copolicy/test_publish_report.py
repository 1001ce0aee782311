"""The reference report is published only from a clean commit whose stages DVC finds up to date."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from copolicy.publish_report import PublishError, cpu_description, publish, run_wall_seconds, stage_times

ROOT = Path(__file__).resolve().parents[2]
CPUINFO = "processor\t: 0\nmodel name\t: AMD EPYC\nflags\t\t: fpu avx2 avx512f avx512_bf16\n\nprocessor\t: 1\nmodel name\t: AMD EPYC\nflags\t\t: fpu avx2\n"


def test_stage_times_follow_the_log_across_an_interrupted_and_a_resumed_run():
    log = [
        "2026-12-20T01:00:00Z START commit abc",
        "2026-12-20T01:00:01Z Stage 'collect@0' started (1/3, 2 cores)",
        "2026-12-20T01:00:05Z Stage 'collect@0' finished: restored from the run cache",
        "2026-12-20T01:00:06Z Stage 'train@gmp-0' started (2/3, 1 core)",
        "2026-12-20T01:00:06Z Stage 'train@gmp-1' started (3/3, 1 core)",
        "2026-12-20T01:00:07Z [train@gmp-0] Running stage 'train@gmp-0':",
        "2026-12-20T01:06:10Z Stage 'train@gmp-0' finished: ran in 364.0 s",
        "2026-12-20T01:07:00Z [train@gmp-1] some output",  # cut off here: no END line
        "2026-12-20T03:00:00Z START commit abc",
        "2026-12-20T03:00:01Z Stage 'collect@0' finished: up to date",
        "2026-12-20T03:00:02Z Stage 'train@gmp-0' finished: up to date",
        "2026-12-20T03:05:03Z Stage 'train@gmp-1' finished: ran in 300.0 s",
        "2026-12-20T03:05:04Z END rc 0",
    ]
    times = {t.stage: t for t in stage_times(log)}
    assert times["train@gmp-1"].how == "ran" and times["train@gmp-1"].seconds == 300.0  # the resumed run's, not the cut-off one
    assert times["train@gmp-0"].how == "ran" and times["train@gmp-0"].seconds == 364.0  # ran before the interruption
    assert times["collect@0"].how == "up to date" and times["collect@0"].seconds is None
    first_run_only = stage_times(log[:8])
    assert [(t.stage, t.how, t.seconds) for t in first_run_only] == [
        ("collect@0", "restored from the run cache", None),
        ("train@gmp-0", "ran", 364.0),
        ("train@gmp-1", "interrupted", None),
    ]
    assert run_wall_seconds(log) == 420.0 + 304.0  # the cut-off run to its last line, then the resumed run


def test_a_stage_that_resumed_kept_work_adds_the_interrupted_attempts_time_and_a_restart_does_not():
    log = [
        "2026-12-20T01:00:00Z START commit abc",
        "2026-12-20T01:00:00Z Stage 'train@gmp-0' keeps its partial work in /c/resume/k0",
        "2026-12-20T01:00:00Z Stage 'train@gmp-0' started (1/2, 1 core)",
        "2026-12-20T01:00:00Z Stage 'train@gmp-1' started (2/2, 1 core)",
        "2026-12-20T01:59:00Z running: train@gmp-0 (59 min), train@gmp-1 (59 min)",  # cut off after this line
        "2026-12-20T03:00:00Z START commit abc",
        "2026-12-20T03:00:00Z Stage 'train@gmp-0' resumes the partial work kept in /c/resume/k0",
        "2026-12-20T03:00:00Z Stage 'train@gmp-0' started (1/2, 1 core)",
        "2026-12-20T03:00:00Z Stage 'train@gmp-1' started (2/2, 1 core)",  # kept nothing: starts again
        "2026-12-20T03:10:00Z Stage 'train@gmp-0' finished: ran in 600.0 s",
        "2026-12-20T04:00:00Z Stage 'train@gmp-1' finished: ran in 3600.0 s",
        "2026-12-20T04:00:01Z END rc 0",
    ]
    times = {t.stage: t for t in stage_times(log)}
    assert (times["train@gmp-0"].seconds, times["train@gmp-0"].resumed_s) == (600.0 + 3540.0, 3540.0)
    assert (times["train@gmp-1"].seconds, times["train@gmp-1"].resumed_s) == (3600.0, 0.0)


def test_the_time_a_run_was_stopped_is_left_out_of_its_stages_and_its_wall_time():
    log = [
        "2026-12-20T01:00:00Z START commit abc",
        "2026-12-20T01:00:00Z Stage 'train@gmp-0' started (1/2, 1 core)",
        "2026-12-20T01:01:00Z running: train@gmp-0 (1 min)",
        "2026-12-20T01:02:00Z running: train@gmp-0 (2 min)",  # then SIGSTOP for 25 min
        "2026-12-20T01:28:00Z running: train@gmp-0 (28 min)",
        "2026-12-20T01:30:00Z Stage 'train@gmp-0' finished: ran in 1800.0 s",
        "2026-12-20T01:30:00Z Stage 'report' started (2/2, 2 cores)",
        "2026-12-20T01:30:30Z Stage 'report' finished: ran in 30.0 s",
        "2026-12-20T01:30:30Z END rc 0",
    ]
    times = {t.stage: t for t in stage_times(log)}
    assert (times["train@gmp-0"].seconds, times["train@gmp-0"].stopped_s) == (1800.0 - 1500.0, 1500.0)
    assert (times["report"].seconds, times["report"].stopped_s) == (30.0, 0.0)
    assert run_wall_seconds(log) == 1830.0 - 1500.0
    without_heartbeats = [line for line in log if " running: " not in line]  # a log before the runner wrote them
    assert {t.stage: t.seconds for t in stage_times(without_heartbeats)}["train@gmp-0"] == 1800.0


def test_a_failed_stage_is_not_a_stage_time():
    log = [
        "2026-12-20T01:00:00Z START commit abc",
        "2026-12-20T01:00:09Z Stage 'build' finished: failed (rc 2) after 9.0 s",
        "2026-12-20T01:00:10Z END rc 2",
    ]
    assert [(t.stage, t.how, t.seconds) for t in stage_times(log)] == [("build", "failed", None)]


def test_cpu_description_names_the_native_bf16_flags():
    assert cpu_description(CPUINFO) == "AMD EPYC, 2 logical CPUs, avx512_bf16"
    assert "AVX2 only" in cpu_description(CPUINFO.replace(" avx512f avx512_bf16", ""))


def _git(repo: Path, *args: str) -> None:
    subprocess.run(["git", *args], cwd=repo, check=True, capture_output=True)


def _dvc(repo: Path, *args: str) -> None:
    subprocess.run([sys.executable, "-m", "dvc", *args], cwd=repo, check=True, capture_output=True)


@pytest.fixture
def project(tmp_path) -> Path:
    """A git + DVC project with one stage run, a report and a training run's metrics, committed."""
    repo = tmp_path / "p"
    (repo / "evaluation" / "reports" / "figures").mkdir(parents=True)
    _git(repo, "init", "-q")
    _git(repo, "config", "user.email", "t@example.org")
    _git(repo, "config", "user.name", "t")
    _dvc(repo, "init", "-q")
    shutil.copy(ROOT / "params.yaml", repo / "params.yaml")
    (repo / "a.txt").write_text("input\n")
    (repo / "dvc.yaml").write_text("stages:\n  copy:\n    cmd: cp a.txt b.txt\n    deps: [a.txt]\n    outs: [b.txt]\n")
    _dvc(repo, "repro", "-q")
    reports = repo / "evaluation" / "reports"
    (reports / "report.md").write_text("# Title\n\nbody\n")
    (reports / "report.html").write_text("<html><body><h1>Title</h1><p>body</p></body></html>")
    (reports / "figures" / "f.png").write_bytes(b"png")
    metrics = repo / "runs" / "train" / "gmp" / "0" / "metrics.json"
    metrics.parent.mkdir(parents=True)
    metrics.write_text(json.dumps({"precision": "bf16"}))
    (repo / ".gitignore").write_text("/b.txt\n/runs\n/evaluation/reports\n")
    _git(repo, "add", "-A")
    _git(repo, "commit", "-q", "-m", "run")
    return repo


def test_publish_writes_the_report_with_its_commit_cpu_and_lock(project, tmp_path):
    log = tmp_path / "run.log"
    log.write_text(
        "2026-12-20T01:00:00Z START commit x\n2026-12-20T01:00:31Z Stage 'copy' finished: ran in 30.2 s\n2026-12-20T01:00:40Z END rc 0\n"
    )
    out = publish(project, project / "docs" / "default-report", log, CPUINFO)
    commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=project, capture_output=True, text=True).stdout.strip()
    md = (out / "report.md").read_text()
    assert md.startswith("# Title\n\n**Provenance.** Commit `" + commit) and "avx512_bf16" in md and "bf16 (1 runs)" in md
    assert "| `copy` | 30 |" in md and "0.01 h wall" in md and md.rstrip().endswith("body")
    assert f"<code>{commit}</code>" in (out / "report.html").read_text()
    assert (out / "dvc.lock").read_text() == (project / "dvc.lock").read_text() and (out / "figures" / "f.png").is_file()
    assert json.loads((out / "provenance.json").read_text())["commit"] == commit
    # republishing over its own output is allowed (the output folder does not make the tree dirty)
    assert publish(project, out, None, CPUINFO) == out


def test_publish_refuses_a_dirty_tree_and_a_stale_stage_and_writes_nothing(project):
    out = project / "docs" / "default-report"
    (project / "params.yaml").write_text((project / "params.yaml").read_text() + "\n")
    with pytest.raises(PublishError, match=r"(?s)work tree differs.*params.yaml"):
        publish(project, out, None, CPUINFO)
    _git(project, "checkout", "--", "params.yaml")
    (project / "a.txt").write_text("changed input\n")
    _git(project, "commit", "-q", "-am", "new input, not reproduced")
    with pytest.raises(PublishError, match="stages not up to date at .*: copy"):
        publish(project, out, None, CPUINFO)
    assert not out.exists()
