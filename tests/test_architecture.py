"""Import structure of the package: no import cycle inside ``auv_gym`` (module-level and
function-level imports alike), and ``auv_gym`` never imports ``baselines``.

Imports are read from the source with :mod:`ast`; none is executed. An import counts
wherever it appears (module body, function, method, ``try``/``if`` blocks) except under
``if TYPE_CHECKING:``, which never runs. ``from package import name`` is an edge to the
submodule ``package.name`` when that is a module, else to ``package``. Importing a
submodule does not count as importing its parent package's ``__init__`` (Python runs it,
but a package re-exporting its submodules is not a cycle of design).
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = "auv_gym"


def _module_names(root: Path, package: str) -> dict[str, Path]:
    """Dotted module name -> file, for every ``.py`` file of ``package`` under ``root``."""
    out: dict[str, Path] = {}
    for path in sorted((root / package).rglob("*.py")):
        parts = list(path.relative_to(root).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imports(tree: ast.AST, module: str, is_package: bool, modules: set[str]) -> Iterator[str]:
    """Absolute dotted names imported anywhere in ``tree``: ``import A`` gives ``A``;
    ``from A import B`` gives ``A.B`` if that is one of ``modules``, else ``A``."""
    stack: list[ast.AST] = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            stack.extend(node.orelse)
            continue
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = module.split(".")
                base = base[: len(base) - node.level + (1 if is_package else 0)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                yield sub if sub in modules else target
        stack.extend(ast.iter_child_nodes(node))


def import_graph(root: Path = ROOT, package: str = PACKAGE) -> dict[str, set[str]]:
    """Module -> the modules of ``package`` it imports, plus the top-level name of every
    other package it imports (e.g. ``"baselines"``, ``"numpy"``)."""
    modules = _module_names(root, package)
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        edges = {
            target if target in modules else target.split(".")[0]
            for target in _imports(tree, name, path.name == "__init__.py", set(modules))
        }
        edges.discard(name)
        graph[name] = edges
    return graph


def find_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one node (or a self-loop), each
    as a sorted list of its nodes (Tarjan's algorithm, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    cycles: list[list[str]] = []
    counter = 0
    for start in sorted(graph):
        if start in index:
            continue
        work: list[tuple[str, Iterator[str]]] = [(start, iter(sorted(graph.get(start, ()))))]
        index[start] = low[start] = counter
        counter += 1
        stack.append(start)
        on_stack.add(start)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph.get(child, ())))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    top = stack.pop()
                    on_stack.discard(top)
                    component.append(top)
                    if top == node:
                        break
                if len(component) > 1 or node in graph.get(node, ()):
                    cycles.append(sorted(component))
    return cycles


# -- the cycle finder on synthetic graphs -----------------------------------------------------
@pytest.mark.parametrize(
    ("graph", "expected"),
    [
        ({"a": {"b"}, "b": {"c"}, "c": set()}, []),
        ({"a": {"b"}, "b": {"c"}, "c": {"a"}}, [["a", "b", "c"]]),
        ({"a": {"a"}}, [["a"]]),
        (
            {"a": {"b", "d"}, "b": {"a"}, "c": {"d"}, "d": {"c"}, "e": {"a"}},
            [["a", "b"], ["c", "d"]],
        ),
        ({"a": {"b"}, "b": {"c", "d"}, "c": {"d"}, "d": set()}, []),  # a diamond is no cycle
    ],
)
def test_find_cycles_on_small_graphs(graph: dict[str, set[str]], expected: list[list[str]]) -> None:
    assert sorted(find_cycles(graph)) == expected


def test_the_import_graph_sees_function_level_and_relative_imports(tmp_path: Path) -> None:
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("from pkg.a import f\n")
    (pkg / "a.py").write_text("def f():\n    from pkg.sub import b\n    return b\n")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "sub" / "b.py").write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from pkg import c\n"
        "from .. import a\nimport baselines.cli\n"
    )
    (pkg / "c.py").write_text("from .sub.b import x\n")
    graph = import_graph(tmp_path, "pkg")
    assert graph["pkg"] == {"pkg.a"}
    assert graph["pkg.a"] == {"pkg.sub.b"}  # a submodule, not its package
    # Not pkg.c: imported under TYPE_CHECKING only.
    assert graph["pkg.sub.b"] == {"pkg.a", "typing", "baselines"}
    assert graph["pkg.c"] == {"pkg.sub.b"}
    assert find_cycles(graph) == [["pkg.a", "pkg.sub.b"]]


# -- the real package -------------------------------------------------------------------------
def test_auv_gym_has_no_import_cycle() -> None:
    graph = import_graph()
    assert len(graph) > 20 and "auv_gym.hjb.relative.solvers" in graph
    cycles = find_cycles({m: {e for e in edges if e in graph} for m, edges in graph.items()})
    assert cycles == [], f"import cycles in auv_gym: {cycles}"


def test_auv_gym_never_imports_baselines() -> None:
    offenders = sorted(m for m, edges in import_graph().items() if "baselines" in edges)
    assert offenders == [], f"auv_gym modules importing baselines: {offenders}"


#: ``auv_gym.hjb``'s modules in import order: the generic bounds, the relative problem,
#: then the world-frame leg built on it (docs/ARCHITECTURE.md).
HJB_ORDER = (
    "bounds",
    "archive",
    "montecarlo",
    "relative.config",
    "relative.chain",
    "relative.policy",
    "relative.solution",
    "relative.solvers",
    "relative.cache",
    "relative.simulate",
    "world.kernels",
    "world.chain",
    "world.solution",
    "world.solver",
    "world.cache",
    "world.rollout",
)


def test_hjb_imports_run_one_way() -> None:
    """Every ``auv_gym.hjb`` module imports only those before it in :data:`HJB_ORDER`
    (``relative`` never imports ``world``), and each has a place in it."""
    graph = import_graph()
    names = [f"auv_gym.hjb.{m}" for m in HJB_ORDER]
    packages = {"auv_gym.hjb", "auv_gym.hjb.relative", "auv_gym.hjb.world"}
    assert {m for m in graph if m.startswith("auv_gym.hjb")} - packages == set(names)
    for i, name in enumerate(names):
        assert not graph[name] & set(names[i + 1 :]), name
        assert not graph[name] & packages, name  # no module imports a package's __init__


#: The package's layers, lowest first (docs/ARCHITECTURE.md): a module may import only
#: from its own layer's unit or from lower layers.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("files",),
    ("npz_archive",),
    ("validation", "io"),
    ("config",),
    ("dynamics",),
    ("currents",),
    ("fields",),
    ("hjb",),
    ("planning",),
    ("envs",),
    ("benchmark",),
)


def _unit(module: str) -> str:
    """``auv_gym.hjb.relative.solvers`` -> ``hjb``; the package's ``__init__`` is ``""``."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def layer_violations(graph: dict[str, set[str]]) -> list[tuple[str, str]]:
    """(importer, imported) pairs where a lower layer imports a higher one."""
    rank = {unit: i for i, layer in enumerate(LAYERS) for unit in layer}
    bad = []
    for module, edges in graph.items():
        src = _unit(module)
        if src not in rank:
            continue
        for target in edges:
            dst = _unit(target) if target.startswith(f"{PACKAGE}.") else None
            if dst in rank and dst != src and rank[dst] >= rank[src]:
                bad.append((module, target))
    return sorted(bad)


def test_layer_check_catches_an_upward_import() -> None:
    graph = {
        "auv_gym.config": {"auv_gym.hjb.relative.solvers"},
        "auv_gym.hjb.relative.solvers": {"auv_gym.config"},
    }
    assert layer_violations(graph) == [("auv_gym.config", "auv_gym.hjb.relative.solvers")]


def test_every_auv_gym_module_sits_in_a_layer_and_imports_only_downwards() -> None:
    graph = import_graph()
    units = {_unit(m) for m in graph} - {""}
    assert units == {u for layer in LAYERS for u in layer}, "a new unit needs a layer"
    assert layer_violations(graph) == []


# -- size rules (a module stays readable) -----------------------------------------------------
MAX_MODULE_LINES = 420
MAX_FUNCTION_LINES = 60  # body lines, docstring excluded


def _long_functions(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out = []
    for node in ast.walk(tree):
        if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            continue
        first = node.body[0]
        doc = (
            first.end_lineno - first.lineno + 1
            if isinstance(first, ast.Expr)
            and isinstance(first.value, ast.Constant)
            and isinstance(first.value.value, str)
            and first.end_lineno is not None
            else 0
        )
        assert node.end_lineno is not None
        if node.end_lineno - node.lineno + 1 - doc > MAX_FUNCTION_LINES:
            out.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name}")
    return out


def test_library_modules_and_functions_stay_small() -> None:
    files = sorted(p for pkg in ("auv_gym", "baselines") for p in (ROOT / pkg).rglob("*.py"))
    assert len(files) > 40
    big = [
        f"{p.relative_to(ROOT)} ({n} lines)"
        for p in files
        if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_MODULE_LINES
    ]
    long = [f for p in files for f in _long_functions(p)]
    assert big == [] and long == [], (big, long)
