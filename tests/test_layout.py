"""The package's layout, read from its import graph (every import: lazy ones inside functions and the
``TYPE_CHECKING`` ones included): no cycle, the command line a leaf, the physics below everything that drives
it, values that import no machinery, short chains, small folders."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: source folder → installed package name (pyproject's package-dir)
PACKAGES = {"usv_mujoco": "usv_mujoco", "controllers": "usv_mujoco.controllers", "viewer": "usv_mujoco.viewer"}


def modules() -> dict[str, Path]:
    out = {}
    for folder, package in PACKAGES.items():
        for path in (ROOT / folder).rglob("*.py"):
            parts = path.relative_to(ROOT / folder).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join((package, *parts))] = path
    return out


def import_graph() -> dict[str, set[str]]:
    mods = modules()
    graph: dict[str, set[str]] = {}
    for name, path in mods.items():
        deps = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                deps.add(node.module)
                deps.update(f"{node.module}.{a.name}" for a in node.names)
            elif isinstance(node, ast.Import):
                deps.update(a.name for a in node.names)
        graph[name] = {d for d in deps if d in mods and d != name}
    return graph


def strongly_connected(graph: dict[str, set[str]]) -> list[list[str]]:
    """Tarjan's strongly connected components of more than one module."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_the_cycle_finder_finds_a_planted_cycle():
    assert strongly_connected({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_cycle_in_the_package():
    graph = import_graph()
    assert len(graph) > 40 and "usv_mujoco.physics.forces.buoyancy" in graph
    assert strongly_connected(graph) == []


#: the modules allowed to import the command line: its own, the program, the ``view`` command's module
COMMAND_LINE = ("usv_mujoco.cli", "usv_mujoco.__main__", "usv_mujoco.viewer.app")


def within(name: str, prefixes: tuple[str, ...]) -> bool:
    return any(name == p or name.startswith(p + ".") for p in prefixes)


def test_no_library_module_imports_the_command_line():
    edges = [(m, d) for m, deps in import_graph().items() for d in deps
             if within(d, ("usv_mujoco.cli",)) and not within(m, COMMAND_LINE)]  # fmt: skip
    assert edges == []


#: what the physics may import: itself, the description's parameters and models, the values, the errors
PHYSICS_MAY_IMPORT = ("usv_mujoco.physics", "usv_mujoco.description", "usv_mujoco.errors")


def test_the_physics_imports_no_controller_and_nothing_that_drives_it():
    edges = [(m, d) for m, deps in import_graph().items() if within(m, ("usv_mujoco.physics",)) for d in deps
             if not within(d, PHYSICS_MAY_IMPORT)]  # fmt: skip
    assert edges == []


#: values: plain frozen dataclasses (and the edge's conversions), which import no compiled code, NumPy or MuJoCo
VALUES = ("usv_mujoco.physics.values", "usv_mujoco.controllers.gains", "usv_mujoco.runs.scenario_parts",
          "usv_mujoco.angles", "usv_mujoco.errors", "usv_mujoco.description.params")  # fmt: skip
#: what a value must not import (directly or through the package)
MACHINERY = {"numpy", "numba", "mujoco", "scipy", "matplotlib"}


def top_level_imports(path: Path) -> set[str]:
    """The top-level package of every import in a file (lazy ones included)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module.split(".")[0])
        elif isinstance(node, ast.Import):
            out.update(a.name.split(".")[0] for a in node.names)
    return out


def test_top_level_imports_sees_lazy_imports(tmp_path):
    planted = tmp_path / "planted.py"
    planted.write_text("import math\n\ndef f():\n    import numpy as np\n    from mujoco import MjData\n")
    assert top_level_imports(planted) == {"math", "numpy", "mujoco"}


def test_values_import_no_machinery():
    graph = import_graph()
    for value in VALUES:
        assert graph[value] <= set(VALUES), value
        assert not top_level_imports(modules()[value]) & MACHINERY, value


def longest_chain(graph: dict[str, set[str]]) -> list[str]:
    """The longest path of imports (the graph has no cycle)."""
    memo: dict[str, list[str]] = {}

    def chain(m: str) -> list[str]:
        if m not in memo:
            memo[m] = [m, *max((chain(d) for d in graph[m]), key=len, default=[])]
        return memo[m]

    return max((chain(m) for m in graph), key=len)


def test_the_longest_chain_finder_on_a_small_graph():
    assert longest_chain({"a": {"b", "c"}, "b": {"c"}, "c": set(), "d": {"c"}}) == ["a", "b", "c"]


#: the most modules one chain of imports may run through
MAX_CHAIN = 10


def test_no_chain_of_imports_runs_through_more_than_ten_modules():
    chain = longest_chain(import_graph())
    assert len(chain) <= MAX_CHAIN, " -> ".join(chain)


#: the most modules (``__init__`` included) a folder of the package may hold
MAX_FOLDER = 15


def test_no_folder_holds_more_than_fifteen_modules():
    folders: dict[Path, int] = {}
    for path in modules().values():
        folders[path.parent] = folders.get(path.parent, 0) + 1
    crowded = {str(folder.relative_to(ROOT)): n for folder, n in folders.items() if n > MAX_FOLDER}
    assert crowded == {}
    assert len(folders) >= 12  # folders by job, not one flat folder


#: the most lines a function may have, and how many may exceed it (each saying why in a comment)
MAX_FUNCTION_LINES, MAX_LONG_FUNCTIONS = 80, 3


def test_at_most_three_functions_are_longer_than_80_lines_and_each_says_why():
    long = []
    for path in modules().values():
        source = path.read_text(encoding="utf-8")
        for node in ast.walk(ast.parse(source)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                if node.end_lineno - node.lineno + 1 > MAX_FUNCTION_LINES:  # type: ignore[operator]
                    body = "\n".join(source.splitlines()[node.lineno : node.lineno + 8])
                    long.append((f"{path.relative_to(ROOT)}:{node.name}", "Over 80 lines on purpose" in body))
    assert len(long) <= MAX_LONG_FUNCTIONS, long
    assert all(says_why for _, says_why in long), long


def test_every_subpackage_is_installed():
    """A non-editable install ships the packages pyproject lists: a new folder left out of the list imports in
    the checkout and fails on a user's machine (usv_mujoco.world did, in a fresh venv)."""
    import tomllib

    root = Path(__file__).resolve().parents[1]
    listed = set(tomllib.loads((root / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {".".join(p.parent.relative_to(root).parts) for p in (root / "usv_mujoco").rglob("__init__.py")}
    for folder in ("controllers", "viewer"):  # installed as usv_mujoco.controllers, usv_mujoco.viewer
        found |= {".".join(("usv_mujoco", *p.parent.relative_to(root).parts)) for p in (root / folder).rglob(
            "__init__.py")}  # fmt: skip
    assert found - listed == set()
