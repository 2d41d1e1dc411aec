"""The docstring examples of every module, run against the one rmdijkstra that the tests import.

Collecting them from ``src/`` with ``--doctest-modules`` would import a second copy of each module beside
an installed (non-editable) package; here they come from the imported package itself, whichever it is.
"""

import doctest
import importlib
import pkgutil
from pathlib import Path

import pytest

import rmdijkstra

PACKAGE = Path(rmdijkstra.__file__).parent
OPTIONS = doctest.NORMALIZE_WHITESPACE  # as pyproject's doctest_optionflags

# At least this many examples exist today (gaussian 2, function 3, expression 6, and more in scenarios and
# planner): the run must find them, so that it cannot pass by finding nothing.
MIN_EXAMPLES = 11


def _raise(name):
    raise  # a subpackage that fails to import is an error, not a package to skip quietly


def module_names() -> list[str]:
    """Every module of the package, ``__main__`` aside (importing it runs the command line)."""
    names = [rmdijkstra.__name__]
    for info in pkgutil.walk_packages(rmdijkstra.__path__, prefix=f"{rmdijkstra.__name__}.", onerror=_raise):
        if info.name.rpartition(".")[2] != "__main__":
            names.append(info.name)
    return sorted(names)


MODULES = module_names()


def examples(name: str) -> list[doctest.DocTest]:
    module = importlib.import_module(name)
    return [test for test in doctest.DocTestFinder().find(module) if test.examples]


def test_the_modules_are_the_imported_package():
    assert {"rmdijkstra.surfaces.gaussian", "rmdijkstra.surfaces.expression", "rmdijkstra.plotting"} <= set(MODULES)
    for name in MODULES:
        module = importlib.import_module(name)
        assert Path(module.__file__).resolve().is_relative_to(PACKAGE.resolve()), module.__file__


def test_the_examples_are_found():
    found = {name: sum(len(test.examples) for test in examples(name)) for name in MODULES}
    assert sum(found.values()) >= MIN_EXAMPLES, found
    for name in ("rmdijkstra.surfaces.gaussian", "rmdijkstra.surfaces.expression", "rmdijkstra.surfaces.function"):
        assert found[name] > 0, name


@pytest.mark.parametrize("name", [name for name in MODULES if examples(name)])
def test_docstring_examples(name):
    runner = doctest.DocTestRunner(optionflags=OPTIONS)
    report = []
    for test in examples(name):
        runner.run(test, out=report.append)
    results = runner.summarize(verbose=False)
    assert results.attempted == sum(len(test.examples) for test in examples(name)) > 0
    assert results.failed == 0, "".join(report)
