"""No import circles in the package: the graph of ``hoapexp`` modules importing each other (at module level
or inside functions) has no cycle."""

from __future__ import annotations

import ast
from pathlib import Path

PKG = Path(__file__).resolve().parents[1] / "hoapexp"


def _module(path: Path) -> str:
    parts = list(path.relative_to(PKG.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph() -> dict[str, set[str]]:
    mods = {_module(p): p for p in PKG.rglob("*.py")}
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for m, path in mods.items():
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            for n in names:
                if n in mods and n != m and not m.startswith(n + "."):  # a package's own __init__ is no edge
                    graph[m].add(n)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    found, state, stack = [], {}, []

    def visit(m: str) -> None:
        state[m] = 1
        stack.append(m)
        for n in sorted(graph[m]):
            if state.get(n) == 1:
                found.append(stack[stack.index(n):] + [n])
            elif n not in state:
                visit(n)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)
    return found


def test_no_import_circle():
    graph = import_graph()
    assert "hoapexp.tasks.registry" in graph and graph["hoapexp.config_check"]
    assert cycles(graph) == []


def test_the_cycle_finder_finds_one():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == [["a", "b", "c", "a"]]


def test_regeneration_functions_are_short_and_simple():
    """No function of ``hoapexp/regen`` longer than 60 lines; ruff's C901 (complexity over 10) clean in
    ``hoapexp/regen`` and ``hoapexp/tasks``."""
    import shutil
    import subprocess

    long = []
    for path in sorted((PKG / "regen").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            n = getattr(node, "end_lineno", 0) - getattr(node, "lineno", 0) + 1
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef) and n > 60:
                long.append(f"{path.relative_to(PKG)}:{node.name} ({n} lines)")
    assert long == []
    ruff = shutil.which("ruff")
    if ruff is None:  # the dev extra installs it
        return
    r = subprocess.run([ruff, "check", "--select", "C901", "--no-cache", str(PKG / "regen"),
                        str(PKG / "tasks")], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout
