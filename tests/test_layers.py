"""The package's structure: its layers (pyproject's import-linter contract), no import cycle of
any kind, and no import inside a function or under TYPE_CHECKING unless it says why it is lazy.

Every import counts here, at the top of a file or not: grimp reads them all.
"""

from __future__ import annotations

import ast
import tomllib
from pathlib import Path

import grimp
import pytest
from importlinter.cli import lint_imports

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "pumptrack"


def _layers() -> list[list[str]]:
    """The contract's layers, highest first, each a list of module names."""
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    (contract,) = config["tool"]["importlinter"]["contracts"]
    return [[m.strip() for m in layer.replace("|", ":").split(":")] for layer in contract["layers"]]


def test_the_layer_contract_holds() -> None:
    """No module imports from a layer above its own (pyproject's [tool.importlinter])."""
    assert lint_imports(config_filename=str(ROOT / "pyproject.toml"), no_cache=True) == 0


def test_every_module_has_a_layer() -> None:
    """A new module names its layer in the contract (an unlisted one would be unchecked); a
    module that imports nothing of the package (a package's bare ``__init__``) needs none, nor
    does the package's face (``pumptrack``: the version and ``Params``)."""
    listed = [m for layer in _layers() for m in layer]
    graph = grimp.build_graph("pumptrack")
    unplaced = sorted(
        m for m in graph.modules
        if m != "pumptrack" and graph.find_modules_directly_imported_by(m)
        and not any(m == x or m.startswith(x + ".") for x in listed)
    )  # fmt: skip
    assert unplaced == []


def _cycles(graph: grimp.ImportGraph) -> list[list[str]]:
    """The import graph's strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.find_modules_directly_imported_by(v)):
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

    for module in sorted(graph.modules):
        if module not in index:
            visit(module)
    return found


def test_no_import_cycle() -> None:
    """Not even through imports in functions or under TYPE_CHECKING."""
    assert _cycles(grimp.build_graph("pumptrack")) == []


def test_the_cycle_check_finds_a_cycle() -> None:
    """The check itself: a graph with a -> b -> c -> a has that cycle."""
    graph = grimp.ImportGraph()
    for a, b in (("p.a", "p.b"), ("p.b", "p.c"), ("p.c", "p.a"), ("p.c", "p.d")):
        graph.add_import(importer=a, imported=b)
    assert _cycles(graph) == [["p.a", "p.b", "p.c"]]


def _nested_package_imports(path: Path) -> list[tuple[int, str]]:
    """(line, module) of the pumptrack imports not at a module's top level (in a function, or
    under ``if TYPE_CHECKING``) that no ``lazy:`` comment explains: on the line, or above it in
    the same block of imports and comments."""
    source = path.read_text(encoding="utf-8")
    lines = source.splitlines()
    tree = ast.parse(source)
    top = {id(node) for node in tree.body}
    found = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Import | ast.ImportFrom) or id(node) in top:
            continue
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        else:
            names = [node.module or ""]
        if not any(n == "pumptrack" or n.startswith("pumptrack.") for n in names):
            continue
        k = node.lineno - 1
        block = [lines[k]]
        while k > 0 and lines[k - 1].strip().startswith(("#", "from ", "import ", "if TYPE")):
            k -= 1
            block.append(lines[k])
        if not any("lazy:" in line for line in block):
            found.append((node.lineno, names[0]))
    return found


@pytest.mark.parametrize(
    "path", sorted(PACKAGE.rglob("*.py")), ids=lambda p: str(p.relative_to(ROOT))
)
def test_nested_imports_say_why_they_are_lazy(path: Path) -> None:
    """An import inside a function saves start-up time and says so; it never dodges a cycle."""
    assert _nested_package_imports(path) == []
