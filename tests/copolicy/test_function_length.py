"""Functions a reader can hold: none over `MAX_LINES` lines (decorators excluded, docstring
included) in the project's packages and benchmarks; tests are exempt."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
MAX_LINES = 80
SOURCES = ("copolicy", "cocreation", "evaluation", "training", "pipeline", "infra", "benchmarks")


def long_functions(root: Path, sources=SOURCES, limit: int = MAX_LINES) -> list[str]:
    """'path:line name (n lines)' for every function or method longer than `limit` lines."""
    found = []
    for source in sources:
        for path in sorted((root / source).rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text())):
                if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    lines = node.end_lineno - node.lineno + 1
                    if lines > limit:
                        found.append(f"{path.relative_to(root)}:{node.lineno} {node.name} ({lines} lines)")
    return found


def test_no_function_is_longer_than_the_limit():
    assert long_functions(ROOT) == []


def test_a_long_function_is_named(tmp_path):
    (tmp_path / "pkg").mkdir()
    body = "\n".join(f"    x{i} = {i}" for i in range(81))
    (tmp_path / "pkg" / "m.py").write_text(f"def short():\n    return 1\n\n\ndef long():\n{body}\n")
    assert long_functions(tmp_path, ("pkg",)) == ["pkg/m.py:5 long (82 lines)"]
