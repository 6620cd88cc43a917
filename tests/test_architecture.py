"""Import structure of both packages: no import cycle in ``auv_gym`` and ``baselines``
together (module-level and function-level imports alike), ``auv_gym`` never imports
``baselines``, each package's layers import only downwards, nothing outside
``baselines/cli`` imports the CLI, few function-local and cross-module private imports,
and no shim modules.

Imports are read from the source with :mod:`ast`; none is executed. An import counts
wherever it appears (module body, function, method, ``try``/``if`` blocks) except under
``if TYPE_CHECKING:``, which never runs; a package's ``_LAZY = {name: module}`` table of
names re-exported on first use counts as importing those modules. ``from package import name`` is an edge to the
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
PACKAGES = ("auv_gym", "baselines")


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


def _is_lazy_table(node: ast.AST) -> bool:
    """``_LAZY = {"name": "module", ...}``: a package's lazily re-exported names, each
    imported from its module on first use (PEP 562), so an edge to that module."""
    return (
        isinstance(node, ast.Assign)
        and any(isinstance(t, ast.Name) and t.id == "_LAZY" for t in node.targets)
        and isinstance(node.value, ast.Dict)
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
        if _is_lazy_table(node):
            assert isinstance(node, ast.Assign) and isinstance(node.value, ast.Dict)
            yield from (v.value for v in node.value.values if isinstance(v, ast.Constant))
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


def import_graph(
    root: Path = ROOT, package: str | tuple[str, ...] = PACKAGE
) -> dict[str, set[str]]:
    """Module -> the modules of ``package`` (one name or several) it imports, plus the
    top-level name of every other package it imports (e.g. ``"baselines"``, ``"numpy"``)."""
    modules: dict[str, Path] = {}
    for pkg in (package,) if isinstance(package, str) else package:
        modules.update(_module_names(root, pkg))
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
    (pkg / "lazy").mkdir()
    (pkg / "lazy" / "__init__.py").write_text('_LAZY = {"f": "pkg.a"}\n')
    graph = import_graph(tmp_path, "pkg")
    assert graph["pkg"] == {"pkg.a"}
    assert graph["pkg.a"] == {"pkg.sub.b"}  # a submodule, not its package
    # Not pkg.c: imported under TYPE_CHECKING only.
    assert graph["pkg.sub.b"] == {"pkg.a", "typing", "baselines"}
    assert graph["pkg.c"] == {"pkg.sub.b"}
    assert graph["pkg.lazy"] == {"pkg.a"}  # its lazy re-exports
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


# -- both packages together ------------------------------------------------------------------
def _both() -> dict[str, set[str]]:
    return import_graph(ROOT, PACKAGES)


def test_no_import_cycle_across_both_packages() -> None:
    graph = _both()
    assert "baselines.cli" in graph and "auv_gym.dynamics" in graph
    cycles = find_cycles({m: {e for e in edges if e in graph} for m, edges in graph.items()})
    assert cycles == [], f"import cycles: {cycles}"


#: ``baselines``' layers, lowest first: the agents, the evaluation of agents, training,
#: the experiments built on both (sweeps, aggregates over seeds, zoo files), the CLI.
#: ``informative/`` (the AUVInformative-v0 baselines: planners, agents, their evaluation and
#: the learned agents' aggregate) imports only auv_gym and aggregate, so it sits there.
BASELINES_LAYERS: tuple[tuple[str, ...], ...] = (
    ("", "hjb_agent", "classical", "oracle", "sb3_predict", "sb3_vec", "shipped"),
    ("evaluation", "suite", "leaderboard"),
    ("training",),
    ("sweep", "aggregate", "zoo", "informative", "imitation"),
    ("cli",),
)


def _baselines_unit(module: str) -> str | None:
    """``baselines.training.run`` -> ``training``; ``baselines`` -> ``""``; else None."""
    parts = module.split(".")
    if parts[0] != "baselines":
        return None
    return parts[1] if len(parts) > 1 else ""


def baselines_layer_violations(graph: dict[str, set[str]]) -> list[tuple[str, str]]:
    """(importer, imported) pairs of ``baselines`` where a lower layer imports a higher one
    (units of one layer may import each other; the cycle test keeps that acyclic)."""
    rank = {unit: i for i, layer in enumerate(BASELINES_LAYERS) for unit in layer}
    bad = []
    for module, edges in graph.items():
        src = _baselines_unit(module)
        for target in edges:
            dst = _baselines_unit(target)
            if src in rank and dst in rank and rank[dst] > rank[src]:
                bad.append((module, target))
    return sorted(bad)


def test_baselines_layer_check_catches_an_upward_import() -> None:
    graph = {"baselines.training.args": {"baselines.cli", "baselines.sb3_vec", "auv_gym.io"}}
    assert baselines_layer_violations(graph) == [("baselines.training.args", "baselines.cli")]


def test_every_baselines_module_sits_in_a_layer_and_imports_only_downwards() -> None:
    graph = _both()
    units = {u for m in graph if (u := _baselines_unit(m)) is not None}
    known = {u for layer in BASELINES_LAYERS for u in layer}
    assert units <= known, f"a new unit needs a layer: {sorted(units - known)}"
    assert baselines_layer_violations(graph) == []


def test_nothing_outside_baselines_cli_imports_it() -> None:
    offenders = sorted(
        (m, t)
        for m, edges in _both().items()
        if not (m == "baselines.cli" or m.startswith("baselines.cli."))
        for t in edges
        if t == "baselines.cli" or t.startswith("baselines.cli.")
    )
    assert offenders == [], offenders


def _project_import_nodes(tree: ast.AST) -> Iterator[tuple[ast.stmt, bool]]:
    """Every import of ``auv_gym`` / ``baselines`` (relative ones included) in ``tree``
    outside ``if TYPE_CHECKING:``, with whether it sits inside a function."""
    stack: list[tuple[ast.AST, bool]] = [(tree, False)]
    while stack:
        node, local = stack.pop()
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            stack.extend((n, local) for n in node.orelse)
            continue
        if isinstance(node, ast.Import) and any(
            a.name.split(".")[0] in PACKAGES for a in node.names
        ):
            yield node, local
        elif isinstance(node, ast.ImportFrom) and (
            node.level or (node.module or "").split(".")[0] in PACKAGES
        ):
            yield node, local
        inner = local or isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
        stack.extend((child, inner) for child in ast.iter_child_nodes(node))


def local_imports(source: str) -> int:
    """Function-local imports of ``auv_gym`` / ``baselines`` in a module's source."""
    return sum(local for _, local in _project_import_nodes(ast.parse(source)))


def private_imports(source: str, modules: frozenset[str] = frozenset()) -> list[str]:
    """``module:_name`` of every private name (one leading underscore, not a dunder) that
    a module's source takes from another project module with ``from ... import``; a
    private submodule (``from pkg import _impl``, one of ``modules``) is the package's own."""
    out = []
    for node, _ in _project_import_nodes(ast.parse(source)):
        if isinstance(node, ast.ImportFrom):
            where = f"{'.' * node.level}{node.module or ''}"
            for alias in node.names:
                name = alias.name
                private = name.startswith("_") and not name.startswith("__")
                if private and f"{where}.{name}" not in modules:
                    out.append(f"{where}:{name}")
    return sorted(out)


def test_local_and_private_import_counters_on_sources() -> None:
    src = (
        "from typing import TYPE_CHECKING\nimport numpy\nfrom auv_gym.io import _x, y\n"
        "if TYPE_CHECKING:\n    from baselines.cli import _z\n"
        "def f():\n    import torch\n    from baselines.training import run\n"
        "    from .sibling import _w\n    return run\n"
        "class C:\n    def g(self):\n        import auv_gym.dynamics\n"
    )
    assert local_imports(src) == 3  # baselines.training, .sibling, auv_gym.dynamics
    assert private_imports(src) == [".sibling:_w", "auv_gym.io:_x"]
    assert private_imports(src, frozenset({"auv_gym.io._x"})) == [".sibling:_w"]


#: The most function-local project imports ``baselines`` may hold outside its CLI: a lazy
#: import defers an optional dependency (torch, stable-baselines3, Ray, matplotlib) that
#: the imported module needs, never an import cycle.
MAX_LOCAL_IMPORTS = 10
#: The most cross-module imports of private names, over both packages (0 today).
MAX_PRIVATE_IMPORTS = 5


def _package_files() -> list[Path]:
    return sorted(p for pkg in PACKAGES for p in (ROOT / pkg).rglob("*.py"))


def test_few_function_local_imports_in_baselines_outside_its_cli() -> None:
    counts = {
        str(p.relative_to(ROOT)): n
        for p in sorted((ROOT / "baselines").rglob("*.py"))
        if "cli" not in p.relative_to(ROOT / "baselines").parts[:1]
        and (n := local_imports(p.read_text(encoding="utf-8")))
    }
    assert sum(counts.values()) <= MAX_LOCAL_IMPORTS, counts


def test_few_cross_module_private_imports() -> None:
    modules = frozenset(_both())
    found = {
        str(p.relative_to(ROOT)): names
        for p in _package_files()
        if (names := private_imports(p.read_text(encoding="utf-8"), modules))
    }
    assert sum(map(len, found.values())) <= MAX_PRIVATE_IMPORTS, found


def is_shim(source: str) -> bool:
    """A module that only re-exports: docstring, imports and ``__all__``, nothing else."""
    body = ast.parse(source).body
    if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
        body = body[1:]
    imports = [n for n in body if isinstance(n, (ast.Import, ast.ImportFrom))]
    rest = [
        n
        for n in body
        if not isinstance(n, (ast.Import, ast.ImportFrom))
        and not (
            isinstance(n, (ast.Assign, ast.AnnAssign))
            and all(
                isinstance(t, ast.Name) and t.id == "__all__"
                for t in (n.targets if isinstance(n, ast.Assign) else [n.target])
            )
        )
    ]
    project = [
        n
        for n in imports
        if isinstance(n, ast.ImportFrom) and (n.level or (n.module or "").split(".")[0] in PACKAGES)
    ]
    return bool(project) and not rest


def test_shim_detector() -> None:
    assert is_shim('"""Old path."""\nfrom baselines.training import *\n__all__ = ["x"]\n')
    assert not is_shim("from baselines.training import train\n\ndef f():\n    return train\n")
    assert not is_shim('"""Empty."""\n')


def test_no_shim_modules() -> None:
    shims = [
        str(p.relative_to(ROOT))
        for p in _package_files()
        if p.name != "__init__.py" and is_shim(p.read_text(encoding="utf-8"))
    ]
    assert shims == [], shims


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
