"""`copolicy.repro` runs DVC's own stages side by side where their cores allow, in the pipeline's order."""

from __future__ import annotations

import io
import json
import subprocess
import sys
from pathlib import Path

import pytest

from copolicy.publish_report import stage_times
from copolicy.repro import PlannedStage, StampedOutput, dvc_command, plan, run_plan, stage_cores, stage_key, startable

WORK = """import pathlib, sys, time
name, inputs = sys.argv[1], sys.argv[2:]
if name == "fail":
    pathlib.Path("fail.started").touch()
    sys.exit(3)
begun = time.time()
together = "alone"
if name != "b":  # the two independent stages wait (up to 60 s) to see each other running
    pathlib.Path(name + ".started").touch()
    others = [p for p in ("a1", "a2", "fail") if p != name]
    while time.time() < begun + 60 and not any(pathlib.Path(o + ".started").exists() for o in others):
        time.sleep(0.05)
    together = "together" if any(pathlib.Path(o + ".started").exists() for o in others) else "alone"
text = "".join(open(i).read() for i in inputs)
open(name + ".txt", "w").write(f"{begun} {time.time()} {together}\\n" + text)
"""


def _project(tmp_path: Path, first: str) -> Path:
    """A git + DVC project: stages `first` and `a2` (independent), then `b` reading both outputs."""
    repo = tmp_path / "p"
    repo.mkdir()
    (repo / "work.py").write_text(WORK)
    py = sys.executable
    (repo / "dvc.yaml").write_text(
        "stages:\n"
        f"  {first}:\n    cmd: {py} work.py {first}\n    deps: [work.py]\n    outs: [{first}.txt]\n"
        f"  a2:\n    cmd: {py} work.py a2\n    deps: [work.py]\n    outs: [a2.txt]\n"
        f"  b:\n    cmd: {py} work.py b {first}.txt a2.txt\n    deps: [{first}.txt, a2.txt]\n    outs: [b.txt]\n"
    )
    for argv in (["git", "init", "-q"], [py, "-m", "dvc", "init", "-q"]):
        subprocess.run(argv, cwd=repo, check=True, capture_output=True)
    return repo


def _one_core_for_a(name: str, cmd: str) -> int:
    return 2 if name == "b" else 1


def _run(repo: Path) -> tuple[int, list[str]]:
    text = io.StringIO()
    rc = run_plan(plan(repo, [], _one_core_for_a), 2, dvc_command, StampedOutput(text), repo)
    return rc, text.getvalue().splitlines()


def test_stage_cores_gives_a_training_stage_its_threads_and_any_other_stage_every_core():
    assert stage_cores("copolicy train --params params.yaml --policy gmp --seed 0", 1, 2) == 1
    assert stage_cores("copolicy train --policy gmp", 8, 2) == 2
    assert stage_cores("copolicy evaluate --row gmp --out runs/eval/gmp", 1, 2) == 2


def test_startable_fills_free_cores_in_order_and_waits_for_upstream_stages():
    train = [PlannedStage(f"train@{i}", frozenset({"build"}), 1) for i in range(3)]
    evaluate = PlannedStage("evaluate", frozenset({"train@0"}), 2)
    assert startable([*train, evaluate], set(), 0, 2) == []  # nothing before `build`
    assert startable([*train, evaluate], {"build"}, 0, 2) == train[:2]
    assert startable([train[2], evaluate], {"build", "train@0"}, 1, 2) == [train[2]]  # evaluate needs both cores
    assert startable([evaluate], {"build", "train@0"}, 1, 2) == []
    assert startable([evaluate], {"build", "train@0"}, 0, 2) == [evaluate]
    assert startable([PlannedStage("wide", frozenset(), 8)], set(), 0, 2) == [PlannedStage("wide", frozenset(), 8)]


def test_plan_orders_upstream_first_and_names_each_stages_upstream(tmp_path):
    stages = plan(_project(tmp_path, "a1"), [], _one_core_for_a)
    assert [(s.name, sorted(s.upstream), s.cores) for s in stages] == [("a1", [], 1), ("a2", [], 1), ("b", ["a1", "a2"], 2)]
    assert [s.name for s in plan(tmp_path / "p", ["a2"], _one_core_for_a)] == ["a2"]


def test_one_core_stages_run_side_by_side_and_dvc_records_every_stage(tmp_path):
    repo = _project(tmp_path, "a1")
    rc, log = _run(repo)
    assert rc == 0, "\n".join(log)
    a1, a2, b = ((repo / f"{n}.txt").read_text().split()[:3] for n in ("a1", "a2", "b"))
    assert a1[2] == a2[2] == "together", "the two one-core stages did not run at the same time"
    assert float(b[0]) >= max(float(a1[1]), float(a2[1])), "b started before the stages it reads finished"
    assert sorted((t.stage, t.how) for t in stage_times(log)) == [("a1", "ran"), ("a2", "ran"), ("b", "ran")]
    status = subprocess.run([sys.executable, "-m", "dvc", "status", "--json"], cwd=repo, capture_output=True, text=True, check=True)
    assert json.loads(status.stdout) == {}
    assert "b" in (repo / "dvc.lock").read_text() and "a1" in (repo / "dvc.lock").read_text()
    rc, again = _run(repo)  # a rerun resumes: nothing runs twice
    assert rc == 0 and [t.how for t in stage_times(again)] == ["up to date"] * 3


def test_a_failed_stage_stops_the_run_before_its_dependants(tmp_path):
    rc, log = _run(_project(tmp_path, "fail"))
    assert rc != 0
    times = {t.stage: t.how for t in stage_times(log)}
    assert times["fail"] == "failed" and times["a2"] == "ran" and "b" not in times
    assert log[-1].endswith("not started after the failure: b")


@pytest.mark.parametrize("cores", [0])
def test_main_rejects_fewer_than_one_core(cores, capsys):
    from copolicy.repro import main

    with pytest.raises(SystemExit) as exc:
        main(["--cores", str(cores), "--dry"])
    assert exc.value.code == 2 and "expected at least 1" in capsys.readouterr().err


COUNT = """import pathlib, sys
from infra.resume_store import keep_copy, restore_copy, store_from_env
store, work = store_from_env(), pathlib.Path("count.out")
work.mkdir()  # DVC removed the output before running the stage
state = work / "state"
if store is not None:
    restore_copy(store, state)
done = int((state / "n").read_text()) if state.exists() else 0
ran = []
for n in range(done + 1, 6):
    ran.append(n)
    state.mkdir(exist_ok=True)
    (state / "n").write_text(str(n))
    if store is not None:
        keep_copy(state, store, f"n{n}")
    if n == 3 and pathlib.Path("crash.once").exists():
        pathlib.Path("crash.once").unlink()
        sys.exit(9)
(work / "ran.txt").write_text(" ".join(map(str, ran)))
"""


def _counting_project(tmp_path: Path) -> Path:
    """A git + DVC project with one stage that counts to 5, keeping each count in its resume store."""
    repo = tmp_path / "p"
    repo.mkdir()
    (repo / "count.py").write_text(COUNT)
    (repo / "dvc.yaml").write_text(f"stages:\n  count:\n    cmd: {sys.executable} count.py\n    deps: [count.py]\n    outs: [count.out]\n")
    for argv in (["git", "init", "-q"], [sys.executable, "-m", "dvc", "init", "-q"]):
        subprocess.run(argv, cwd=repo, check=True, capture_output=True)
    return repo


def _run_counting(repo: Path, stores: Path) -> tuple[int, list[str]]:
    text = io.StringIO()
    stages = plan(repo, [], lambda name, cmd: 1, resumable=lambda cmd: "count.py" in cmd)
    rc = run_plan(stages, 1, dvc_command, StampedOutput(text), repo, resume_root=stores)
    return rc, text.getvalue().splitlines()


def test_a_stage_cut_off_resumes_from_the_work_it_kept_under_its_run_cache_key(tmp_path):
    repo, stores = _counting_project(tmp_path), tmp_path / "stores"
    key = stage_key(repo, "count")
    (repo / "crash.once").touch()
    rc, first = _run_counting(repo, stores)
    assert rc != 0 and (stores / key / "latest.json").exists(), "\n".join(first)
    rc, second = _run_counting(repo, stores)  # DVC removes count.out, the store gives back count 3
    assert rc == 0, "\n".join(second)
    assert (repo / "count.out" / "ran.txt").read_text() == "4 5"
    assert any(f"resumes the partial work kept in {stores / key}" in line for line in second)
    assert not (stores / key).exists()  # finished: the run cache holds it now
    (times,) = stage_times(first + second)
    assert times.how == "ran" and times.resumed_s > 0 and times.seconds > times.resumed_s
    # the key is DVC's own: the run cache holds the finished stage under it
    assert (repo / ".dvc" / "cache" / "runs" / key[:2] / key).is_dir()


def test_a_changed_dependency_gives_the_stage_a_fresh_store(tmp_path):
    repo, stores = _counting_project(tmp_path), tmp_path / "stores"
    (repo / "crash.once").touch()
    before = stage_key(repo, "count")
    assert _run_counting(repo, stores)[0] != 0
    (repo / "count.py").write_text(COUNT + "# edited\n")  # what it computes may differ now
    assert stage_key(repo, "count") != before
    rc, log = _run_counting(repo, stores)
    assert rc == 0 and (repo / "count.out" / "ran.txt").read_text() == "1 2 3 4 5", "\n".join(log)
    assert (stores / before / "latest.json").exists()  # the old key's work is left, never resumed by the new code
