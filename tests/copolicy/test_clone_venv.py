"""Two clones on one machine share the dependencies and still each run their own code."""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
from pathlib import Path

import pytest

from tests.copolicy.project_copy import ROOT, copy_project


def _shared_venv() -> Path:
    """The shared dependency venv `make setup` built for this lock file (the Makefile's SHARED_VENV)."""
    cache = Path(os.environ.get("COPOLICY_VENV_CACHE") or Path.home() / ".cache" / "copolicy")
    return cache / f"venv-{hashlib.sha256((ROOT / 'requirements.lock').read_bytes()).hexdigest()[:16]}"


def _run(*cmd: str | Path, cwd: Path) -> str:
    done = subprocess.run([str(c) for c in cmd], cwd=cwd, capture_output=True, text=True)
    assert done.returncode == 0, f"{cmd} failed ({done.returncode}):\n{done.stdout}\n{done.stderr}"
    return done.stdout.strip()


@pytest.mark.heavy
def test_each_clone_runs_its_own_code_on_the_shared_dependencies(tmp_path):
    shared = _shared_venv()
    assert (shared / ".complete").is_file(), f"{shared}: `make setup` builds it"
    python = shutil.which("python3.11")
    assert python, "python3.11 on PATH"
    clones = [copy_project(tmp_path / name) for name in ("a", "b")]
    for clone in clones:
        _run(clone / "scripts" / "clone_venv.sh", python, shared, clone / ".venv", cwd=clone)
    # after b's set-up, a still imports a's code, from any working directory, and its scripts run a's python
    for clone in clones:
        where = _run(clone / ".venv" / "bin" / "python", "-c", "import copolicy; print(copolicy.__file__)", cwd=tmp_path)
        assert Path(where) == clone / "copolicy" / "__init__.py"
        assert _run(clone / ".venv" / "bin" / "copolicy", "--help", cwd=tmp_path).startswith("usage: copolicy")
        assert (clone / ".venv" / "bin" / "dvc").read_text().startswith(f"#!{clone / '.venv' / 'bin' / 'python'}\n")
        assert _run(clone / ".venv" / "bin" / "dvc", "--version", cwd=tmp_path)
    assert not list((shared / "lib" / "python3.11" / "site-packages").glob("copolicy-*.dist-info")), "the shared venv holds no clone's code"
