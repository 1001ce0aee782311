"""A stage's partial work kept outside the work tree, so that an interrupted stage resumes.

DVC deletes a stage's outputs before it runs it again (`dvc repro`; outputs marked `persist` would
stay, but DVC keeps no run cache for such a stage), so a training run cut off after 800 of 1,000
steps would restart from step 0 — and a default run spans more than one working window.
`python -m copolicy.repro` therefore gives every stage it starts a folder of its own,
`<resume root>/<DVC run-cache key of the stage>`, in the environment variable `RESUME_ENV`, and
removes it when the stage has succeeded. The key is DVC's hash of the stage's command, the hashes
of its dependencies and its params (`copolicy.repro.stage_key`): a copy is found again only by a
stage that would compute the same thing, and any change to its code, data or params gives it a new,
empty folder.

A command that checkpoints (`copolicy train`) keeps a copy of its newest checkpoint there
(`keep_copy`) and, starting on an empty output, restores it (`restore_copy`); a resumed run
continues exactly as an uninterrupted one would (the trainer's resumption is exact), so the
stage's outputs do not depend on where it was interrupted. Files are hard links where the store
and the work tree share a file system (a checkpoint's files are written once and never modified),
copies otherwise.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
from pathlib import Path

from infra.atomic import TEMP_SUFFIX, atomic_write_json

RESUME_ENV = "COPOLICY_RESUME_DIR"
LATEST = "latest.json"  # {"dir": NAME}: the complete copy in the store


def store_from_env() -> Path | None:
    """The folder `RESUME_ENV` names (set by `python -m copolicy.repro` for the stage it runs), or None."""
    value = os.environ.get(RESUME_ENV, "").strip()
    return Path(value) if value else None


def _link_or_copy(source: str, target: str) -> None:
    try:
        os.link(source, target)
    except OSError:
        shutil.copy2(source, target)


def keep_copy(source: Path, store: Path, name: str) -> None:
    """Make folder `source` the store's copy, as `store/name`: written beside, then named in
    `store/latest.json` (atomic), then the previous copy removed — an interruption at any point
    leaves one complete copy named there."""
    store.mkdir(parents=True, exist_ok=True)
    partial = store / f".{name}{TEMP_SUFFIX}"
    shutil.rmtree(partial, ignore_errors=True)
    shutil.copytree(source, partial, copy_function=_link_or_copy)
    shutil.rmtree(store / name, ignore_errors=True)
    partial.rename(store / name)
    atomic_write_json(store / LATEST, {"dir": name})
    for older in store.iterdir():
        if older.is_dir() and older.name != name:
            shutil.rmtree(older)


def latest_copy(store: Path) -> Path | None:
    """The store's complete copy, or None when it holds none (or its pointer is unreadable)."""
    with contextlib.suppress(FileNotFoundError, NotADirectoryError, json.JSONDecodeError, KeyError, TypeError):
        copy = store / json.loads((store / LATEST).read_text())["dir"]
        if copy.is_dir():
            return copy
    return None


def restore_copy(store: Path, target: Path) -> bool:
    """Copy the store's complete copy to `target` (which must not exist; written beside it, then
    renamed); False when the store holds none."""
    copy = latest_copy(store)
    if copy is None:
        return False
    partial = target.with_name(f".{target.name}{TEMP_SUFFIX}")
    shutil.rmtree(partial, ignore_errors=True)
    shutil.copytree(copy, partial, copy_function=_link_or_copy)
    partial.rename(target)
    return True
