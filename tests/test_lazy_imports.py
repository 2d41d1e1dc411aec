"""Lazy imports (issue 27): ``import rmdijkstra`` and ``rmdijkstra --help`` import no heavy dependency, and every
public name still resolves to the object its module defines.

The package ``__init__`` files name where each of their names lives (:func:`rmdijkstra._lazy.lazy_package`)
and import it on first use; their ``TYPE_CHECKING`` blocks import the same names for readers and type
checkers, and a test below holds the two to each other. What a fresh interpreter imports is read from
``sys.modules`` in a child process (this one has imported everything long since).
"""

from __future__ import annotations

import ast
import importlib
import json
import os
import subprocess
import sys
import types
from pathlib import Path

import pytest

import rmdijkstra
from rmdijkstra._lazy import lazy_package
from rmdijkstra.cli.main import build_parser, main

SRC = Path(rmdijkstra.__file__).resolve().parents[1]
PACKAGE = SRC / "rmdijkstra"
#: What no command's parser imports: the heavy optional dependencies (plots, rasters, projections, clusters).
HEAVY = ("matplotlib", "dask", "distributed", "rasterio", "pyproj", "shapely")
#: What neither ``import rmdijkstra`` nor ``rmdijkstra --help`` imports: those, numpy and scipy too.
NEVER_ON_IMPORT = (*HEAVY, "scipy", "numpy")
#: Not for an analytic surface's route by the paper's method: they serve rasters, no-data, plots and pools.
NEVER_ON_ANALYTIC_PLAN = (*HEAVY, "scipy.interpolate", "scipy.ndimage", "rmdijkstra.paper.reproduce")
#: Not for a raster without no-data read from a .npy (its spline needs scipy.interpolate, no more).
NEVER_ON_RASTER_PLAN = (*HEAVY, "scipy.ndimage", "rmdijkstra.paper.reproduce")

# A child interpreter: the modules imported after each step (and each step's exit status, under "status"), as
# JSON on its last line of stdout.
_CHILD = """
import json, sys
steps = {"status": {}}
import rmdijkstra
steps["import"] = sorted(sys.modules)
from rmdijkstra.cli.main import main
for name, argv in json.loads(sys.argv[1]).items():
    try:
        steps["status"][name] = main(argv)
    except SystemExit as stop:
        steps["status"][name] = stop.code
    steps[name] = sorted(sys.modules)
print(json.dumps(steps))
"""
#: After the interpreter's ``import rmdijkstra``, each step's command line (``{dem}``: a .npy raster's path).
_STEPS = {
    "--help": ["--help"],
    "plan --help": ["plan", "--help"],
    "plan": [
        *("plan", "--surface", "x*y", "--bounds", "0,1,0,1", "--start", "0.1,0.1", "--goal", "0.9,0.9"),
        *("--method", "dijkstra", "--samples", "30", "--seed", "0", "--no-progress", "--json"),
    ],
    "plan --dem": [
        *("plan", "--dem", "{dem}", "--start", "2,2", "--goal", "17,17"),
        *("--method", "dijkstra", "--samples", "30", "--seed", "0", "--no-progress", "--json"),
    ],
}


def _lazy_packages() -> list[str]:
    """Every package of the library whose ``__init__`` calls ``lazy_package``."""
    found = []
    for path in sorted(PACKAGE.rglob("__init__.py")):
        if "lazy_package(" in path.read_text(encoding="utf-8"):
            found.append(".".join(path.relative_to(SRC).parent.parts))
    return found


@pytest.fixture(scope="module")
def fresh(tmp_path_factory) -> dict[str, set[str]]:
    """The modules a fresh interpreter holds after ``import rmdijkstra``, then after each of :data:`_STEPS`."""
    import numpy as np

    dem = tmp_path_factory.mktemp("lazy") / "dem.npy"
    y, x = np.mgrid[0:20, 0:20].astype(float)
    np.save(dem, 0.1 * x * y)  # a 20 x 20 raster of 1 m cells, every cell with data
    dem.with_suffix(".json").write_text(json.dumps({"transform": [1, 0, 0, 0, -1, 20]}))
    steps = {name: [str(dem) if token == "{dem}" else token for token in argv] for name, argv in _STEPS.items()}
    env = {**os.environ, "PYTHONPATH": str(SRC), "MPLBACKEND": "Agg"}
    command = [sys.executable, "-c", _CHILD, json.dumps(steps)]
    done = subprocess.run(command, env=env, capture_output=True, text=True, check=True)
    found = json.loads(done.stdout.splitlines()[-1])
    assert found.pop("status") == dict.fromkeys(_STEPS, 0), done.stderr  # every step ran, and succeeded
    return {step: set(modules) for step, modules in found.items()}


def _imported(modules: set[str], names) -> list[str]:
    return sorted(name for name in names if name in modules or any(m.startswith(name + ".") for m in modules))


def test_import_rmdijkstra_imports_no_heavy_dependency(fresh):
    assert _imported(fresh["import"], NEVER_ON_IMPORT) == []
    assert "rmdijkstra.planner" not in fresh["import"]


def test_help_imports_no_heavy_dependency_and_no_command(fresh):
    assert _imported(fresh["--help"], NEVER_ON_IMPORT) == []
    assert not {"rmdijkstra.cli.plan", "rmdijkstra.cli.options", "rmdijkstra.planner"} & fresh["--help"]


def test_a_commands_help_and_an_analytic_route_import_no_raster_reader_plot_or_pool(fresh):
    assert _imported(fresh["plan --help"], HEAVY) == []
    assert _imported(fresh["plan"], NEVER_ON_ANALYTIC_PLAN) == []


def test_a_route_on_a_raster_without_no_data_imports_no_reader_of_no_data_nor_plot(fresh):
    assert "rmdijkstra.surfaces.raster" in fresh["plan --dem"] and "scipy.interpolate" in fresh["plan --dem"]
    assert _imported(fresh["plan --dem"], NEVER_ON_RASTER_PLAN) == []


def test_every_public_name_resolves_to_its_modules_object():
    namespace: dict = {}
    exec("from rmdijkstra import *", namespace)
    assert set(rmdijkstra.__all__) <= set(namespace) and set(rmdijkstra.__all__) <= set(dir(rmdijkstra))
    assert namespace["Planner"] is importlib.import_module("rmdijkstra.planner").Planner
    assert namespace["read_dem"] is importlib.import_module("rmdijkstra.surfaces.dem").read_dem
    assert namespace["__version__"] == importlib.import_module("rmdijkstra._version").__version__


@pytest.mark.parametrize("package", _lazy_packages())
def test_each_lazy_name_is_the_object_its_module_defines(package):
    module = importlib.import_module(package)
    exports = module._lazy_exports
    assert set(getattr(module, "__all__", ())) <= set(exports) | set(vars(module))
    for name, source in exports.items():
        origin, _, attribute = source.partition(":")
        assert getattr(module, name) is getattr(importlib.import_module(origin, package), attribute), name


def _typing_imports(package: str) -> dict[str, str]:
    """The names the package's ``if TYPE_CHECKING:`` block imports, each as ``"module:attribute"``."""
    tree = ast.parse((SRC / Path(*package.split(".")) / "__init__.py").read_text(encoding="utf-8"))
    found = {}
    for node in tree.body:
        if isinstance(node, ast.If) and isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING":
            for statement in node.body:
                assert isinstance(statement, ast.ImportFrom), ast.unparse(statement)
                for alias in statement.names:
                    found[alias.asname or alias.name] = f"{'.' * statement.level}{statement.module}:{alias.name}"
    return found


@pytest.mark.parametrize("package", _lazy_packages())
def test_the_typing_block_imports_what_the_lazy_table_lends(package):
    assert _typing_imports(package) == importlib.import_module(package)._lazy_exports


def test_a_name_shared_with_a_submodule_stays_the_name():
    # The import system binds a submodule onto its package when it is first imported; the exported name wins,
    # as it did when the __init__ imported it eagerly.
    astar_module = importlib.import_module("rmdijkstra.search.astar")
    refine_module = importlib.import_module("rmdijkstra.geodesic.refine")
    from rmdijkstra.geodesic import refine
    from rmdijkstra.search import astar

    assert isinstance(astar_module, types.ModuleType) and astar is astar_module.astar
    assert refine is refine_module.refine and rmdijkstra.search.astar is astar


def test_a_submodule_is_an_attribute_of_its_package_and_an_unknown_name_is_an_attribute_error():
    assert rmdijkstra.geodesic.corridors is importlib.import_module("rmdijkstra.geodesic.corridors")
    with pytest.raises(AttributeError, match=r"module 'rmdijkstra\.surfaces' has no attribute 'Nowhere'"):
        rmdijkstra.surfaces.Nowhere  # noqa: B018 - the attribute access is the test
    assert not hasattr(rmdijkstra, "__wrapped__")


def test_lazy_package_imports_a_name_once_and_lists_it(monkeypatch):
    package = types.ModuleType("lazy_probe")
    monkeypatch.setitem(sys.modules, "lazy_probe", package)
    lazy_package("lazy_probe", {"json": ("dumps", "loads as parse"), "types": ("ModuleType",)})
    assert "dumps" not in vars(package) and {"dumps", "parse", "ModuleType"} <= set(dir(package))
    assert package.dumps is json.dumps and package.parse is json.loads
    assert vars(package)["dumps"] is json.dumps  # kept: the next access is a plain attribute
    package.ModuleType = types.ModuleType  # a plain assignment is kept ...
    assert package.ModuleType is types.ModuleType
    package.parse = types  # ... and so is a module that is not the package's submodule of that name
    assert package.parse is types


def test_the_top_level_help_is_the_same_whichever_command_is_built_in_full():
    full = build_parser().format_help()
    assert build_parser("").format_help() == full and build_parser("plan").format_help() == full
    for line in ("plan a shortest path", "the distance field", "rerun the paper's experiments"):
        assert line in full


def test_version_prints_the_installed_version_on_stdout(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr() == (f"rmdijkstra {rmdijkstra.__version__}\n", "")
