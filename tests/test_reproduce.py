"""``rmdijkstra reproduce``: end to end in quick mode, statistics, figures, determinism, bad input."""

import json
import struct

import numpy as np
import pytest

import rmdijkstra.reproduce as rep
from rmdijkstra.cli.main import main
from rmdijkstra.reproduce import PAPER_METHODS, QUICK_COUNTS, QUICK_SEEDS, reproduce

RUN_FIELDS = {"experiment", "scenario", "method", "graph", "seed", "samples", "length", "graph_cost",
              "relative_error", "time_s"}


def without_times(value):
    """The document with every measured time removed: what must not depend on the run."""
    if isinstance(value, dict):
        return {k: without_times(v) for k, v in value.items() if "time" not in k}
    if isinstance(value, list):
        return [without_times(v) for v in value]
    return value


def png_size(path):
    header = path.read_bytes()[:24]
    assert header[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", header[16:24])


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce") / "results"
    document = reproduce(out, quick=True, progress=False)
    return out, document


def test_every_run_is_in_the_json_and_the_csv(quick):
    out, document = quick
    on_disk = json.loads((out / "results.json").read_text())
    assert on_disk == json.loads(json.dumps(document))
    runs = on_disk["runs"]
    per_scenario = QUICK_SEEDS * len(PAPER_METHODS) + 4 * len(QUICK_COUNTS) * QUICK_SEEDS
    assert len(runs) == 3 * per_scenario
    assert all(set(r) == RUN_FIELDS for r in runs)
    seeds = {(r["scenario"], r["method"]) : set() for r in runs if r["experiment"] == "paper"}
    for r in runs:
        if r["experiment"] == "paper":
            seeds[(r["scenario"], r["method"])].add(r["seed"])
    assert all(s == set(range(QUICK_SEEDS)) for s in seeds.values())
    rows = (out / "results.csv").read_text().strip().splitlines()
    assert rows[0].split(",") == list(rep._RUN_FIELDS) and len(rows) == len(runs) + 1


def test_summary_equals_the_statistics_recomputed_from_the_json(quick):
    out, document = quick
    runs, summary = document["runs"], document["summary"]
    markdown = (out / "summary.md").read_text()
    for name, table in summary["paper"].items():
        true = document["geodesic"][name]["length"]
        rm = {r["seed"]: r["length"] for r in runs if r["scenario"] == name and r["experiment"] == "paper"
              and r["method"] == "rm-dijkstra"}
        for method, stats in table.items():
            lengths = np.array([r["length"] for r in runs if r["scenario"] == name and r["experiment"] == "paper"
                                and r["method"] == method])
            assert stats["mean"] == pytest.approx(lengths.mean(), rel=1e-15)
            assert stats["std"] == pytest.approx(lengths.std(ddof=1), rel=1e-12)
            assert stats["median"] == np.median(lengths) and stats["min"] == lengths.min() and stats["max"] == lengths.max()
            assert stats["mean_relative_error"] == pytest.approx(np.mean(lengths / true - 1), rel=1e-12)
            if method != "rm-dijkstra":
                longer = np.mean([r["length"] > rm[r["seed"]] for r in runs if r["scenario"] == name
                                  and r["experiment"] == "paper" and r["method"] == method])
                assert stats["longer_than_rm_dijkstra"] == longer
            assert f"{stats['mean']:.6f}" in markdown and f"{stats['paper_length']:.6f}" in markdown
    # The published lengths are the paper's.
    assert summary["paper"]["one-peak"]["dijkstra"]["paper_length"] == 15.870241


def test_the_geodesic_is_the_yardstick(quick):
    _, document = quick
    assert document["geodesic"]["one-peak"]["length"] == pytest.approx(15.1479716562735, rel=1e-10)
    for r in document["runs"]:
        assert r["relative_error"] > 0  # no graph path beats the geodesic


def test_figures_exist_with_the_expected_size(quick):
    out, _ = quick
    for name in ("one-peak", "three-peaks", "four-peaks"):
        assert png_size(out / f"{name}.png") == (1300, 1100)
        assert png_size(out / f"{name}-convergence.png") == (1200, 480)
        assert (out / f"{name}.png").stat().st_size > 50_000


def test_same_seeds_same_json_whatever_the_jobs(tmp_path):
    a = reproduce(tmp_path / "a", scenarios=["one-peak"], quick=True, progress=False)
    b = reproduce(tmp_path / "b", scenarios=["one-peak"], quick=True, jobs=2, progress=False)
    assert without_times(a) == without_times(b)
    assert without_times(json.loads((tmp_path / "a" / "results.json").read_text())) == \
        without_times(json.loads((tmp_path / "b" / "results.json").read_text()))


def test_rerun_replaces_an_earlier_result_folder(tmp_path):
    out = tmp_path / "results"
    reproduce(out, scenarios=["one-peak"], quick=True, progress=False)
    (out / "stale.txt").write_text("from before")
    reproduce(out, scenarios=["one-peak"], quick=True, progress=False)
    assert not (out / "stale.txt").exists() and (out / "results.json").exists()


def test_an_interrupted_run_leaves_nothing(tmp_path, monkeypatch):
    calls = []

    def failing(task):
        calls.append(task)
        if len(calls) > 5:
            raise KeyboardInterrupt
        return rep.run_task.__wrapped__(task) if hasattr(rep.run_task, "__wrapped__") else original(task)

    original = rep.run_task
    monkeypatch.setattr(rep, "run_task", failing)
    with pytest.raises(KeyboardInterrupt):
        reproduce(tmp_path / "results", scenarios=["one-peak"], quick=True, progress=False)
    assert list(tmp_path.iterdir()) == []  # neither results/ nor a staging folder


def run_cli(argv, capsys):
    try:
        status = main(argv)
    except SystemExit as exit_:
        status = exit_.code
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def test_cli_quick_run(tmp_path, capsys):
    status, out, err = run_cli(["reproduce", "--quick", "--scenario", "four-peaks", "--out", str(tmp_path / "r"),
                                "--no-progress"], capsys)
    assert status == 0, err
    assert "four-peaks: geodesic 15.338164" in out
    assert (tmp_path / "r" / "summary.md").exists()


@pytest.mark.parametrize(
    "argv, expected",
    [
        (["--seeds", "0"], "--seeds must be an integer >= 1, got 0"),
        (["--seeds", "-3"], "--seeds must be an integer >= 1, got -3"),
        (["--jobs", "0"], "--jobs must be an integer >= 1, got 0"),
        (["--scenario", "two-peaks"], "unknown scenario 'two-peaks'; valid: 'one-peak', 'three-peaks', 'four-peaks'"),
        (["--out", "/proc/forbidden"], "is not writable"),
        (["--out", "{file}"], "is a file, not a folder"),
        (["--out", "{foreign}"], "holds files not written by rmdijkstra reproduce"),
    ],
)
def test_cli_bad_input(tmp_path, capsys, argv, expected):
    (tmp_path / "file").write_text("x")
    (tmp_path / "foreign").mkdir()
    (tmp_path / "foreign" / "mine.txt").write_text("keep me")
    argv = [a.format(file=tmp_path / "file", foreign=tmp_path / "foreign") for a in argv]
    status, out, err = run_cli(["reproduce", "--quick", "--no-progress", *argv], capsys)
    assert status == 2 and err.count("\n") == 1 and expected in err and "Traceback" not in err, err
    assert (tmp_path / "foreign" / "mine.txt").read_text() == "keep me"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file", "foreign"]


def test_quick_with_explicit_seeds_uses_them(tmp_path):
    document = reproduce(tmp_path / "r", scenarios=["one-peak"], quick=True, seeds=4, progress=False)
    assert document["config"]["seeds"] == 4
    assert {r["seed"] for r in document["runs"]} == {0, 1, 2, 3}


def test_a_repeated_scenario_is_refused(tmp_path):
    with pytest.raises(ValueError, match="scenario 'one-peak' is given more than once"):
        reproduce(tmp_path / "r", scenarios=["one-peak", "one-peak"], quick=True, progress=False)
    assert list(tmp_path.iterdir()) == []
