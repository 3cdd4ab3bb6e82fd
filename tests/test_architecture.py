"""The layout of docs/architecture.md: no module of dynsimp imports another in a cycle.

The import graph is read from the source (every ``import`` and ``from ... import`` anywhere in a
module: module level, inside functions and under ``TYPE_CHECKING``), independently of
import-linter, which checks the layers themselves (``lint-imports``, run by ``make lint``).
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

SOURCE = Path(__file__).resolve().parent.parent / "src"


def module_files(root: Path) -> dict[str, Path]:
    """Every module under ``root`` by dotted name (a package by its own name, not ``__init__``)."""
    files = {}
    for path in root.rglob("*.py"):
        files[".".join(path.relative_to(root).with_suffix("").parts).removesuffix(".__init__")] = path
    return files


def import_graph(files: dict[str, Path]) -> dict[str, set[str]]:
    """``module -> modules it imports`` among ``files``; ``from pkg import name`` counts as an
    import of the submodule ``pkg.name`` when there is one, else of ``pkg`` itself."""
    graph: dict[str, set[str]] = {m: set() for m in files}
    for module, path in files.items():
        package = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            if isinstance(node, ast.ImportFrom):
                base = package[: len(package) - node.level + 1] if node.level else []
                target = ".".join(base + ([node.module] if node.module else []))
                for alias in node.names:
                    sub = f"{target}.{alias.name}"
                    graph[module].add(sub if sub in files else target)
            elif isinstance(node, ast.Import):
                graph[module].update(alias.name for alias in node.names)
        graph[module] = {t for t in graph[module] if t in files and t != module}
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 10 * len(graph) + 100))
    try:
        for v in sorted(graph):
            if v not in index:
                visit(v)
    finally:
        sys.setrecursionlimit(limit)
    return sorted(found)


def test_the_cycle_finder_finds_cycles():
    """A tiny graph with a 3-cycle, a 2-cycle, a self-contained chain and a lone node."""
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a", "d"}, "d": set(), "e": {"f"}, "f": {"e"}, "g": {"d"}}
    assert cycles(graph) == [["a", "b", "c"], ["e", "f"]]
    assert cycles({"a": {"b"}, "b": {"c"}, "c": set()}) == []


def test_the_graph_reader_sees_every_kind_of_import(tmp_path):
    """Function-level, TYPE_CHECKING, relative and ``from package import submodule`` imports."""
    pkg = tmp_path / "p"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from . import b\n")
    (pkg / "a.py").write_text("def f():\n    from .sub import c\n")
    (pkg / "b.py").write_text("import p.a\n")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "sub" / "c.py").write_text("from .. import b\nfrom ..a import f\n")
    graph = import_graph(module_files(tmp_path))
    assert graph == {"p": {"p.b"}, "p.a": {"p.sub.c"}, "p.b": {"p.a"}, "p.sub": set(), "p.sub.c": {"p.b", "p.a"}}
    assert cycles(graph) == [["p.a", "p.b", "p.sub.c"]]


def test_no_module_of_dynsimp_imports_another_in_a_cycle():
    files = module_files(SOURCE)
    assert "dynsimp.synthesis.closed_loop" in files and "dynsimp.core.dynamics" in files  # the real tree
    graph = import_graph(files)
    assert sum(len(targets) for targets in graph.values()) > 200  # the reader found the imports
    assert cycles(graph) == []


@pytest.mark.parametrize(
    ("module", "must_not_import"),
    [
        ("dynsimp.analysis.result", "dynsimp.report"),  # notebook views come from report.notebook
        ("dynsimp.synthesis.simplify", "dynsimp.report"),
        ("dynsimp.loops.robot", "dynsimp.loops.reduced"),  # the hook is attached by loops/__init__
        ("dynsimp.model", "dynsimp.synthesis"),  # the envelope shape lives in the model
    ],
)
def test_hooks_point_down(module, must_not_import):
    graph = import_graph(module_files(SOURCE))
    assert not {t for t in graph[module] if t == must_not_import or t.startswith(must_not_import + ".")}
