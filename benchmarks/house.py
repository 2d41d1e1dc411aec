"""The "house" of rmdijkstra's source tree, measured with ``ast``: one tree, or two side by side.

::

    python benchmarks/house.py SRC [SRC2]      # SRC: a src folder holding rmdijkstra/ (or the package itself)

One table, one column per tree, then the details (circles, arrows, string tests) per tree. What is
counted, and how:

* **Modules**: every ``.py`` file of the package (a package's ``__init__.py`` is the package). Lines are
  the file's lines. A function's lines run from its ``def`` to its last line (decorators left out),
  nested functions included in their parent's count and counted again on their own; its name is
  qualified (``Planner.__init__``, ``outer.inner``).
* **McCabe complexity** as ruff's ``C901`` counts it (PyCQA's ``mccabe`` rules): 1, plus one for each
  ``if``/``elif``, ``for``, ``while``, ``except`` handler, ``try``'s ``else``, ``match`` case (less one
  for a final irrefutable case) and nested ``def``; boolean operators and comprehensions add nothing.
  The *extended* count adds the branches inside expressions that C901 leaves out (each ``and``/``or``,
  conditional expression, comprehension ``for`` and ``if``), as radon-like counters do.
* **Imports**: every ``import`` and ``from ... import`` of one of the package's modules, relative
  imports resolved, ``from . import x`` read as the submodule ``x`` where there is one, ``from a.b
  import c`` as ``a.b`` (or ``a.b.c``, where ``c`` is a submodule). An import inside a function is
  *function-level*; one under ``if TYPE_CHECKING:`` runs never and is left out (counted apart). The
  edge goes to the module named, not to the packages around it (importing ``a.b.c`` runs
  ``a/__init__`` too, but every module would then be in one circle with the package's ``__init__``).
* **Import circles**: the strongly connected components (Tarjan) of more than one module of the graph
  of all imports (module- and function-level), and apart, those of module-level imports alone (a
  circle that Python itself would meet at import time).
* **Arrows back up**: :data:`NEVER`, the "What never imports what" table of ``shared/ARCHITECTURE.md``,
  on the layers of :func:`layer` (each module's layer by its path, today's top-level files mapped to
  the target folder they go to, as :data:`MOVED` says); each violation is reported as
  ``importer -> imported`` (``[function-level]`` where it is one).
* **String tests on names** (:data:`NAMES`: methods, searches, costs, graph kinds) outside the
  registry and the strategies (the modules of :data:`NAME_OWNERS`): an ``ast.Compare`` with ``==``,
  ``!=``, ``is``, ``is not``, ``in`` or ``not in`` one of whose operands is such a string constant, or a
  tuple, list or set literal holding one; and a ``match`` case whose value is one. One compare counts
  once however many names it holds. A dict keyed by names (data) and a docstring are not tests.
* ``plan()``: the ``def plan`` at module level of ``rmdijkstra.planner`` (or of the package's
  module that defines it); the largest function of ``planner.py`` (or of the ``planner`` package).
"""

from __future__ import annotations

import argparse
import ast
import os
import sys
from dataclasses import dataclass, field

PACKAGE = "rmdijkstra"
#: The standards' limits.
MAX_FUNCTION_LINES = 100
MAX_MODULE_LINES = 800
#: Method, search, cost and graph names that only the registry and the strategies should test.
NAMES = frozenset(
    {
        "rm-dijkstra",
        "rm-astar",
        "dijkstra",
        "astar",
        "geodesic",  # methods (and searches)
        "surface length",
        "3-D chord",  # costs
        "complete",
        "knn",
        "radius",
        "lattice",  # graphs
    }
)
#: Modules where a string test on :data:`NAMES` is the point: the registry and the strategies.
NAME_OWNERS = ("rmdijkstra.methods",)  # rmdijkstra/methods.py today, rmdijkstra/methods/ (registry, strategies) next
#: Today's modules that the target layout moves into another layer (by module name prefix).
MOVED = {
    # The old piecewise module re-exports numerics.piecewise's geometry and metric's integrator: metric's layer.
    "rmdijkstra.piecewise": "metric",
    "rmdijkstra.results": "results",
    "rmdijkstra.export": "results",
    "rmdijkstra.profile": "results",
    "rmdijkstra.plotting": "results",
    "rmdijkstra.scenarios": "paper",
    "rmdijkstra.reproduce": "paper",
    "rmdijkstra.budget": "roadmap",
    "rmdijkstra.methods.registry": "registry",
    "rmdijkstra.methods": "registry",  # methods.py, the registry today; methods/graph.py etc. are strategies
}
#: Layers that every module may import (errors, validation and the other private helpers).
BASE = "base"
#: "What never imports what": (importing layers, layers they never import, why).
EVERYTHING = "*"
NEVER = (
    (("numerics",), (EVERYTHING,), "rules and curves know no surface (only errors, _validation)"),
    (
        ("surfaces",),
        ("metric", "limits", "costs", "roadmap", "search", "geodesic", "registry", "methods", "planner", "results"),
        "a terrain knows no paths",
    ),
    (
        ("metric", "limits", "costs"),
        ("roadmap", "search", "geodesic", "registry", "methods", "planner", "results"),
        "the edge layer is below the graph",
    ),
    (
        ("roadmap", "search"),
        ("geodesic", "registry", "methods", "planner"),
        "search is generic: CSR graphs and a cost object",
    ),
    (("geodesic",), ("registry", "methods", "planner"), "an algorithm owns its defaults; the registry imports them"),
    (("registry",), ("methods",), "the registry is data; the facade maps entries to strategies"),
    (("results",), ("planner", "registry", "methods", "geodesic"), "a result knows curves, not algorithms"),
    (("batch",), ("results", "planner", "registry", "methods"), "infrastructure knows no domain object"),
    ((EVERYTHING,), ("cli",), "no module knows a flag name"),
    (("planner", "registry", "methods", "geodesic"), ("paper",), "the paper uses the library, never the reverse"),
)
#: Layers by the first part of the module's name below the package (after :data:`MOVED`).
FOLDERS = (
    "numerics",
    "surfaces",
    "metric",
    "limits",
    "costs",
    "workspace",
    "roadmap",
    "search",
    "geodesic",
    "methods",
    "planner",
    "batch",
    "results",
    "paper",
    "cli",
)


def layer(module: str) -> str:
    """The layer of a module: ``"face"`` for the package's ``__init__``/``__main__``, :data:`BASE` for helpers."""
    for prefix in sorted(MOVED, key=len, reverse=True):
        if module == prefix or (module.startswith(prefix + ".") and MOVED[prefix] != "registry"):
            return MOVED[prefix]
    parts = module.split(".")
    if len(parts) == 1 or parts[1] == "__main__":
        return "face"
    if parts[1] in FOLDERS:
        return parts[1]
    return BASE


@dataclass
class Function:
    """One function or method: its qualified name, where it starts, its lines and complexities."""

    name: str
    module: str
    line: int
    lines: int
    complexity: int
    extended: int  # ``complexity`` plus boolean operators, conditional expressions and comprehensions


@dataclass
class Module:
    """One module: its lines, functions, imports of the package's modules and string tests on names."""

    name: str
    path: str
    lines: int
    functions: list[Function] = field(default_factory=list)
    imports: list[tuple[str, int, str]] = field(default_factory=list)  # (imported, line, "module"/"function")
    shim_imports: int = 0  # imports inside a module-level __getattr__ (an old path's shim), not counted above
    type_checking: int = 0
    string_tests: list[tuple[int, str]] = field(default_factory=list)  # (line, names)


# ---------------------------------------------------------------- reading one module


def _complexity(body: list[ast.stmt]) -> int:
    """Ruff's ``C901`` count of a block (without the function's own 1)."""
    count = 0
    for node in body:
        if isinstance(node, ast.If):
            count += 1 + _complexity(node.body) + _complexity(node.orelse)  # an elif is an If in orelse
        elif isinstance(node, (ast.For, ast.AsyncFor, ast.While)):
            count += 1 + _complexity(node.body) + _complexity(node.orelse)
        elif isinstance(node, (ast.With, ast.AsyncWith)):
            count += _complexity(node.body)
        elif isinstance(node, ast.Match):
            for case in node.cases:
                count += 1 + _complexity(case.body)
            last = node.cases[-1] if node.cases else None
            if last is not None and last.guard is None and _irrefutable(last.pattern):
                count -= 1
        elif isinstance(node, (ast.Try, getattr(ast, "TryStar", ast.Try))):
            count += _complexity(node.body) + _complexity(node.orelse) + _complexity(node.finalbody)
            count += bool(node.orelse) + sum(1 + _complexity(handler.body) for handler in node.handlers)
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            count += 1 + _complexity(node.body)
        elif isinstance(node, ast.ClassDef):
            count += _complexity(node.body)
    return count


def _expression_branches(function: ast.AST) -> int:
    """Branches inside expressions, which C901 leaves out: each ``and``/``or``, ``x if c else y``, and each
    comprehension's ``for`` and ``if`` (nested functions' included, as C901 includes their statements)."""
    count = 0
    for node in ast.walk(function):
        if isinstance(node, ast.BoolOp):
            count += len(node.values) - 1
        elif isinstance(node, ast.IfExp):
            count += 1
        elif isinstance(node, ast.comprehension):
            count += 1 + len(node.ifs)
    return count


def _irrefutable(pattern: ast.pattern) -> bool:
    if isinstance(pattern, ast.MatchAs):
        return pattern.pattern is None or _irrefutable(pattern.pattern)
    if isinstance(pattern, ast.MatchOr):
        return any(_irrefutable(p) for p in pattern.patterns)
    return False


def _names_in(node: ast.expr) -> set[str]:
    """The :data:`NAMES` a compare operand holds as string constants (itself, or in a literal collection)."""
    values = node.elts if isinstance(node, (ast.Tuple, ast.List, ast.Set)) else [node]
    return {v.value for v in values if isinstance(v, ast.Constant) and isinstance(v.value, str) and v.value in NAMES}


_TEST_OPS = (ast.Eq, ast.NotEq, ast.Is, ast.IsNot, ast.In, ast.NotIn)


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


class _Reader(ast.NodeVisitor):
    """Collects a module's functions, imports (with their level) and string tests."""

    def __init__(self, module: Module, package: str, modules: set[str]) -> None:
        self.module, self.package, self.modules = module, package, modules
        self.scope: list[str] = []
        self.in_function = 0

    def _function(self, node) -> None:
        if not self.scope and node.name == "__getattr__":
            # A module-level __getattr__ (PEP 562) is an old path's shim: it lends a moved name on first use
            # and is no dependency of the module's own code, so its imports are left out (as test_layers.py does).
            self.module.shim_imports += sum(isinstance(n, (ast.Import, ast.ImportFrom)) for n in ast.walk(node))
            return
        name = ".".join([*self.scope, node.name])
        lines = node.end_lineno - node.lineno + 1
        complexity = 1 + _complexity(node.body)
        self.module.functions.append(
            Function(name, self.module.name, node.lineno, lines, complexity, complexity + _expression_branches(node))
        )
        self.scope.append(node.name)
        self.in_function += 1
        self.generic_visit(node)
        self.in_function -= 1
        self.scope.pop()

    visit_FunctionDef = visit_AsyncFunctionDef = _function

    def visit_ClassDef(self, node: ast.ClassDef) -> None:
        self.scope.append(node.name)
        self.generic_visit(node)
        self.scope.pop()

    def visit_If(self, node: ast.If) -> None:
        if _is_type_checking(node.test):
            self.module.type_checking += sum(isinstance(n, (ast.Import, ast.ImportFrom)) for n in ast.walk(node))
            for child in node.orelse:
                self.visit(child)
            return
        self.generic_visit(node)

    def _edge(self, target: str | None, line: int) -> None:
        while target and target not in self.modules:  # a name imported from a module: the module
            target = target.rpartition(".")[0]
        edge = (target, line, "function" if self.in_function else "module")
        if target and target != self.module.name and edge not in self.module.imports:  # one per statement
            self.module.imports.append(edge)

    def visit_Import(self, node: ast.Import) -> None:
        for alias in node.names:
            if alias.name == PACKAGE or alias.name.startswith(PACKAGE + "."):
                self._edge(alias.name, node.lineno)

    def visit_ImportFrom(self, node: ast.ImportFrom) -> None:
        if node.level:
            base = self.package.split(".")
            base = base[: len(base) - node.level + 1]
            source = ".".join(base + ([node.module] if node.module else []))
        else:
            source = node.module or ""
        if not (source == PACKAGE or source.startswith(PACKAGE + ".")):
            return
        for alias in node.names:
            submodule = f"{source}.{alias.name}"
            self._edge(submodule if submodule in self.modules else source, node.lineno)

    def visit_Compare(self, node: ast.Compare) -> None:
        if any(isinstance(op, _TEST_OPS) for op in node.ops):
            found = set().union(*(_names_in(operand) for operand in [node.left, *node.comparators]))
            if found:
                self.module.string_tests.append((node.lineno, ", ".join(sorted(found))))
        self.generic_visit(node)

    def visit_match_case(self, node: ast.match_case) -> None:
        for pattern in ast.walk(node.pattern):
            if isinstance(pattern, ast.MatchValue) and _names_in(pattern.value):
                self.module.string_tests.append((pattern.lineno, ", ".join(sorted(_names_in(pattern.value)))))
        self.generic_visit(node)


def read_tree(src: str) -> dict[str, Module]:
    """Every module of the package under ``src`` (a src folder, or the package folder), read."""
    root = (
        src
        if os.path.isfile(os.path.join(src, "__init__.py")) and os.path.basename(src) == PACKAGE
        else os.path.join(src, PACKAGE)
    )
    if not os.path.isfile(os.path.join(root, "__init__.py")):
        raise SystemExit(f"{src}: no {PACKAGE} package there")
    paths = {}
    for folder, dirs, files in os.walk(root):
        dirs[:] = sorted(d for d in dirs if d != "__pycache__")
        for name in sorted(files):
            if name.endswith(".py"):
                relative = os.path.relpath(os.path.join(folder, name), os.path.dirname(root))[:-3].split(os.sep)
                if relative[-1] == "__init__":
                    relative = relative[:-1]
                paths[".".join(relative)] = os.path.join(folder, name)
    modules = {}
    for name, path in paths.items():
        with open(path, encoding="utf-8") as source:
            text = source.read()
        module = Module(name, path, len(text.splitlines()))
        package = name if path.endswith("__init__.py") else name.rpartition(".")[0]
        _Reader(module, package, set(paths)).visit(ast.parse(text, path))
        modules[name] = module
    return modules


# ---------------------------------------------------------------- the measures


#: The only modules that numerics/ may import besides its own.
_NUMERICS_MAY = ("rmdijkstra.errors", "rmdijkstra._validation")


def circles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm, iterative)."""
    index, low, stack, on_stack, found, counter = {}, {}, [], set(), [], [0]
    for start in sorted(edges):
        if start in index:
            continue
        work = [(start, iter(sorted(edges.get(start, ()))))]
        index[start] = low[start] = counter[0]
        counter[0] += 1
        stack.append(start)
        on_stack.add(start)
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
                work.append((child, iter(sorted(edges.get(child, ())))))
            elif child in on_stack:
                low[node] = min(low[node], index[child])
    return sorted(found)


def _forbidden(importer: str, imported: str) -> str | None:
    """The reason of the :data:`NEVER` rule that ``importer -> imported`` breaks, or None."""
    source, target = layer(importer), layer(imported)
    if source == target or source == "face":
        return None
    for sources, targets, why in NEVER:
        if source not in sources and not (EVERYTHING in sources and source != "cli"):
            continue
        if target in targets or (EVERYTHING in targets and imported not in _NUMERICS_MAY):
            return why
    return None


def measure(modules: dict[str, Module]) -> dict:
    """Every figure of the table, and the details, for one tree."""
    functions = [f for m in modules.values() for f in m.functions]
    every: dict[str, set[str]] = {name: set() for name in modules}
    at_import: dict[str, set[str]] = {name: set() for name in modules}
    for m in modules.values():
        for target, _, level in m.imports:
            every[m.name].add(target)
            if level == "module":
                at_import[m.name].add(target)
    arrows = sorted(
        {
            (m.name, target, level, _forbidden(m.name, target))
            for m in modules.values()
            for target, _, level in m.imports
            if _forbidden(m.name, target)
        }
    )
    arrows = [a for a in arrows if not (a[2] == "function" and (a[0], a[1], "module", a[3]) in arrows)]
    tests = [
        (m.name, line, names)
        for m in modules.values()
        if not m.name.startswith(NAME_OWNERS)
        for line, names in m.string_tests
    ]
    planner = [f for f in functions if f.module == "rmdijkstra.planner" or f.module.startswith("rmdijkstra.planner.")]
    plan = [f for f in functions if f.name == "plan" and f.module.startswith("rmdijkstra.planner")] or [
        f for f in functions if f.name == "plan" and f.module != "rmdijkstra"
    ]
    by_imports = sorted(modules.values(), key=lambda m: (-len(every[m.name]), m.name))
    return {
        "modules": modules,
        "functions": functions,
        "every": every,
        "circles": circles(every),
        "import circles": circles(at_import),
        "arrows": arrows,
        "tests": tests,
        "planner": max(planner, key=lambda f: f.lines, default=None),
        "plan": plan[0] if plan else None,
        "planner imports": len(every.get("rmdijkstra.planner", ())),
        "by imports": by_imports,
    }


def _function_text(f: Function | None) -> str:
    if f is None:
        return "-"
    return f"{f.lines} lines, McCabe {f.complexity} ({f.extended} extended): {f.name} ({f.module}:{f.line})"


def rows(found: dict) -> list[tuple[str, str]]:
    """The table's rows for one tree: (what, value)."""
    modules, functions = found["modules"], found["functions"]
    largest = max(modules.values(), key=lambda m: m.lines)
    imports = [level for m in modules.values() for _, _, level in m.imports]
    second = next((m for m in found["by imports"] if m.name != "rmdijkstra" and m.name != "rmdijkstra.planner"), None)
    rules = {a[3] for a in found["arrows"]}
    test_modules = {t[0] for t in found["tests"]}
    hidden = sum(m.type_checking for m in modules.values())
    return [
        ("modules", f"{len(modules)}"),
        ("lines in all", f"{sum(m.lines for m in modules.values()):,}"),
        ("largest module", f"{largest.lines} lines: {largest.name}"),
        (f"modules over {MAX_MODULE_LINES} lines", f"{sum(m.lines > MAX_MODULE_LINES for m in modules.values())}"),
        ("largest function", _function_text(max(functions, key=lambda f: (f.lines, f.complexity)))),
        ("most complex function", _function_text(max(functions, key=lambda f: (f.complexity, f.lines)))),
        (f"functions over {MAX_FUNCTION_LINES} lines", f"{sum(f.lines > MAX_FUNCTION_LINES for f in functions)}"),
        (
            "imports of the package's modules: module-level / function-level / under TYPE_CHECKING",
            f"{imports.count('module')} / {imports.count('function')} / {hidden}",
        ),
        ("package modules planner imports", f"{found['planner imports']}"),
        (
            "most imported by another module (not the package's __init__)",
            "-" if second is None else f"{len(found['every'][second.name])}: {second.name}",
        ),
        (
            "import circles (all imports)",
            f"{len(found['circles'])}" + "".join(f"; {' <-> '.join(_short(c))}" for c in found["circles"]),
        ),
        ("import circles (module-level imports alone)", f"{len(found['import circles'])}"),
        ("arrows back up (rules broken)", f"{len(found['arrows'])} ({len(rules)})"),
        (
            "string tests on names outside the registry and strategies (modules)",
            f"{len(found['tests'])} ({len(test_modules)})",
        ),
        ("largest function of planner", _function_text(found["planner"])),
        ("plan()", _function_text(found["plan"])),
    ]


def _short(names) -> list[str]:
    return [name.removeprefix(PACKAGE + ".") for name in names]


def details(label: str, found: dict) -> list[str]:
    """The circles' members, each arrow back up and each string test, for one tree."""
    lines = [f"\n## {label}\n", "Import circles (all imports; the imports within each, by line):"]
    modules = found["modules"]
    for circle in found["circles"]:
        inside = [
            f"{_short([m])[0]}:{line} -> {_short([t])[0]}{' [function-level]' if level == 'function' else ''}"
            for m in circle
            for t, line, level in modules[m].imports
            if t in circle
        ]
        lines.append(f"- {', '.join(_short(circle))}: " + "; ".join(inside))
    lines.append("\nArrows back up (importer -> imported: the rule's reason):")
    lines += [
        f"- {_short([a])[0]} -> {_short([b])[0]}{' [function-level]' if level == 'function' else ''}: {why}"
        for a, b, level, why in found["arrows"]
    ]
    lines.append("\nString tests on names outside the registry and the strategies (module:line: names):")
    lines += [f"- {_short([m])[0]}:{line}: {names}" for m, line, names in found["tests"]]
    lines.append(f"\nFunctions over {MAX_FUNCTION_LINES} lines:")
    lines += [
        f"- {_function_text(f)}"
        for f in sorted(found["functions"], key=lambda f: -f.lines)
        if f.lines > MAX_FUNCTION_LINES
    ]
    return lines


def main(argv=None) -> int:
    """Print the table for one or two trees (and with ``--details`` the lists behind it)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("trees", nargs="+", metavar="SRC", help="one or two src folders (or package folders)")
    parser.add_argument("--details", action="store_true", help="also list every circle, arrow and string test")
    args = parser.parse_args(argv)
    if len(args.trees) > 2:
        parser.error("one or two trees")
    found = {src: measure(read_tree(src)) for src in args.trees}
    table = {src: rows(f) for src, f in found.items()}
    first = next(iter(table.values()))
    print("| measure | " + " | ".join(args.trees) + " |")
    print("|---|" + "---|" * len(args.trees))
    for i, (what, _) in enumerate(first):
        print(f"| {what} | " + " | ".join(table[src][i][1] for src in args.trees) + " |")
    if args.details:
        for src in args.trees:
            print("\n".join(details(src, found[src])))
    return 0


if __name__ == "__main__":
    sys.exit(main())
