"""A docstring on every public function, class and method of the packages (units and shapes where
they matter is for review; presence is checked here)."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("copolicy", "cocreation", "evaluation", "training", "pipeline", "infra")


def undocumented(root: Path, packages=PACKAGES) -> list[str]:
    """'path:line qualified.name' of each public module-level function or class, and each public
    method of a public class, without a docstring."""
    found = []

    def walk(node: ast.AST, path: Path, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) and not child.name.startswith("_"):
                if ast.get_docstring(child) is None:
                    found.append(f"{path.relative_to(root)}:{child.lineno} {prefix}{child.name}")
                if isinstance(child, ast.ClassDef):
                    walk(child, path, f"{prefix}{child.name}.")

    for package in packages:
        for path in sorted((root / package).rglob("*.py")):
            walk(ast.parse(path.read_text()), path, "")
    return found


def test_every_public_function_and_class_has_a_docstring():
    assert undocumented(ROOT) == []


def test_an_undocumented_method_is_named(tmp_path):
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "m.py").write_text(
        'def f():\n    """Documented."""\n\n\nclass C:\n    """Documented."""\n\n    def g(self):\n        return 1\n\n    def _h(self):\n        return 2\n'
    )
    assert undocumented(tmp_path, ("pkg",)) == ["pkg/m.py:8 C.g"]
