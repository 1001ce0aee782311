"""DVC's dependencies follow the code: every project file a stage's command can import is a dep,
and `dvc status` sees an edit to such a file but not an edit to a file the stage never imports."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from copolicy import stage_deps
from copolicy.stage_deps import DATA_READ_BY, ROOT, compress, covered, dvc_stages, files_read_by, import_closure, missing_deps
from tests.copolicy.project_copy import copy_project, dvc

pytestmark = pytest.mark.xdist_group("stage-deps")  # these tests share one worker: the module fixture reads every DVC stage once


@pytest.fixture(scope="module")
def stages():
    return dvc_stages()


def test_every_stage_lists_every_project_file_its_command_can_import(stages):
    problems = missing_deps(stages)
    assert not problems, "stages that can import project files outside their deps (run `make deps` to regenerate dvc.yaml):\n" + "\n".join(
        problems
    )


def test_the_walk_follows_lazy_imports_inside_functions():
    # `copolicy.commands.collect` imports the collector only inside its handler
    files = {str(p) for p in import_closure(["copolicy.commands.collect"])}
    assert "pipeline/record/collect.py" in files
    assert "pipeline/__init__.py" in files and "pipeline/record/__init__.py" in files  # enclosing packages run too
    assert "training/trainer.py" not in files


def test_a_missing_module_is_named_with_its_stage(stages):
    collect = next(s for s in stages if s.name == "collect")
    trimmed = [
        stage_deps.Stage(collect.address, collect.name, collect.cmd, tuple(d for d in collect.deps if d != "pipeline/record"), collect.outs)
    ]
    problems = missing_deps(trimmed)
    assert f"{collect.address}: pipeline/record/collect.py" in problems


def test_stages_are_read_while_a_repro_beside_them_is_halfway_through_dvc_lock(tmp_path, stages):
    # `.ci/run` runs the tests beside a smoke `dvc repro` in the same clone, which rewrites dvc.lock in place
    for name in ("dvc.yaml", "params.yaml"):
        (tmp_path / name).write_text((ROOT / name).read_text())
    (tmp_path / "dvc.lock").write_text("schema: '2.0'\nstages:\n  collect:\n    cmd: copol")
    assert dvc_stages(tmp_path) == stages


def test_the_parameter_loader_imports_no_implementation_code():
    files = {str(p) for p in import_closure(["copolicy.params"])}
    heavy = {"cocreation/anchors/bank.py", "pipeline/dataset/build.py", "pipeline/dataset/perception.py", "pipeline/teleop/operator.py"}
    assert not files & heavy
    assert all(
        Path(f).name in {"__init__.py", "config.py", "config_loading.py", "params.py", "pitch.py", "modes.py", "styles.py"} for f in files
    ), files


def test_every_module_that_reads_beside_its_own_file_declares_that_data():
    readers = {
        str(path.relative_to(ROOT).as_posix())
        for package in stage_deps.PROJECT_PACKAGES
        for path in (ROOT / package).rglob("*.py")
        if "__file__" in path.read_text() and path.name != "stage_deps.py"
    }
    assert readers == set(DATA_READ_BY), "a module reads project data by its own path: declare the folder in stage_deps.DATA_READ_BY"
    evaluate = next(s for s in dvc_stages() if s.name == "evaluate")
    assert "evaluation/suites" in files_read_by(evaluate.cmd)


def test_compress_keeps_a_folder_only_when_every_module_in_it_is_read():
    files = {str(p.relative_to(ROOT).as_posix()) for p in (ROOT / "pipeline/sim").rglob("*.py")}
    assert "pipeline/sim" in compress(files, [])
    partial = files - {"pipeline/sim/world.py"}
    entries = compress(partial, [])
    assert "pipeline/sim" not in entries and "pipeline/sim/mjcf.py" in entries
    assert covered("pipeline/sim/mjcf.py", ["pipeline/sim"]) and not covered("pipeline/simx.py", ["pipeline/sim"])
    # a folder that holds a stage's output is never a dependency
    assert "pipeline/sim" not in compress(files, ["pipeline/sim/out"])


def test_dvc_status_sees_an_edit_to_an_imported_module_and_not_to_another(tmp_path, stages):
    """A copy of the project with the `anchors` stage committed as run: an edit to a module the
    stage imports makes `dvc status` list it; an edit to a module it never imports leaves it cached."""
    work = copy_project(tmp_path / "project")
    (work / "datasets/anchors").mkdir(parents=True)
    (work / "datasets/anchors/bank.json").write_text("{}")
    dvc(work, "commit", "--force", "--quiet", "anchors")
    assert "anchors" not in dvc(work, "status", "anchors")

    anchors = next(s for s in stages if s.name == "anchors")
    read = files_read_by(anchors.cmd)
    imported, untouched = "cocreation/anchors/embedding.py", "training/trainer.py"
    assert imported in read and untouched not in read

    (work / untouched).write_text((work / untouched).read_text() + "\n# an edit\n")
    assert "anchors" not in dvc(work, "status", "anchors")
    (work / imported).write_text((work / imported).read_text() + "\n# an edit\n")
    assert re.search(r"^anchors:", dvc(work, "status", "anchors"), re.M)
