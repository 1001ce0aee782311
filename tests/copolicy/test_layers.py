"""The packages' layering, read from the source: `copolicy` (the composition root) above
`cocreation` above `evaluation` above `training` above `pipeline` above `infra`; no module imports a
package above its own, and the import graph has no cycle of any length — imports under
`if TYPE_CHECKING:` included (`test_no_cycle_even_through_annotations`), since a cycle of
annotations is a cycle a reader has to hold."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
LAYER = {"infra": 0, "pipeline": 1, "training": 2, "evaluation": 3, "cocreation": 4, "copolicy": 5}
PACKAGES = tuple(LAYER)


def _imports(path: Path, *, annotations: bool) -> set[str]:
    """Project modules `path` imports anywhere in its body; `annotations`: also under `if TYPE_CHECKING:`."""
    names: set[str] = set()

    class Visitor(ast.NodeVisitor):
        def visit_If(self, node: ast.If) -> None:
            if annotations or not (isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING"):
                self.generic_visit(node)

        def visit_Import(self, node: ast.Import) -> None:
            names.update(a.name for a in node.names)

        def visit_ImportFrom(self, node: ast.ImportFrom) -> None:
            if node.module and node.level == 0:
                names.add(node.module)

    Visitor().visit(ast.parse(path.read_text()))
    return {n for n in names if n.split(".")[0] in PACKAGES}


def _graph(*, annotations: bool = False) -> dict[str, set[str]]:
    modules = {}
    for package in PACKAGES:
        for path in (ROOT / package).rglob("*.py"):
            name = ".".join(path.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")
            modules[name] = _imports(path, annotations=annotations)

    def resolve(name: str) -> str:
        while name and name not in modules:
            name = name.rpartition(".")[0]
        return name

    return {m: {resolve(i) for i in imports if resolve(i) and resolve(i) != m} for m, imports in modules.items()}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one node (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for nxt in graph.get(node, ()):
            if nxt not in index:
                visit(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in on_stack:
                low[node] = min(low[node], index[nxt])
        if low[node] == index[node]:
            component = []
            while True:
                top = stack.pop()
                on_stack.discard(top)
                component.append(top)
                if top == node:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return found


def test_every_package_is_on_a_layer():
    on_disk = {p.parent.name for p in ROOT.glob("*/__init__.py")} - {"tests", "benchmarks"}
    assert on_disk == set(LAYER), on_disk ^ set(LAYER)


def test_no_module_imports_a_package_above_it():
    upward = [(m, i) for m, imports in _graph().items() for i in imports if LAYER[i.split(".")[0]] > LAYER[m.split(".")[0]]]
    assert not upward, upward


@pytest.mark.parametrize("annotations", [False, True], ids=["runtime", "with-annotations"])
def test_no_cycle_even_through_annotations(annotations):
    assert not _cycles(_graph(annotations=annotations))


def test_cycles_are_found_at_any_length():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


@pytest.mark.parametrize("package", ["pipeline", "cocreation"])
def test_no_two_subpackages_import_each_other(package):
    def sub(name: str) -> str:
        return ".".join(name.split(".")[:2])

    edges = {
        (sub(a), sub(b))
        for a, imports in _graph().items()
        if a.startswith(f"{package}.")
        for b in imports
        if b.startswith(f"{package}.") and sub(a) != sub(b)
    }
    assert not {tuple(sorted(e)) for e in edges if (e[1], e[0]) in edges}
