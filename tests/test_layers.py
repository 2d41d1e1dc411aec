"""The house's layers: no import circle, no import back up, no module or function too large.

Every module's imports are read with :mod:`ast` (module-level and function-level, relative imports
resolved), never by importing the module, so a function-level import that hides a circle is seen.

How an import is read
---------------------
- ``import a.b.c`` and ``from a.b import c`` (``c`` a submodule) import the module ``a.b.c``;
  ``from a.b import name`` (``name`` defined in ``a/b/__init__.py``) imports ``a.b``.
- **Packages' ``__init__``.** Python runs every package ``__init__`` on the way to a module before the
  module itself, so importing ``a.b.c`` from outside ``a.b`` also imports ``a.b`` (and ``a``): an
  ``__init__`` that only re-exports is still on the path, and a circle through it makes the import order
  matter (``metric -> surfaces/__init__ -> raster -> piecewise -> metric`` breaks whichever is imported
  first). So it counts. A module inside ``a.b`` does not depend on ``a.b`` by importing a sibling: the
  ``__init__`` has run (or is running) before the module starts, so that edge is not added; an explicit
  ``from . import name`` of a name the ``__init__`` defines is.
- **Circles** count the imports that run: module-level and function-level ones. Not those under
  ``if TYPE_CHECKING:`` (they never run), nor those inside a module-level ``__getattr__`` (a shim's
  lazy re-export of a name from a module above it, for old users of the old path; its docstring says so).
- **Rules** count every import but the shims' ``__getattr__`` ones, ``TYPE_CHECKING`` included: a
  module that names another's type knows it.

The rules are data (:data:`RULES`); the groups they speak of (:data:`GROUPS`) name today's modules
and ARCHITECTURE.md's target ones, so a rule holds across the moves of issue 26.
"""

from __future__ import annotations

import ast
import fnmatch
import importlib
from collections import deque
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import pytest

import rmdijkstra
from _shared_tail import parsed

PACKAGE = "rmdijkstra"
SOURCE = Path(rmdijkstra.__file__).resolve().parent

#: Most lines in a module, and in a function (from its ``def`` to its last line, docstring included).
MAX_MODULE_LINES = 800
MAX_FUNCTION_LINES = 100


def below(*names: str) -> tuple[str, ...]:
    """Patterns for these modules and everything under them."""
    return tuple(pattern for name in names for pattern in (name, name + ".*"))


# The registry is methods/registry.py once methods/ is a package; until then methods.py is it.
_REGISTRY = "rmdijkstra.methods.registry" if (SOURCE / "methods" / "registry.py").exists() else "rmdijkstra.methods"

#: The layers, as fnmatch patterns of module names: today's modules and ARCHITECTURE.md's target ones.
GROUPS: dict[str, tuple[str, ...]] = {
    "library": below(PACKAGE),
    "numerics": below("rmdijkstra.numerics"),
    "low helpers": ("rmdijkstra.errors", "rmdijkstra._validation"),
    "surfaces": below("rmdijkstra.surfaces"),
    "surfaces.protocol": ("rmdijkstra.surfaces.protocol",),
    # piecewise: the old home of the grid crossings (now numerics.piecewise) re-exports metric's integrator.
    "metric": ("rmdijkstra.metric", "rmdijkstra.piecewise"),
    "limits": below("rmdijkstra.limits"),
    "costs": below("rmdijkstra.costs"),
    "roadmap": (*below("rmdijkstra.roadmap"), "rmdijkstra.budget"),
    "search": below("rmdijkstra.search"),
    "geodesic": below("rmdijkstra.geodesic"),
    "methods": below("rmdijkstra.methods"),
    "registry": (_REGISTRY,),
    "planner": ("rmdijkstra.planner", "rmdijkstra.memory_booking", "rmdijkstra._planner_nodes"),
    "results": (*below("rmdijkstra.results"), "rmdijkstra.profile", "rmdijkstra.export", "rmdijkstra.plotting"),
    "batch": ("rmdijkstra.batch",),
    "cli": (*below("rmdijkstra.cli"), "rmdijkstra.__main__"),
    "paper": (*below("rmdijkstra.paper"), "rmdijkstra.scenarios", "rmdijkstra.reproduce"),
}


@dataclass(frozen=True)
class Rule:
    """Modules of the groups ``sources`` (but ``spared``) never import modules of ``never`` (but ``allowed``)."""

    name: str
    sources: tuple[str, ...]
    never: tuple[str, ...]
    why: str
    spared: tuple[str, ...] = ()
    allowed: tuple[str, ...] = ()


#: ARCHITECTURE.md's "What never imports what", one row each; then the protocol's purity (issue 26, item 3)
#: and the command line's distance from the algorithms (ARCHITECTURE.md's layout: "cli/ speaks to the public
#: face, the registry and workspace only").
RULES = (
    Rule(
        "numerics", ("numerics",), ("library",), "rules and curves know no surface", allowed=("numerics", "low helpers")
    ),
    Rule(
        "surfaces",
        ("surfaces",),
        ("metric", "limits", "costs", "roadmap", "search", "geodesic", "methods", "planner", "results"),
        "a terrain knows no paths",
    ),
    Rule(
        "edge layer",
        ("metric", "limits", "costs"),
        ("roadmap", "search", "geodesic", "methods", "planner", "results"),
        "the edge layer is below the graph",
    ),
    Rule(
        "roadmap and search",
        ("roadmap", "search"),
        ("geodesic", "methods", "planner"),
        "search is generic: CSR graphs and a cost object",
    ),
    Rule(
        "geodesic", ("geodesic",), ("methods", "planner"), "an algorithm owns its defaults; the registry imports them"
    ),
    Rule(
        "registry",
        ("registry",),
        ("methods",),
        "the registry is data; the facade maps entries to strategies",
        allowed=("registry",),
    ),
    Rule("results", ("results",), ("planner", "methods", "geodesic"), "a result knows curves, not algorithms"),
    Rule("batch", ("batch",), ("results", "planner", "methods"), "infrastructure knows no domain object"),
    Rule("cli", ("library",), ("cli",), "no module knows a flag name", spared=("cli",)),
    Rule("paper", ("planner", "methods", "geodesic"), ("paper",), "the paper uses the library, never the reverse"),
    Rule(
        "protocol",
        ("surfaces.protocol",),
        ("surfaces",),
        "what a surface is knows no surface class",
        allowed=("surfaces.protocol",),
    ),
    # The "the CLI imports switchback internals": the command line asks the registry and the facade.
    Rule(
        "cli internals",
        ("cli",),
        ("geodesic", "search", "costs"),
        "the command line speaks to the public face, the registry and the workspace, not to an algorithm",
    ),
)


@dataclass(frozen=True)
class Import:
    """One module's import of another: where it is written and how it runs."""

    source: str
    target: str
    line: int
    text: str
    #: "module", "function", "typing" (under TYPE_CHECKING) or "shim" (in a module-level __getattr__).
    kind: str
    #: True for the package __init__ that Python runs on the way to ``target`` (not written, implied).
    implied: bool = False

    def __str__(self) -> str:
        path = module_path(self.source).relative_to(SOURCE.parent)
        how = f" (implied: runs {self.target}'s __init__)" if self.implied else ""
        return f"{self.source} -> {self.target}: {path}:{self.line} `{self.text}`{how}"


def module_path(name: str) -> Path:
    """The file of the module ``name``."""
    relative = Path(*name.split(".")[1:])
    package = SOURCE / relative / "__init__.py"
    return package if package.exists() else (SOURCE / relative).with_suffix(".py")


@cache
def modules() -> tuple[str, ...]:
    """Every module of the package, by dotted name (a package by its ``__init__``)."""
    names = []
    for path in sorted(SOURCE.rglob("*.py")):
        parts = path.relative_to(SOURCE.parent).with_suffix("").parts
        names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return tuple(names)


@cache
def known_modules() -> frozenset[str]:
    return frozenset(modules())


@cache
def text(name: str) -> str:
    return module_path(name).read_text(encoding="utf-8")


@cache
def lines(name: str) -> list[str]:
    return text(name).splitlines()


def tree(name: str) -> ast.Module:
    return parsed(module_path(name))  # parsed once a session, shared with test_search_layer.py


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _statements(name: str):
    """Every import statement of a module with its kind, found by walking its tree."""
    stack = [(node, "module", True) for node in tree(name).body]  # (node, kind, at the module's top level)
    while stack:
        node, kind, top = stack.pop()
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node, kind
            continue
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            inner = (
                "shim" if top and node.name == "__getattr__" else (kind if kind in ("shim", "typing") else "function")
            )
            stack.extend((child, inner, False) for child in node.body)
            continue
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            stack.extend((child, "typing", top) for child in node.body)
            stack.extend((child, kind, top) for child in node.orelse)
            continue
        # Statements inside statements (class bodies, if, try and its handlers, with, for, match): same kind.
        stack.extend(
            (child, kind, top and not isinstance(node, ast.ClassDef))
            for child in ast.iter_child_nodes(node)
            if isinstance(child, (ast.stmt, ast.excepthandler, ast.match_case))
        )


def _base(source: str, node: ast.ImportFrom) -> str:
    """The absolute module a ``from ... import`` names, relative levels resolved."""
    if not node.level:
        return node.module or ""
    package = source if module_path(source).name == "__init__.py" else source.rpartition(".")[0]
    parts = package.split(".")
    anchor = ".".join(parts[: len(parts) - node.level + 1])
    return f"{anchor}.{node.module}" if node.module else anchor


def _targets(source: str, node: ast.Import | ast.ImportFrom) -> list[str]:
    """The package's modules one import statement runs, deepest first for ``import a.b.c``."""
    known = known_modules()
    if isinstance(node, ast.Import):
        found = []
        for alias in node.names:
            parts = alias.name.split(".")
            deepest = next(
                (".".join(parts[:i]) for i in range(len(parts), 0, -1) if ".".join(parts[:i]) in known), None
            )
            if deepest:
                found.append(deepest)
        return found
    base = _base(source, node)
    if base not in known:
        return []
    return [f"{base}.{alias.name}" if f"{base}.{alias.name}" in known else base for alias in node.names]


@cache
def imports() -> tuple[Import, ...]:
    """Every import of one of the package's modules by another, implied package __init__s included."""
    found = []
    for source in modules():
        for node, kind in _statements(source):
            written = " ".join(" ".join(lines(source)[node.lineno - 1 : node.end_lineno]).split())
            for target in dict.fromkeys(_targets(source, node)):
                found.append(Import(source, target, node.lineno, written, kind))
                parts = target.split(".")
                for depth in range(2, len(parts)):  # the packages between rmdijkstra and the target
                    package = ".".join(parts[:depth])
                    if source != package and not source.startswith(package + "."):
                        found.append(Import(source, package, node.lineno, written, kind, implied=True))
    return tuple(found)


@cache  # asked of every import by every rule: match each name against a group's patterns once
def in_groups(name: str, groups: tuple[str, ...]) -> bool:
    return any(fnmatch.fnmatchcase(name, pattern) for group in groups for pattern in GROUPS[group])


# -- (a) no circle -----------------------------------------------------------------------------------------


def _graph() -> dict[str, dict[str, Import]]:
    """The imports that run (module- and function-level), one per pair of modules."""
    graph: dict[str, dict[str, Import]] = {name: {} for name in modules()}
    for edge in imports():
        if edge.kind in ("module", "function") and edge.source != edge.target:
            graph[edge.source].setdefault(edge.target, edge)
    return graph


def strongly_connected(graph: dict[str, dict[str, Import]]) -> list[list[str]]:
    """Tarjan's strongly connected components with more than one module (iterative)."""
    index, low, on_stack, stack, found, counter = {}, {}, set(), [], [], [0]
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(graph[root]))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is None:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    component = []
                    while True:
                        member = stack.pop()
                        on_stack.discard(member)
                        component.append(member)
                        if member == node:
                            break
                    if len(component) > 1:
                        found.append(sorted(component))
            elif child not in index:
                index[child] = low[child] = counter[0]
                counter[0] += 1
                stack.append(child)
                on_stack.add(child)
                work.append((child, iter(graph[child])))
            elif child in on_stack:
                low[node] = min(low[node], index[child])
    return sorted(found)


def shortest_circle(graph: dict[str, dict[str, Import]], component: list[str], start: str) -> list[Import]:
    """A shortest circle from ``start`` through the component's modules, as the imports along it."""
    members = set(component)
    previous: dict[str, Import] = {}
    queue = deque([start])
    while queue:
        node = queue.popleft()
        for child, edge in graph[node].items():
            if child not in members:
                continue
            if child == start:
                path = [edge]
                while path[0].source != start:
                    path.insert(0, previous[path[0].source])
                return path
            if child not in previous:
                previous[child] = edge
                queue.append(child)
    raise AssertionError(f"{start} is on no circle of {component}")  # pragma: no cover - Tarjan's found one


def circles() -> list[tuple[list[str], list[list[Import]]]]:
    """Each set of modules that import one another in a circle, with the distinct shortest circles through them."""
    graph, found = _graph(), []
    for component in strongly_connected(graph):
        distinct: dict[frozenset, list[Import]] = {}
        for start in component:
            path = shortest_circle(graph, component, start)
            distinct.setdefault(frozenset((edge.source, edge.target) for edge in path), path)
        found.append((component, list(distinct.values())))
    return found


def test_no_import_circle():
    found = circles()
    assert not found, "import circles:\n" + "\n".join(
        f"{len(component)} modules in a circle: {', '.join(component)}\n"
        + "\n".join(f"  circle {i}:\n    " + "\n    ".join(map(str, path)) for i, path in enumerate(paths, 1))
        for component, paths in found
    )


def test_the_reader_finds_a_circle_hidden_behind_a_function_level_import():
    a = {"a": {}, "b": {}, "c": {}}
    a["a"]["b"] = Import("a", "b", 1, "from . import b", "module")
    a["b"]["c"] = Import("b", "c", 2, "from . import c", "module")
    a["c"]["a"] = Import("c", "a", 3, "from . import a", "function")
    assert strongly_connected(a) == [["a", "b", "c"]]
    assert [edge.line for edge in shortest_circle(a, ["a", "b", "c"], "a")] == [1, 2, 3]
    del a["c"]["a"]
    assert strongly_connected(a) == []


def test_the_reader_resolves_relative_and_package_imports():
    raster = [edge for edge in imports() if edge.source == "rmdijkstra.surfaces.raster"]
    targets = {edge.target for edge in raster}
    assert {"rmdijkstra.errors", "rmdijkstra._validation", "rmdijkstra.surfaces.bspline"} <= targets
    # A sibling's import does not imply its own package's __init__; the init of another package is implied.
    assert "rmdijkstra.surfaces" not in targets
    metric = {edge.target: edge for edge in imports() if edge.source == "rmdijkstra.metric"}
    assert metric["rmdijkstra.surfaces"].implied and not metric["rmdijkstra.errors"].implied
    # `from .. import x` in a package's __init__ resolves from the package itself.
    init = {edge.target for edge in imports() if edge.source == "rmdijkstra.surfaces"}
    assert "rmdijkstra.surfaces.raster" in init


# -- (b) what never imports what ---------------------------------------------------------------------------


def violations(rule: Rule) -> list[Import]:
    return [
        edge
        for edge in imports()
        if not edge.implied
        and edge.kind != "shim"
        and in_groups(edge.source, rule.sources)
        and not in_groups(edge.source, rule.spared)
        and in_groups(edge.target, rule.never)
        and not in_groups(edge.target, rule.allowed)
    ]


@pytest.mark.parametrize("rule", RULES, ids=[rule.name for rule in RULES])
def test_never_imports(rule):
    found = violations(rule)
    assert not found, f"{rule.why}; these imports break it:\n  " + "\n  ".join(map(str, found))


@pytest.mark.parametrize("rule", RULES, ids=[rule.name for rule in RULES])
def test_every_rule_speaks_of_modules_that_exist(rule):
    # A rule about no module cannot fail: every group it names holds a module of today's tree.
    for group in rule.sources + rule.never:
        assert any(in_groups(name, (group,)) for name in modules()), f"group {group!r} matches no module"


def test_a_rule_sees_a_function_level_import():
    seen = Import("rmdijkstra.limits.obstacles", "rmdijkstra.planner", 9, "from ..planner import X", "function")
    rule = next(rule for rule in RULES if rule.name == "edge layer")
    assert in_groups(seen.source, rule.sources) and in_groups(seen.target, rule.never)
    assert not in_groups("rmdijkstra.metric", ("results",)) and in_groups("rmdijkstra.profile", ("results",))


# -- (c) sizes ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", modules())
def test_module_is_not_too_long(name):
    count = len(lines(name))
    assert count <= MAX_MODULE_LINES, f"{module_path(name)} has {count} lines (most: {MAX_MODULE_LINES})"


def long_functions(name: str) -> list[str]:
    """``name:line function (lines)`` for each function or method of the module over the limit."""
    found = []
    for node in ast.walk(tree(name)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            lines = node.end_lineno - node.lineno + 1
            if lines > MAX_FUNCTION_LINES:
                found.append(f"{module_path(name).name}:{node.lineno} {node.name} ({lines} lines)")
    return found


@pytest.mark.parametrize("name", modules())
def test_functions_are_not_too_long(name):
    found = long_functions(name)
    assert not found, f"functions over {MAX_FUNCTION_LINES} lines: " + ", ".join(found)


# -- the moves keep their old paths ------------------------------------------------------------------------

#: (old module, name, new module) of every name issue 26 moved below its old home.
MOVED = [
    ("rmdijkstra.metric", "gauss_legendre", "rmdijkstra.numerics.quadrature"),
    ("rmdijkstra.metric", "clenshaw_curtis", "rmdijkstra.numerics.quadrature"),
    ("rmdijkstra.metric", "MAX_QUADRATURE", "rmdijkstra.numerics.quadrature"),
    ("rmdijkstra.geodesic.curves", "SpectralCurve", "rmdijkstra.numerics.curves"),
    ("rmdijkstra.geodesic.curves", "PolylineCurve", "rmdijkstra.numerics.curves"),
    ("rmdijkstra.geodesic.curves", "element_points", "rmdijkstra.numerics.curves"),
    ("rmdijkstra.geodesic.curves", "curve_parameter", "rmdijkstra.numerics.curves"),
    ("rmdijkstra.geodesic.curves", "chebyshev_points", "rmdijkstra.numerics.quadrature"),
    ("rmdijkstra.geodesic.curves", "spectral_matrices", "rmdijkstra.numerics.quadrature"),
    ("rmdijkstra.geodesic.curves", "interpolation_matrix", "rmdijkstra.numerics.quadrature"),
    ("rmdijkstra.geodesic.curves", "chebyshev_coefficients", "rmdijkstra.numerics.quadrature"),
    ("rmdijkstra.geodesic", "SpectralCurve", "rmdijkstra.numerics.curves"),
    ("rmdijkstra.piecewise", "breaklines", "rmdijkstra.numerics.piecewise"),
    ("rmdijkstra.piecewise", "creases", "rmdijkstra.numerics.piecewise"),
    ("rmdijkstra.piecewise", "crossings", "rmdijkstra.numerics.piecewise"),
    ("rmdijkstra.piecewise", "cut_segments", "rmdijkstra.numerics.piecewise"),
    ("rmdijkstra.piecewise", "split_polyline", "rmdijkstra.numerics.piecewise"),
    ("rmdijkstra.piecewise", "element_crossings", "rmdijkstra.numerics.piecewise"),
    ("rmdijkstra.piecewise", "curve_integral_piecewise", "rmdijkstra.metric"),
    ("rmdijkstra.surfaces.protocol", "as_surface", "rmdijkstra.surfaces.coerce"),
    ("rmdijkstra.surfaces", "as_surface", "rmdijkstra.surfaces.coerce"),
    ("rmdijkstra", "as_surface", "rmdijkstra.surfaces.coerce"),
    ("rmdijkstra.surfaces.raster", "_extent_text", "rmdijkstra.surfaces.geographic"),
    ("rmdijkstra.surfaces.raster", "MAX_SCALE_ERROR", "rmdijkstra.surfaces.geographic"),
    ("rmdijkstra.surfaces.raster", "MIN_RASTER_CELLS", "rmdijkstra.surfaces.raster_input"),
]


@pytest.mark.parametrize(("old", "name", "new"), MOVED, ids=[f"{old}.{name}" for old, name, new in MOVED])
def test_a_moved_name_is_the_same_object_under_its_old_path(old, name, new):
    assert getattr(importlib.import_module(old), name) is getattr(importlib.import_module(new), name)


def test_the_piecewise_shim_reads_and_sets_the_integrators_limits_in_metric():
    from rmdijkstra import metric, piecewise

    before = metric._MAX_PIECES
    assert piecewise._MAX_PIECES == before == 1 << 18
    piecewise._MAX_PIECES = 1  # what monkeypatch.setattr(piecewise, "_MAX_PIECES", 1) does
    try:
        assert metric._MAX_PIECES == 1 and "_MAX_PIECES" not in vars(piecewise)
    finally:
        piecewise._MAX_PIECES = before
    assert metric._MAX_PIECES == before
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        piecewise.nothing  # noqa: B018


def test_monkeypatching_a_limit_through_the_piecewise_shim_is_undone_in_metric():
    # pytest 9.2's undo deletes a name that was not in the module's own __dict__; the shim ignored the delete, and
    # metric kept _MAX_PIECES = 1 for every later test in the process (a screening round no-data then failed).
    from rmdijkstra import metric, piecewise

    before = metric._MAX_PIECES
    patch = pytest.MonkeyPatch()
    patch.setattr(piecewise, "_MAX_PIECES", 1)
    assert metric._MAX_PIECES == 1
    patch.undo()
    assert metric._MAX_PIECES == before == 1 << 18
    del piecewise._MAX_PIECES  # a delete with nothing set through the shim changes nothing
    assert metric._MAX_PIECES == before


def test_the_protocol_lends_as_surface_only_through_its_shim():
    from rmdijkstra.surfaces import protocol

    assert "as_surface" not in vars(protocol)  # the protocol defines no surface class, nor what makes one
    edges = [edge for edge in imports() if edge.source == "rmdijkstra.surfaces.protocol"]
    assert [(edge.target, edge.kind) for edge in edges if edge.target.startswith("rmdijkstra.surfaces")] == [
        ("rmdijkstra.surfaces.coerce", "shim")
    ]
    with pytest.raises(AttributeError, match="no attribute 'ExpressionSurface'"):
        protocol.ExpressionSurface  # noqa: B018
