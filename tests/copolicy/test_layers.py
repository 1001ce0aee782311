"""The packages' layering, read from the source: `copolicy` (the composition root) above `evaluation`
above `training` above `pipeline`; no module imports a package above its own, and no
two modules import each other. Imports under `if TYPE_CHECKING:` are annotations only."""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("copolicy", "pipeline", "training", "evaluation")
LAYER = {"pipeline": 0, "training": 1, "evaluation": 2, "copolicy": 3}


def _runtime_imports(path: Path) -> set[str]:
    names: set[str] = set()

    class Visitor(ast.NodeVisitor):
        def visit_If(self, node: ast.If) -> None:
            if not (isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING"):
                self.generic_visit(node)

        def visit_Import(self, node: ast.Import) -> None:
            names.update(a.name for a in node.names)

        def visit_ImportFrom(self, node: ast.ImportFrom) -> None:
            if node.module and node.level == 0:
                names.add(node.module)

    Visitor().visit(ast.parse(path.read_text()))
    return {n for n in names if n.split(".")[0] in PACKAGES}


def _graph() -> dict[str, set[str]]:
    modules = {}
    for package in PACKAGES:
        for path in (ROOT / package).rglob("*.py"):
            name = ".".join(path.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")
            modules[name] = _runtime_imports(path)

    def resolve(name: str) -> str:
        while name and name not in modules:
            name = name.rpartition(".")[0]
        return name

    return {m: {resolve(i) for i in imports if resolve(i) and resolve(i) != m} for m, imports in modules.items()}


def test_no_module_imports_a_package_above_it():
    upward = [(m, i) for m, imports in _graph().items() for i in imports if LAYER[i.split(".")[0]] > LAYER[m.split(".")[0]]]
    assert not upward, upward


def test_no_two_modules_import_each_other():
    graph = _graph()
    cycles = sorted({tuple(sorted((a, b))) for a, imports in graph.items() for b in imports if a in graph.get(b, set())})
    assert not cycles, cycles


def test_no_two_subpackages_of_pipeline_import_each_other():
    graph = _graph()

    def sub(name: str) -> str:
        return ".".join(name.split(".")[:2])

    edges = {
        (sub(a), sub(b))
        for a, imports in graph.items()
        if a.startswith("pipeline.")
        for b in imports
        if b.startswith("pipeline.") and sub(a) != sub(b)
    }
    assert not {tuple(sorted(e)) for e in edges if (e[1], e[0]) in edges}
