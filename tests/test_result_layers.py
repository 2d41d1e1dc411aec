"""The results/ and paper/ packages (issue 26): the old import paths are the same objects, no module of results/
imports the result back, batch knows no domain object, results pickle with the moved helpers, and the profile
measures the length the result reports."""

from __future__ import annotations

import ast
import importlib
import math
import pickle
from pathlib import Path

import numpy as np
import pytest

import rmdijkstra
import rmdijkstra.plotting  # the old top-level path, as a user imports it
from rmdijkstra import _pickling, batch
from rmdijkstra.errors import InvalidTypeError
from rmdijkstra.results import _types, formats
from rmdijkstra.results import profile as new_profile

PACKAGE = Path(rmdijkstra.__file__).parent

# A tilted plane z = A x + B y from START to GOAL: the geodesic is the straight segment, of length
# sqrt(|d|^2 + (g . d)^2) with d = GOAL - START and g = (A, B).
A, B = 0.5, 0.25
PLANE = f"{A}*x+{B}*y"
START, GOAL, BOUNDS = (0.0, 0.0), (4.0, 2.0), (0.0, 4.0, 0.0, 2.0)
PLANE_LENGTH = math.sqrt(4.0**2 + 2.0**2 + (A * 4.0 + B * 2.0) ** 2)  # sqrt(26.25)

#: How close the profile's own measure of the path comes to the result's length: both integrate it to about
#: 1e-13 relative (PANEL_RTOL, and surface_length's rtol=1e-12), by different rules.
MEASURED_RTOL = 1e-12


# ------------------------------------------------------------------------------ the old paths, the same objects


@pytest.mark.parametrize(
    ("old", "new"),
    [
        ("rmdijkstra.profile", "rmdijkstra.results.profile"),
        ("rmdijkstra.export", "rmdijkstra.results.export"),
        ("rmdijkstra.plotting", "rmdijkstra.results.plotting"),
        ("rmdijkstra._figure_args", "rmdijkstra.results._figure_args"),
        ("rmdijkstra.scenarios", "rmdijkstra.paper.scenarios"),
    ],
)
def test_an_old_module_re_exports_every_public_name_of_the_new_one(old, new):
    old_module, new_module = importlib.import_module(old), importlib.import_module(new)
    assert old_module.__all__ == new_module.__all__
    for name in new_module.__all__:
        assert getattr(old_module, name) is getattr(new_module, name), name


def test_the_old_results_module_s_names_are_the_package_s():
    import rmdijkstra.results as results

    assert results.PlanResult is rmdijkstra.PlanResult is results.result.PlanResult
    assert results.DistanceField is rmdijkstra.DistanceField is results.result.DistanceField
    assert results.json_ready is formats.json_ready
    assert results.__all__ == ["PlanResult", "DistanceField", "json_ready"]
    # The private names the planner and batch imported from the old module.
    assert results.cloudpickled is _pickling.cloudpickled is batch.cloudpickled
    assert results._picklable is _pickling.picklable
    assert results._CLOUDPICKLING is _pickling._CLOUDPICKLING
    assert results._DropsUnpicklableSurface is _types.DropsUnpicklableSurface


def test_the_names_that_moved_between_modules_are_still_where_they_were():
    import rmdijkstra.export as export

    assert export.json_ready is formats.json_ready
    assert export.wrap_longitude is formats.wrap_longitude
    assert export.profile_csv is new_profile.profile_csv
    assert export.CSV_COLUMNS is new_profile.CSV_COLUMNS == ("distance", "x", "y", "z", "slope")
    assert rmdijkstra.profile._path_of is new_profile._path_of
    assert rmdijkstra.Profile is new_profile.Profile and rmdijkstra.PathStatistics is new_profile.PathStatistics


def test_the_old_reproduce_module_is_the_new_one_so_a_monkeypatch_reaches_the_code(monkeypatch):
    import rmdijkstra.paper.reproduce as new
    import rmdijkstra.reproduce as old

    assert old is new and rmdijkstra.reproduce is new
    monkeypatch.setattr(old, "CHECKPOINT_SECONDS", 5.0)
    assert new.CHECKPOINT_SECONDS == 5.0


# ------------------------------------------------------------------------------------------- the imports


def _imports(path: Path) -> set[str]:
    """Every module a file imports, at module or function level, as absolute dotted names."""
    # The file's own dotted name ("rmdijkstra.results.__init__" for a package): level n strips its last n parts.
    package = ".".join(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = package.split(".")[: -node.level] if node.level else []
            module = ".".join([*base, node.module] if node.module else base)
            found.add(module)
            found.update(f"{module}.{alias.name}" for alias in node.names)
    return found


RESULTS = PACKAGE / "results"


@pytest.mark.parametrize("name", ["formats", "_types", "profile", "export", "_figure_args", "plotting"])
def test_no_module_of_results_imports_the_result_back(name):
    imported = _imports(RESULTS / f"{name}.py")
    assert "rmdijkstra.results.result" not in imported
    assert "rmdijkstra.results" not in imported  # nor the package, which imports the result
    assert not {"rmdijkstra.results.PlanResult", "rmdijkstra.results.DistanceField"} & imported


@pytest.mark.parametrize("name", ["result", "formats", "_types", "profile", "export", "_figure_args", "plotting"])
def test_results_import_no_algorithm(name):
    imported = _imports(RESULTS / f"{name}.py")
    assert not {m for m in imported if m.split(".")[:2] in (["rmdijkstra", "planner"], ["rmdijkstra", "methods"])}
    # Only the curves of geodesic/ (until they move to numerics/), never its algorithms.
    assert {m for m in imported if m.startswith("rmdijkstra.geodesic")} <= {
        "rmdijkstra.geodesic.curves",
        "rmdijkstra.geodesic.curves.SpectralCurve",
    }


def test_the_profile_and_the_export_do_not_import_each_other_in_a_circle():
    assert not {m for m in _imports(RESULTS / "profile.py") if m.startswith("rmdijkstra.results.export")}
    assert "rmdijkstra.results.profile" in _imports(RESULTS / "export.py")


@pytest.mark.parametrize("path", ["batch.py", "_pickling.py"])
def test_infrastructure_imports_no_domain_object(path):
    imported = _imports(PACKAGE / path)
    domain = ("results", "planner", "methods", "profile", "export", "plotting", "paper", "geodesic")
    assert not {m for m in imported if m.split(".")[:2] in [["rmdijkstra", d] for d in domain]}


def _function_level_imports(path: Path) -> set[str]:
    names = set()
    for function in ast.walk(ast.parse(path.read_text())):
        if isinstance(function, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for node in ast.walk(function):
                if isinstance(node, ast.Import):
                    names.update(alias.name.split(".")[0] for alias in node.names)
                elif isinstance(node, ast.ImportFrom):
                    names.add("." * node.level + (node.module or "").split(".")[0])
    return names


@pytest.mark.parametrize(
    "path",
    sorted(
        str(p.relative_to(PACKAGE))
        for p in [*RESULTS.glob("*.py"), *(PACKAGE / "paper").glob("*.py"), PACKAGE / "_pickling.py"]
    ),
)
def test_a_function_level_import_is_only_of_an_optional_heavy_dependency(path):
    assert _function_level_imports(PACKAGE / path) <= {"matplotlib", "shapely", "cloudpickle"}


# ------------------------------------------------------------------------------------------------ pickling


def _lambda_plane():
    return rmdijkstra.FunctionSurface(lambda x, y: A * x + B * y, lambda x, y: (A + 0 * x, B + 0 * y))


def test_a_result_pickles_whole_and_its_numbers_come_back_exactly():
    result = rmdijkstra.plan(PLANE, START, GOAL, bounds=BOUNDS, samples=0)
    back = pickle.loads(pickle.dumps(result))
    assert back.length == result.length == pytest.approx(PLANE_LENGTH, rel=1e-15)
    np.testing.assert_array_equal(back.vertices, result.vertices)
    assert back.statistics == result.statistics  # the surface came back too


def test_a_lambda_surface_is_dropped_by_pickle_and_kept_by_cloudpickled():
    pytest.importorskip("cloudpickle")
    result = rmdijkstra.plan(_lambda_plane(), START, GOAL, bounds=BOUNDS, samples=0)
    assert not _pickling.picklable(result.surface)
    plain = pickle.loads(pickle.dumps(result))
    assert plain.surface is None and plain.length == result.length
    shipped = pickle.loads(_pickling.cloudpickled(result))
    assert shipped.surface is not None and shipped.statistics == result.statistics
    assert not _pickling._CLOUDPICKLING.get()  # reset once it is done


def test_a_lambda_is_picklable_only_inside_cloudpickled():
    pytest.importorskip("cloudpickle")

    def square(x):
        return x * x

    seen = []

    class Probe:
        def __reduce__(self):
            seen.append(_pickling.picklable(lambda: square))
            return (int, (0,))

    assert _pickling.picklable(square) is False  # a local function: pickle refuses it
    assert pickle.loads(_pickling.cloudpickled(Probe())) == 0
    assert seen == [True]


# ------------------------------------------------------------------------------ the profile and the length


def test_the_profile_of_a_straight_path_on_a_tilted_plane_is_the_closed_form():
    result = rmdijkstra.plan(PLANE, START, GOAL, bounds=BOUNDS, samples=0)
    profile = result.profile(5)
    fractions = np.linspace(0.0, 1.0, 5)
    np.testing.assert_allclose(profile.x, 4.0 * fractions, rtol=0, atol=1e-14)
    np.testing.assert_allclose(profile.y, 2.0 * fractions, rtol=0, atol=1e-14)
    np.testing.assert_allclose(profile.z, A * profile.x + B * profile.y, rtol=0, atol=1e-14)
    rise = (A * 4.0 + B * 2.0) / math.hypot(4.0, 2.0)  # dz per unit of plane distance
    np.testing.assert_allclose(profile.slope, math.degrees(math.atan(rise)), rtol=1e-14)
    assert profile.distance[-1] == result.length  # the last distance is the result's length, exactly


@pytest.mark.parametrize("method", ["rm-dijkstra", "geodesic"])
def test_the_profile_measures_the_length_the_result_reports(method):
    kwargs = {"samples": 60, "rng": 1} if method == "rm-dijkstra" else {}
    result = rmdijkstra.plan(
        "sin(x)*cos(y)", (0.0, 0.0), (3.0, 2.0), bounds=(-0.5, 3.5, -0.5, 2.5), method=method, **kwargs
    )
    measured = float(new_profile._panels(result).lengths.sum())
    assert measured == pytest.approx(result.length, rel=MEASURED_RTOL)
    assert result.statistics.surface_length == result.length


def test_the_geodesic_on_a_tilted_plane_is_the_chord_and_its_profile_climbs_evenly():
    result = rmdijkstra.plan(PLANE, START, GOAL, bounds=BOUNDS, method="geodesic")
    assert result.length == pytest.approx(PLANE_LENGTH, rel=1e-14)
    statistics = result.statistics
    gain = A * 4.0 + B * 2.0
    assert statistics.elevation_gain == pytest.approx(gain, rel=1e-13) and statistics.elevation_loss < 1e-13
    assert statistics.plane_length == pytest.approx(math.hypot(4.0, 2.0), rel=1e-13)


def test_the_csv_is_one_writer_whichever_way_it_is_reached(tmp_path):
    profile = rmdijkstra.plan(PLANE, START, GOAL, bounds=BOUNDS, samples=0).profile(3)
    text = profile.to_csv(tmp_path / "p.csv")
    assert text == rmdijkstra.export.profile_csv(profile) == (tmp_path / "p.csv").read_text()
    assert text.splitlines()[0] == "distance,x,y,z,slope"
    assert [float(v) for v in text.splitlines()[-1].split(",")[:4]] == [profile.distance[-1], 4.0, 2.0, 2.5]


# ----------------------------------------------------------------------------------- the moved helpers


def test_json_ready_and_wrap_longitude():
    assert formats.json_ready({"a": np.float64(1.5), "b": [np.int64(2), math.inf, -math.inf, math.nan]}) == {
        "a": 1.5,
        "b": [2, None, None, None],
    }
    np.testing.assert_array_equal(formats.wrap_longitude([0.0, 180.0, 359.5, -180.5]), [0.0, -180.0, -0.5, 179.5])


def test_plotting_checks_against_the_bases_which_only_the_result_types_have():
    result = rmdijkstra.plan(PLANE, START, GOAL, bounds=BOUNDS, samples=0)
    assert isinstance(result, _types.PlanResultBase) and not isinstance(result, _types.DistanceFieldBase)
    with pytest.raises(InvalidTypeError, match=r"^result must be a PlanResult \(what plan\(\) or a Planner returns\)"):
        rmdijkstra.plotting.plot_plane_path(42)
    with pytest.raises(InvalidTypeError, match=r"^field must be a DistanceField"):
        rmdijkstra.plotting.plot_field(result)


# --------------------------------------------------------------------------------- the paper's reproduction


def test_the_paper_s_tasks_come_from_its_table_and_the_registry():
    from rmdijkstra.paper import reproduce

    todo = reproduce.tasks(["one-peak"], 2, (100,), quadrature="adaptive")
    paper = [t for t in todo if t.experiment == "paper"]
    assert [(t.method, t.graph, t.seed, t.samples, t.quadrature) for t in paper] == [
        ("rm-dijkstra", "complete", 0, 500, "adaptive"),
        ("dijkstra", "knn", 0, 500, None),
        ("astar", "knn", 0, 500, None),
        ("rm-dijkstra", "complete", 1, 500, "adaptive"),
        ("dijkstra", "knn", 1, 500, None),
        ("astar", "knn", 1, 500, None),
    ]
    convergence = [(t.method, t.graph, t.quadrature) for t in todo if t.experiment == "convergence"]
    assert (
        convergence
        == [("rm-dijkstra", "complete", "adaptive")] * 2
        + [("rm-dijkstra", "knn", "adaptive")] * 2
        + [("dijkstra", "knn", None)] * 2
        + [("astar", "knn", None)] * 2
    )
    # Only the methods whose registry entry takes a quadrature are given one: rm-astar too, were it run.
    assert reproduce._weights("rm-astar", 8) == 8 and reproduce._weights("geodesic", 8) is None
