"""Output folders a command owns, so that no command ever deletes data it did not write.

Every folder a `copolicy` command writes carries a marker file, `.copolicy-output.json`, naming
the command that wrote it. Before writing, a command claims its output:

- an output that equals, contains or lies inside one of the command's inputs is refused (a build
  into the folder that holds its raw recordings would replace them; an evaluation written into the
  checkpoint it reads would overwrite the training run's files), even with `--force`;
- a path that is a file is refused;
- an existing, non-empty folder is refused unless its marker names the same command (a previous
  output being replaced, or an interrupted run being resumed) or `force` is given.

DVC removes a stage's outputs before it runs, so stages always meet a fresh path.
"""

from __future__ import annotations

import contextlib
import json
from collections.abc import Iterable, Iterator
from pathlib import Path

from infra.atomic import atomic_directory, atomic_write_json

MARKER = ".copolicy-output.json"


class OutputError(ValueError):
    """An output path a command may not write; the message names the path and what to do."""


def owner_of(path: Path | str) -> str | None:
    """The command named by `path`'s marker, or None if it has none (or an unreadable one)."""
    marker = Path(path) / MARKER
    try:
        return json.loads(marker.read_text()).get("command")
    except (FileNotFoundError, NotADirectoryError, json.JSONDecodeError, AttributeError):
        return None


def _contains(outer: Path, inner: Path) -> bool:
    return outer == inner or outer in inner.parents


def claim_output(
    path: Path | str, command: str, inputs: Iterable[Path | str | None] = (), force: bool = False, option: str = "--out"
) -> Path:
    """Check that `command` may write the folder `path` (module doc); returns it resolved."""
    path = Path(path)
    resolved = path.expanduser().resolve()
    for item in inputs:
        if item is None:
            continue
        source = Path(item).expanduser().resolve()
        inside = not source.is_file() and source in resolved.parents
        if _contains(resolved, source) or inside:
            relation = "is" if resolved == source else ("lies inside" if inside else "contains")
            raise OutputError(
                f"{option} {path}: {relation} the input {item}; `copolicy {command}` never writes into what it reads "
                "(--force or not). Choose an output folder outside its inputs"
            )
    if resolved.is_file():
        raise OutputError(f"{option} {path}: is a file; expected a folder for `copolicy {command}` to write")
    above = next((p for p in resolved.parents if p.exists()), None)
    if above is not None and not above.is_dir():
        raise OutputError(f"{option} {path}: {above} is a file, so no folder can be made under it")
    if resolved.is_dir() and any(resolved.iterdir()) and not force:
        owner = owner_of(resolved)
        if owner != command:
            what = f"written by `copolicy {owner}`" if owner else f"not a copolicy output (no {MARKER})"
            raise OutputError(
                f"{option} {path}: the folder is not empty and {what}; choose a new or empty folder, "
                f"or pass --force to let `copolicy {command}` replace it"
            )
    return resolved


def own_output(
    path: Path | str, command: str, inputs: Iterable[Path | str | None] = (), force: bool = False, option: str = "--out"
) -> Path:
    """Claim `path` for a command that writes into it as it goes (and resumes there): check it
    (`claim_output`), create it and mark it at once; returns it."""
    claim_output(path, command, inputs, force, option)
    mark_output(path, command)
    return Path(path)


def mark_output(path: Path | str, command: str) -> None:
    """Write the marker naming `command` into the folder `path` (created if missing)."""
    Path(path).mkdir(parents=True, exist_ok=True)
    atomic_write_json(Path(path) / MARKER, {"command": command})


@contextlib.contextmanager
def atomic_output(path: Path | str, command: str, inputs: Iterable[Path | str | None] = (), force: bool = False) -> Iterator[Path]:
    """`infra.atomic.atomic_directory` for a command: `path` is claimed first (nothing is
    touched if it may not be written) and the result carries `command`'s marker."""
    claim_output(path, command, inputs, force)
    with atomic_directory(path) as tmp:
        yield tmp
        mark_output(tmp, command)
