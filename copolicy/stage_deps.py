"""The project files a DVC stage's command can read, found by walking its import graph.

A stage's command is `copolicy SUBCOMMAND ...`; its handler lives in one module of
`copolicy.commands`. The stage can execute `copolicy/cli.py` (which parses the command line) and
every project module reachable from the handler's module through `import` statements anywhere in
a module's body — lazy imports inside functions included, so the graph over-approximates what one
run executes, never under-approximates it. A package's `__init__.py` counts whenever one of its
modules is imported. Data a module reads from beside its own file (`Path(__file__)`) is declared
in `DATA_READ_BY`. The walk is static (`ast`): nothing is imported.

`python -m copolicy.stage_deps --write` (`make deps`) rewrites the code part of every stage's
`deps` in `dvc.yaml` from the graph; `--check` (and `tests/copolicy/test_stage_deps.py`) fails
naming each stage and each project file it can read that its `deps` do not cover. A stage's
other dependencies (datasets, runs, checkpoints) are kept as written.
"""

from __future__ import annotations

import argparse
import ast
import shlex
import shutil
import sys
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from functools import cache
from pathlib import Path, PurePosixPath
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from dvc.repo import Repo

ROOT = Path(__file__).resolve().parents[1]
PROJECT_PACKAGES = ("copolicy", "infra", "pipeline", "training", "evaluation", "cocreation")
ENTRY_MODULE = "copolicy.cli"  # parses every stage's command line

# Project data a module reads from the folder it sits in (module file -> folders), because no
# import names it. tests/copolicy/test_stage_deps.py checks that every module using `__file__` is here.
DATA_READ_BY = {
    "evaluation/scenarios.py": ("evaluation/suites",),
    "cocreation/sessions.py": ("cocreation/session_sets",),
}


def module_path(name: str, root: Path = ROOT) -> PurePosixPath | None:
    """`a.b.c` -> `a/b/c.py` or `a/b/c/__init__.py` (relative to `root`); None outside the project."""
    if name.split(".")[0] not in PROJECT_PACKAGES:
        return None
    base = PurePosixPath(*name.split("."))
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if (root / candidate).is_file():
            return candidate
    return None


def _module_name(path: PurePosixPath) -> str:
    parts = path.with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _with_parents(name: str) -> Iterator[str]:
    """`a.b.c` -> a, a.b, a.b.c: importing a module runs every enclosing package's `__init__`."""
    parts = name.split(".")
    for i in range(1, len(parts) + 1):
        yield ".".join(parts[:i])


@cache
def imported_modules(path: PurePosixPath, root: Path = ROOT) -> frozenset[str]:
    """Names of the project modules that the file at `path` imports anywhere in its body."""
    tree = ast.parse((root / path).read_text(), filename=str(path))
    package = _module_name(path) if path.name == "__init__.py" else _module_name(path).rpartition(".")[0]
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                base = ".".join(anchor + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            names.add(base)
            names.update(f"{base}.{alias.name}" for alias in node.names)  # `from pkg import submodule`
    return frozenset(full for name in names for full in _with_parents(name) if module_path(full, root) is not None)


def import_closure(modules: Iterable[str], root: Path = ROOT) -> set[PurePosixPath]:
    """Every project file reachable from `modules` (their own files included)."""
    pending = [path for name in modules for full in _with_parents(name) if (path := module_path(full, root))]
    seen: set[PurePosixPath] = set()
    while pending:
        path = pending.pop()
        if path in seen:
            continue
        seen.add(path)
        pending.extend(module_path(name, root) for name in imported_modules(path, root))
    return seen


def handler_module(cmd: str) -> str:
    """The module defining the handler of the `copolicy` command line `cmd`."""
    from copolicy.cli import build_parser

    argv = shlex.split(cmd)
    if not argv or argv[0] != "copolicy":
        raise ValueError(f"{cmd!r}: expected a `copolicy` command")
    return build_parser().parse_args(argv[1:]).handler.__module__


def files_read_by(cmd: str, root: Path = ROOT) -> set[str]:
    """Project files (and data folders) the command line `cmd` can read, as posix paths."""
    code = import_closure((ENTRY_MODULE, handler_module(cmd)), root)
    data = {folder for path in code for folder in DATA_READ_BY.get(str(path), ())}
    return {str(path) for path in code} | data


def is_code_dep(dep: str) -> bool:
    """True for a `deps` entry that names project source (generated from the graph, not kept by hand)."""
    return PurePosixPath(dep).parts[0] in PROJECT_PACKAGES


def covered(path: str, deps: Iterable[str]) -> bool:
    """True when `path` is one of `deps` or lies in a folder that is."""
    target = PurePosixPath(path)
    return any(target == PurePosixPath(dep) or PurePosixPath(dep) in target.parents for dep in deps)


def _python_files(folder: PurePosixPath, root: Path) -> set[str]:
    return {str(p.relative_to(root).as_posix()) for p in (root / folder).rglob("*.py") if "__pycache__" not in p.parts}


def compress(files: set[str], outputs: Iterable[str], root: Path = ROOT) -> list[str]:
    """`files` as the fewest entries: a folder stands for its modules when the stage reads every
    module in it and the folder holds no stage's output (DVC forbids a dependency overlapping an
    output)."""
    outs = [PurePosixPath(o) for o in outputs]
    entries = set(files)
    folders = sorted({parent for f in files for parent in PurePosixPath(f).parents if parent.parts}, key=lambda p: len(p.parts))
    for folder in folders:
        if any(folder == o or folder in o.parents for o in outs):
            continue
        modules = _python_files(folder, root)
        if modules and modules <= files and not covered(str(folder), entries):  # not already inside a chosen folder
            entries = {e for e in entries if not covered(e, [str(folder)])} | {str(folder)}
    return sorted(entries)


@dataclass(frozen=True)
class Stage:
    """One resolved DVC stage (`collect@0`), its raw name in dvc.yaml (`collect`), command, deps and outs."""

    address: str
    name: str
    cmd: str
    deps: tuple[str, ...]
    outs: tuple[str, ...]


@contextmanager
def private_repo(root: Path = ROOT) -> Iterator[Repo]:
    """A DVC `Repo` over a private copy of `root`'s `dvc.yaml` and `params.yaml`: its stages and
    graph, templates resolved by DVC itself. Loading the project itself would also read `dvc.lock`,
    which a `dvc repro` running beside this reader rewrites in place."""
    import tempfile

    from dvc.repo import Repo

    with tempfile.TemporaryDirectory(prefix="copolicy-stages-") as scratch:
        for name in ("dvc.yaml", "params.yaml"):
            if (root / name).exists():
                shutil.copyfile(root / name, Path(scratch) / name)
        (Path(scratch) / ".dvc").mkdir()
        (Path(scratch) / ".dvc" / "config").write_text("[core]\n    no_scm = true\n")  # what `dvc init --no-scm` writes, without its banner
        with Repo(scratch) as repo:
            yield repo


def dvc_stages(root: Path = ROOT) -> list[Stage]:
    """The stages of `root/dvc.yaml`, templates resolved by DVC itself."""
    with private_repo(root) as repo:
        return [
            Stage(
                stage.name,
                stage.name.split("@")[0],
                stage.cmd,
                tuple(d.def_path for d in stage.deps),
                tuple(o.def_path for o in stage.outs),
            )
            for stage in repo.index.stages
        ]


def missing_deps(stages: list[Stage], root: Path = ROOT) -> list[str]:
    """'STAGE: FILE' for each project file a stage can read that its deps do not cover."""
    problems = []
    for stage in stages:
        for path in sorted(files_read_by(stage.cmd, root)):
            if not covered(path, stage.deps):
                problems.append(f"{stage.address}: {path}")
    return problems


def generated_deps(stages: list[Stage], root: Path = ROOT) -> dict[str, list[str]]:
    """Raw stage name -> its code deps from the graph (the union over the stage's foreach/matrix items)."""
    outputs = [out for stage in stages for out in stage.outs]
    by_name: dict[str, set[str]] = {}
    for stage in stages:
        by_name.setdefault(stage.name, set()).update(files_read_by(stage.cmd, root))
    return {name: compress(files, outputs, root) for name, files in by_name.items()}


def write_dvc_yaml(root: Path = ROOT) -> list[str]:
    """Rewrite the code deps of every stage in `root/dvc.yaml` (comments and other deps kept);
    returns the names of the stages whose deps changed. Written atomically."""
    from ruamel.yaml import YAML

    from infra.atomic import atomic_open

    generated = generated_deps(dvc_stages(root), root)
    yaml = YAML()
    yaml.preserve_quotes = True
    yaml.width = 4096
    yaml.indent(mapping=2, sequence=4, offset=2)
    path = root / "dvc.yaml"
    document = yaml.load(path.read_text())
    changed = []
    for name, spec in document["stages"].items():
        body = spec["do"] if "foreach" in spec else spec
        kept = [dep for dep in body.get("deps", []) if not is_code_dep(str(dep))]
        new = kept + generated.get(name, [])
        if [str(d) for d in body.get("deps", [])] != new:
            changed.append(name)
        body["deps"] = new
    with atomic_open(path, "w") as handle:
        yaml.dump(document, handle)
    return changed


def main(argv: list[str] | None = None) -> int:
    """`python -m copolicy.stage_deps --check | --write`."""
    parser = argparse.ArgumentParser(prog="python -m copolicy.stage_deps", description=__doc__.split("\n\n")[0])
    mode = parser.add_mutually_exclusive_group(required=True)
    mode.add_argument("--check", action="store_true", help="list every project file a stage can read outside its deps (exit 1 if any)")
    mode.add_argument("--write", action="store_true", help="rewrite the code deps of dvc.yaml from the import graph")
    args = parser.parse_args(argv)
    if args.write:
        changed = write_dvc_yaml()
        print(f"stage_deps: dvc.yaml code deps regenerated; changed: {', '.join(changed) or 'none'}")
        return 0
    problems = missing_deps(dvc_stages())
    for line in problems:
        print(line)
    print(f"stage_deps: {len(problems)} project files outside their stage's deps")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
