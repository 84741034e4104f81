"""The layering of docs/design.md holds: no module imports a layer above its own, and no
modules import each other in a cycle.

Every import counts, at the top of a module or inside a function (a lazy import is an
import all the same); only those under ``if TYPE_CHECKING:`` are left out, since they
never run. The layers and their order are read from the table in docs/design.md, so that
the document and the rule cannot drift apart.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

import polyrl

SRC = Path(polyrl.__file__).parent
DESIGN = Path(__file__).parents[1] / "docs" / "design.md"


def _layer_ranks() -> dict[str, int]:
    """Layer name -> its row in docs/design.md's table (a row may name several)."""
    ranks = {}
    for line in DESIGN.read_text(encoding="utf-8").splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) >= 3 and cells[0].isdigit():
            for name in re.findall(r"`([A-Za-z_]+)`", cells[1]):
                ranks[name] = int(cells[0])
    return ranks


def _module_name(path: Path) -> str:
    parts = ["polyrl", *path.relative_to(SRC).with_suffix("").parts]
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module_name(p): p for p in sorted(SRC.rglob("*.py"))}


def _imports(path: Path) -> set[str]:
    """The polyrl modules ``path`` imports, TYPE_CHECKING blocks aside."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    skipped = {
        id(n)
        for node in ast.walk(tree)
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)
        for n in ast.walk(node)
    }
    found = set()
    for node in ast.walk(tree):
        if id(node) in skipped:
            continue
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.split(".")[0] == "polyrl"}
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            if node.module.split(".")[0] != "polyrl":
                continue
            for alias in node.names:  # `from polyrl import atomic` imports polyrl.atomic
                name = f"{node.module}.{alias.name}"
                found.add(name if name in MODULES else node.module)
    return found


GRAPH = {name: _imports(path) for name, path in MODULES.items()}


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "polyrl"


def test_the_design_table_names_every_layer():
    ranks = _layer_ranks()
    assert ranks, "docs/design.md has no layer table"
    missing = sorted({_layer(m) for m in MODULES} - set(ranks))
    assert not missing, f"layers missing from docs/design.md's table: {missing}"


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_module_imports_a_layer_above_its_own(module):
    ranks = _layer_ranks()
    above = sorted(t for t in GRAPH[module] if ranks[_layer(t)] > ranks[_layer(module)])
    assert not above, f"{module} (layer {_layer(module)}) imports the layers above it: {above}"


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of two or more modules (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in sorted(t for t in graph[v] if t in graph and t != v):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return cycles


def test_no_modules_import_each_other_in_a_cycle():
    assert not _cycles(GRAPH), f"modules that import each other: {_cycles(GRAPH)}"


def test_the_cycle_check_finds_a_cycle_through_three_modules():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert _cycles(graph) == [["a", "b", "c"]]


def test_the_rule_sees_a_lazy_upward_import(tmp_path):
    # The check itself: an import inside a function is found, one under TYPE_CHECKING not.
    path = tmp_path / "probe.py"
    path.write_text(
        "from typing import TYPE_CHECKING\n"
        "if TYPE_CHECKING:\n    from polyrl.api import train\n"
        "def f():\n    from polyrl.cli import main\n"
    )
    assert _imports(path) == {"polyrl.cli.main"}
