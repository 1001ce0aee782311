"""A copy of this checkout's files (tracked and untracked, not ignored) as a fresh git repository,
for tests that run DVC on the real dvc.yaml without touching the work tree."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DATA_FOLDERS = ("datasets", "runs", "docs")  # outputs and reports: a copy starts without them


def copy_project(dest: Path, profile: str | None = None) -> Path:
    """`dest` holding the project's source, params and dvc.yaml (no dvc.lock, no data), committed
    to a new git repository; `profile` rewrites `params.yaml`'s active profile."""
    listed = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=ROOT, capture_output=True, text=True, check=True)
    for name in listed.stdout.splitlines():
        source = ROOT / name
        if name == "dvc.lock" or name.split("/")[0] in DATA_FOLDERS or not source.is_file():
            continue
        (dest / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(source, dest / name)
    if profile is not None:
        params = dest / "params.yaml"
        params.write_text(params.read_text().replace("\nprofile: default\n", f"\nprofile: {profile}\n", 1))
    git(dest, "init", "-q")
    git(dest, "add", "-A")
    git(dest, "-c", "user.name=test", "-c", "user.email=test@localhost", "commit", "-q", "-m", "copy")
    return dest


def git(cwd: Path, *args: str) -> None:
    subprocess.run(["git", *args], cwd=cwd, check=True, capture_output=True)


def dvc(cwd: Path, *args: str) -> str:
    """Run the venv's `dvc` in `cwd` (the venv's `copolicy` on PATH); its stdout and stderr."""
    bin_dir = Path(sys.executable).parent
    env = {**os.environ, "DVC_NO_ANALYTICS": "1", "PATH": f"{bin_dir}{os.pathsep}{os.environ.get('PATH', '')}"}
    result = subprocess.run([str(bin_dir / "dvc"), *args], cwd=cwd, env=env, capture_output=True, text=True)
    if result.returncode:
        raise AssertionError(f"dvc {' '.join(args)} in {cwd} failed ({result.returncode}):\n{result.stdout}\n{result.stderr}")
    return result.stdout + result.stderr
