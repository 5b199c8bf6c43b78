"""The direction of imports (docs/design.md §1), read from every import statement of the six
source folders: at module level, inside functions (lazy) and under ``TYPE_CHECKING`` alike.

A type-only import is still a dependency a reader has to follow, and the graph tools count it,
so it counts here too. Resolved by name, not by importing: a broken module still shows its
imports.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: each subpackage and the subpackages it may import (docs/design.md §1)
ALLOWED = {
    "model": set(),
    "mjcf": {"model"},
    "viz": {"model"},
    "envs": {"model", "mjcf"},
    "validation": {"model", "mjcf", "viz", "envs"},
    "cli": {"model", "mjcf", "validation", "viz", "envs"},
}


def _modules() -> dict[str, Path]:
    """``ballbot.PKG.MOD`` -> its file, for every .py file of the source folders (and the stub
    of a compiled module: model/_core.pyi)."""
    found = {}
    for pkg in ALLOWED:
        for path in sorted([*(ROOT / pkg).rglob("*.py"), *(ROOT / pkg).rglob("*.pyi")]):
            parts = [pkg, *path.relative_to(ROOT / pkg).with_suffix("").parts]
            if parts[-1] == "__init__":
                parts = parts[:-1]
            found[".".join(["ballbot", *parts])] = path
    return found


MODULES = _modules()


def _imports(name: str, path: Path) -> set[str]:
    """The workbench modules that ``name`` (at ``path``) imports, anywhere in its body."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    targets: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            bases = [(a.name, []) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")
                anchor = anchor[: len(anchor) - (node.level - 1)]
                base = ".".join(anchor + ([base] if base else []))
            bases = [(base, [a.name for a in node.names])]
        else:
            continue
        for base, names in bases:
            # `from pkg import mod` names the module pkg.mod when there is one, else pkg
            subs = [f"{base}.{n}" for n in names if f"{base}.{n}" in MODULES]
            if subs:
                targets.update(subs)
            if len(subs) < len(names) or not names:
                mod = base
                while mod and mod not in MODULES:  # `import ballbot.model.x.y` -> the module
                    mod = mod.rpartition(".")[0]
                if mod:
                    targets.add(mod)
    targets.discard(name)
    return targets


GRAPH = {name: _imports(name, path) for name, path in MODULES.items()}


def _subpackage(module: str) -> str:
    return module.split(".")[1]


def test_the_graph_is_read():
    """The reader sees what it should: a known lazy import, a known type-only one and a
    relative one (a reader that saw nothing would pass the tests below)."""
    assert "ballbot.cli.app" in GRAPH["ballbot.cli.entry"]  # inside _start()
    assert "ballbot.model.fast" in GRAPH["ballbot.model.spatial"]  # `from . import fast`
    assert "ballbot.model.params" in GRAPH["ballbot.model.simulation"]  # under TYPE_CHECKING
    assert "ballbot.model._core" in GRAPH["ballbot.model.fast"]  # compiled, read by its stub
    assert sum(map(len, GRAPH.values())) > 100


@pytest.mark.parametrize("pkg", sorted(ALLOWED))
def test_imports_point_one_way(pkg):
    wrong = sorted(
        f"{src} -> {dst}"
        for src, dsts in GRAPH.items()
        if _subpackage(src) == pkg
        for dst in dsts
        if _subpackage(dst) not in ALLOWED[pkg] | {pkg}
    )
    assert not wrong, f"{pkg}/ may import only {sorted(ALLOWED[pkg])}: " + "; ".join(wrong)


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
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
        for w in sorted(graph.get(v, ())):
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

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_the_cycle_finder_finds_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_no_module_imports_itself_round_a_circle():
    cycles = _cycles(GRAPH)
    assert not cycles, "import cycles: " + " | ".join(" <-> ".join(c) for c in cycles)
