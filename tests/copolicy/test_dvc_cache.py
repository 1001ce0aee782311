"""A DVC cache outside the work tree (`make setup` -> `make dvc-cache`): a fresh clone on the same
machine restores a finished stage from it instead of running the stage again."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from tests.copolicy.project_copy import copy_project, dvc, git

STAGE = "scenarios@default"  # a real stage of dvc.yaml that needs no data (smoke profile: seconds)
OUTPUT = "runs/scenarios/default.json"


def configure_cache(clone: Path, cache: Path) -> None:
    """The Makefile's own step, with the test's venv and cache folder."""
    venv = Path(sys.executable).parent.parent
    subprocess.run(["make", "-s", "-C", str(clone), "dvc-cache", f"VENV={venv}", f"DVC_CACHE={cache}"], check=True, capture_output=True)


def test_a_second_clone_restores_a_finished_stage_from_the_cache_outside_the_work_tree(tmp_path):
    cache = tmp_path / "cache"
    first = copy_project(tmp_path / "first", profile="smoke")
    second = tmp_path / "second"
    git(tmp_path, "clone", "-q", str(first), str(second))
    for clone in (first, second):
        configure_cache(clone, cache)
        assert f"dir = {cache}" in (clone / ".dvc/config.local").read_text()

    ran = dvc(first, "repro", "--single-item", STAGE)
    assert f"Running stage '{STAGE}'" in ran
    restored = dvc(second, "repro", "--single-item", STAGE)
    assert f"Running stage '{STAGE}'" not in restored, restored
    assert f"Stage '{STAGE}' is cached - skipping run, checking out outputs" in restored, restored
    assert (second / OUTPUT).read_bytes() == (first / OUTPUT).read_bytes()
    assert not (second / ".dvc/cache").exists()  # nothing was cached inside the clone
