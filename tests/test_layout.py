"""The package layout: no import cycle, and data flows one way (geometry <- planner <- scripts,
geometry <- render <- scripts; render reads files, it never imports the planner; within
geometry, the OpenSCAD interpreter and the collision world share only files). The
benchmarks use the library, never the command lines of scripts/."""

from __future__ import annotations

import ast
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PACKAGES = ("geometry", "planner", "render", "scripts", "benchmarks")
#: package -> the repository packages it may import
ALLOWED = {
    "geometry": {"geometry"},
    "planner": {"geometry", "planner"},
    "render": {"geometry", "render"},
    "scripts": {"geometry", "planner", "render", "scripts"},
    "benchmarks": {"geometry", "planner", "render", "benchmarks"},
}
#: (importer, imported): rooms of one package that stay apart. The interpreter turns .scad
#: into meshes and scene.json; the collision world reads those files and never .scad.
APART = (
    ("geometry.openscad", "geometry.collision"),
    ("geometry.collision", "geometry.openscad"),
)


def import_graph() -> dict[str, set[str]]:
    """Module -> the repository modules it imports (every import statement, also those
    inside functions and under TYPE_CHECKING)."""
    mods: dict[str, Path] = {}
    for pkg in PACKAGES:
        for f in (REPO / pkg).rglob("*.py"):
            name = ".".join(f.relative_to(REPO).with_suffix("").parts)
            mods[name.removesuffix(".__init__")] = f
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for m, f in mods.items():
        for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                targets = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            else:
                continue
            for t in targets:
                while t and t not in mods:
                    t = t.rpartition(".")[0]
                if t and t != m and not m.startswith(t + "."):
                    graph[m].add(t)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            v, children = work[-1]
            w = next(children, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                elif w in on_stack:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    comp.append(w)
                    if w == v:
                        break
                if len(comp) > 1:
                    found.append(sorted(comp))
    return found


def test_cycle_finder_finds_a_cycle() -> None:
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_cycle() -> None:
    assert cycles(import_graph()) == []


def test_packages_import_only_what_they_may() -> None:
    bad = [
        (m, t)
        for m, targets in import_graph().items()
        for t in targets
        if t.split(".")[0] not in ALLOWED[m.split(".")[0]]
    ]
    assert bad == []


def _within(module: str, room: str) -> bool:
    return module == room or module.startswith(room + ".")


def test_rooms_stay_apart() -> None:
    bad = [
        (m, t)
        for m, targets in import_graph().items()
        for t in targets
        for importer, imported in APART
        if _within(m, importer) and _within(t, imported)
    ]
    assert bad == []
