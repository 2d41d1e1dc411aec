"""``rmdijkstra reproduce``: end to end in quick mode, statistics, figures, determinism, bad input, signals.

One quick reproduction of every scenario (the ``quick`` fixture) is shared by the tests that only read
its output; the tests that need runs of their own keep them small: one scenario, one seed where the
assertion allows, and no figures where the test is not about them (``no_figures``).
"""

import json
import os
import signal
import struct
import subprocess
import sys
import textwrap
import threading
import time
from types import SimpleNamespace

import numpy as np
import pytest

import rmdijkstra.reproduce as rep
from rmdijkstra.cli.main import main
from rmdijkstra.errors import InvalidTypeError, InvalidValueError
from rmdijkstra.reproduce import MARKER, PAPER_METHODS, QUICK_COUNTS, QUICK_SEEDS, reproduce

RUN_FIELDS = {
    "experiment",
    "scenario",
    "method",
    "graph",
    "seed",
    "samples",
    "length",
    "graph_cost",
    "relative_error",
    "cost_agrees",
    "time_s",
    "warnings",
}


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


def backend_setting():
    """matplotlib's backend setting as stored: rcParams["backend"] and get_backend() would pick one (and import
    pyplot) when none is chosen yet, which is what must not happen."""
    import matplotlib

    return dict.__getitem__(matplotlib.rcParams, "backend")


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """The one full quick reproduction, watched for global matplotlib state: a backend switch or pyplot."""
    import matplotlib

    out = tmp_path_factory.mktemp("reproduce") / "results"
    pyplot_before = "matplotlib.pyplot" in sys.modules
    backend_before = backend_setting()
    # get_backend() picks a backend, importing pyplot, if none is chosen: ask only if pyplot is there already.
    get_backend_before = matplotlib.get_backend() if pyplot_before else None
    switches = []
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(matplotlib, "use", lambda *args, **kwargs: switches.append(args))
        if pyplot_before:  # already imported by an earlier test: then it must not be called
            import matplotlib.pyplot as plt

            for name in ("figure", "subplots", "gcf", "gca", "switch_backend"):
                mp.setattr(plt, name, lambda *args, _name=name, **kwargs: switches.append((_name, args)))
        document = reproduce(out, quick=True, progress=False)
    return SimpleNamespace(
        out=out,
        document=document,
        switches=switches,
        backend_before=backend_before,
        backend_after=backend_setting(),
        pyplot_before=pyplot_before,
        pyplot_after="matplotlib.pyplot" in sys.modules,
        get_backend_before=get_backend_before,
        get_backend_after=matplotlib.get_backend() if pyplot_before else None,
    )


@pytest.fixture
def no_figures(monkeypatch):
    """Skip the figures (most of a quick run's time) in a test that is not about them."""
    drawn = []
    monkeypatch.setattr(rep, "_figures", lambda folder, *args, **kwargs: drawn.append(folder))
    return drawn


# The readers of the one quick reproduction share a worker under xdist, so that it runs once.
@pytest.mark.slow
@pytest.mark.xdist_group("reproduce-quick")
def test_every_run_is_in_the_json_and_the_csv(quick):
    out, document = quick.out, quick.document
    on_disk = json.loads((out / "results.json").read_text())
    assert on_disk == json.loads(json.dumps(document))
    runs = on_disk["runs"]
    per_scenario = QUICK_SEEDS * len(PAPER_METHODS) + 4 * len(QUICK_COUNTS) * QUICK_SEEDS
    assert len(runs) == 3 * per_scenario
    assert all(set(r) == RUN_FIELDS for r in runs)
    seeds = {(r["scenario"], r["method"]): set() for r in runs if r["experiment"] == "paper"}
    for r in runs:
        if r["experiment"] == "paper":
            seeds[(r["scenario"], r["method"])].add(r["seed"])
    assert all(s == set(range(QUICK_SEEDS)) for s in seeds.values())
    rows = (out / "results.csv").read_text().strip().splitlines()
    assert rows[0].split(",") == list(rep._RUN_FIELDS) and len(rows) == len(runs) + 1


@pytest.mark.slow
@pytest.mark.xdist_group("reproduce-quick")
def test_summary_equals_the_statistics_recomputed_from_the_json(quick):
    out, document = quick.out, quick.document
    runs, summary = document["runs"], document["summary"]
    markdown = (out / "summary.md").read_text()
    for name, table in summary["paper"].items():
        true = document["geodesic"][name]["length"]
        rm = {
            r["seed"]: r["length"]
            for r in runs
            if r["scenario"] == name and r["experiment"] == "paper" and r["method"] == "rm-dijkstra"
        }
        for method, stats in table.items():
            lengths = np.array(
                [
                    r["length"]
                    for r in runs
                    if r["scenario"] == name and r["experiment"] == "paper" and r["method"] == method
                ]
            )
            assert stats["mean"] == pytest.approx(lengths.mean(), rel=1e-15)
            assert stats["std"] == pytest.approx(lengths.std(ddof=1), rel=1e-12)
            assert (
                stats["median"] == np.median(lengths)
                and stats["min"] == lengths.min()
                and stats["max"] == lengths.max()
            )
            assert stats["mean_relative_error"] == pytest.approx(np.mean(lengths / true - 1), rel=1e-12)
            if method != "rm-dijkstra":
                longer = np.mean(
                    [
                        r["length"] > rm[r["seed"]]
                        for r in runs
                        if r["scenario"] == name and r["experiment"] == "paper" and r["method"] == method
                    ]
                )
                assert stats["longer_than_rm_dijkstra"] == longer
            assert f"{stats['mean']:.6f}" in markdown and f"{stats['paper_length']:.6f}" in markdown
    # The published lengths are the paper's.
    assert summary["paper"]["one-peak"]["dijkstra"]["paper_length"] == 15.870241


@pytest.mark.slow
@pytest.mark.xdist_group("reproduce-quick")
def test_the_geodesic_is_the_yardstick(quick):
    document = quick.document
    assert document["geodesic"]["one-peak"]["length"] == pytest.approx(15.1479716562735, rel=1e-10)
    for r in document["runs"]:
        assert r["relative_error"] > 0  # no graph path beats the geodesic


@pytest.mark.slow
@pytest.mark.xdist_group("reproduce-quick")
def test_figures_exist_with_the_expected_size(quick):
    for name in ("one-peak", "three-peaks", "four-peaks"):
        assert png_size(quick.out / f"{name}.png") == (1300, 1100)
        assert png_size(quick.out / f"{name}-convergence.png") == (1200, 480)
        assert (quick.out / f"{name}.png").stat().st_size > 50_000


@pytest.mark.slow
@pytest.mark.xdist_group("reproduce-quick")
def test_the_figures_leave_matplotlib_as_it_was(quick):
    # No backend switch (matplotlib.use), no pyplot figure, and pyplot not even imported if it was not.
    assert quick.switches == []
    assert quick.backend_after is quick.backend_before or quick.backend_after == quick.backend_before
    if quick.pyplot_before:
        assert quick.get_backend_after == quick.get_backend_before
    else:
        assert not quick.pyplot_after


def test_same_seeds_same_json_whatever_the_jobs(tmp_path, no_figures):
    a = reproduce(tmp_path / "a", scenarios=["one-peak"], quick=True, seeds=1, progress=False)
    b = reproduce(tmp_path / "b", scenarios=["one-peak"], quick=True, seeds=1, jobs=2, progress=False)
    assert len(a["runs"]) == len(PAPER_METHODS) + 4 * len(QUICK_COUNTS)
    assert without_times(a) == without_times(b)
    assert without_times(json.loads((tmp_path / "a" / "results.json").read_text())) == without_times(
        json.loads((tmp_path / "b" / "results.json").read_text())
    )


def test_rerun_replaces_an_earlier_result_folder(tmp_path, no_figures):
    out = tmp_path / "results"
    reproduce(out, scenarios=["one-peak"], quick=True, seeds=1, progress=False)
    (out / "stale.txt").write_text("from before")
    reproduce(out, scenarios=["one-peak"], quick=True, seeds=1, progress=False)
    assert not (out / "stale.txt").exists() and (out / "results.json").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]  # no staging or old folder left


def test_an_interrupted_run_leaves_nothing(tmp_path, monkeypatch):
    original, calls = rep.run_task, []

    def failing(task):
        calls.append(task)
        if len(calls) > 5:
            raise KeyboardInterrupt
        return original(task)

    monkeypatch.setattr(rep, "run_task", failing)
    with pytest.raises(KeyboardInterrupt):
        reproduce(tmp_path / "results", scenarios=["one-peak"], quick=True, progress=False)
    assert len(calls) == 6
    # Neither results/ nor a staging folder: only the finished runs' checkpoint, to resume from.
    assert [p.name for p in tmp_path.iterdir()] == [".results.checkpoint.json"]
    assert len(json.loads((tmp_path / ".results.checkpoint.json").read_text())["runs"]) == 5


def test_an_interrupt_between_the_renames_keeps_the_earlier_results(tmp_path, monkeypatch, no_figures):
    out = tmp_path / "results"
    out.mkdir()
    (out / MARKER).write_text("")
    (out / "earlier.txt").write_text("keep me")
    rename, renames = type(out).rename, []

    def interrupted_second_rename(self, target):
        renames.append(self)
        if len(renames) == 2:  # the staging folder into place, after the earlier results were moved aside
            raise KeyboardInterrupt
        return rename(self, target)

    monkeypatch.setattr(type(out), "rename", interrupted_second_rename)
    with pytest.raises(KeyboardInterrupt):
        reproduce(out, scenarios=["one-peak"], quick=True, seeds=1, progress=False)
    assert len(renames) == 3  # aside, (interrupted), back
    assert (out / "earlier.txt").read_text() == "keep me"
    # Every run had finished: the checkpoint holds them all, for --resume to write the results without a run.
    assert sorted(p.name for p in tmp_path.iterdir()) == [".results.checkpoint.json", "results"]
    assert len(json.loads((tmp_path / ".results.checkpoint.json").read_text())["runs"]) == 15


def run_cli(argv, capsys):
    try:
        status = main(argv)
    except SystemExit as exit_:
        status = exit_.code
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def test_cli_quick_run(tmp_path, capsys, no_figures):
    status, out, err = run_cli(
        [
            "reproduce",
            "--quick",
            "--seeds",
            "1",
            "--scenario",
            "four-peaks",
            "--out",
            str(tmp_path / "r"),
            "--no-progress",
        ],
        capsys,
    )
    assert status == 0, err
    assert "four-peaks: geodesic 15.338164" in out
    assert (tmp_path / "r" / "summary.md").exists()
    assert len(no_figures) == 1


@pytest.mark.parametrize(
    "argv, expected",
    [
        (["--seeds", "0"], "--seeds must be an integer >= 1, got 0"),
        (["--seeds", "-3"], "--seeds must be an integer >= 1, got -3"),
        (["--jobs", "0"], "--jobs must be an integer >= 1, got 0"),
        (["--scenario", "two-peaks"], "unknown --scenario 'two-peaks'; valid: 'one-peak', 'three-peaks', 'four-peaks'"),
        (
            ["--scenario", "one-peak", "--scenario", "one-peak"],
            "scenario 'one-peak' is given more than once in --scenario",
        ),
        (["--out", "/proc/forbidden"], "is not writable"),
        (["--out", "{file}"], "--out '{file}' is a file, not a folder"),
        (["--out", "{foreign}"], "--out '{foreign}' holds files not written by rmdijkstra reproduce"),
    ],
)
def test_cli_bad_input(tmp_path, capsys, argv, expected):
    (tmp_path / "file").write_text("x")
    (tmp_path / "foreign").mkdir()
    (tmp_path / "foreign" / "mine.txt").write_text("keep me")
    names = {"file": tmp_path / "file", "foreign": tmp_path / "foreign"}
    argv = [a.format(**names) for a in argv]
    status, _out, err = run_cli(["reproduce", "--quick", "--no-progress", *argv], capsys)
    assert status == 2 and err.count("\n") == 1 and expected.format(**names) in err and "Traceback" not in err, err
    assert (tmp_path / "foreign" / "mine.txt").read_text() == "keep me"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file", "foreign"]


@pytest.fixture
def no_work(monkeypatch):
    """Fail the test if a reproduction gets as far as its first plan (the tests check for a staging folder)."""

    def started(*args, **kwargs):
        raise AssertionError("the reproduction started")

    monkeypatch.setattr(rep, "_reproduce_into", started)


@pytest.mark.parametrize(
    "out, where",
    [
        (".", "is the current folder"),
        ("", "is the current folder"),
        ("{cwd}", "is the current folder"),
        ("sub/..", "is the current folder"),
        ("..", "is a parent of the current folder"),
        ("../..", "is a parent of the current folder"),
        ("/", "is a parent of the current folder"),
    ],
)
def test_cli_out_the_current_folder_or_a_parent_is_refused_before_any_work(
    tmp_path, monkeypatch, capsys, no_work, out, where
):
    cwd = tmp_path / "work"
    cwd.mkdir()
    (cwd / MARKER).write_text("")  # even a folder an earlier run wrote: it cannot be swapped from inside
    monkeypatch.chdir(cwd)
    out = out.format(cwd=cwd)
    status, stdout, err = run_cli(["reproduce", "--quick", "--no-progress", "--out", out], capsys)
    assert status == 2 and err.count("\n") == 1 and "Traceback" not in err, err
    assert f"--out {out!r} {where}" in err and stdout == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == ["work"]
    assert sorted(p.name for p in cwd.iterdir()) == [MARKER]


def test_library_out_the_current_folder_is_refused(tmp_path, monkeypatch, no_work):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(InvalidValueError, match=r"^out '\.' is the current folder; the results replace the whole"):
        reproduce(".", scenarios=["one-peak"], quick=True, progress=False)


@pytest.mark.parametrize(
    "kwargs, error, message",
    [
        ({"seeds": 0}, InvalidValueError, "seeds must be an integer >= 1, got 0"),
        ({"seeds": 2.5}, InvalidValueError, "seeds must be an integer >= 1, got 2.5"),
        ({"jobs": 0}, InvalidValueError, "jobs must be an integer >= 1, got 0"),
        ({"scenarios": ["two-peaks"]}, InvalidValueError, "unknown scenario 'two-peaks'; valid: 'one-peak'"),
        ({"scenarios": []}, InvalidValueError, "scenarios must name at least one scenario, got []"),
        (
            {"scenarios": ["one-peak", "one-peak"]},
            InvalidValueError,
            "scenario 'one-peak' is given more than once in scenarios; each is run once",
        ),
        (
            {"scenarios": "one-peak"},
            InvalidTypeError,
            "scenarios must be a list of scenario names, got the single str 'one-peak'",
        ),
        ({"scenarios": 3}, InvalidTypeError, "scenarios must be a list of scenario names, got int 3"),
        ({"out": 42}, InvalidTypeError, "out must be a path (str or os.PathLike), got int 42"),
    ],
)
def test_library_errors_name_the_parameters(tmp_path, no_work, kwargs, error, message):
    kwargs = {"out": tmp_path / "r", "scenarios": ["one-peak"], "quick": True, "progress": False, **kwargs}
    with pytest.raises(error) as info:
        reproduce(**kwargs)
    assert str(info.value).startswith(message) and "--" not in str(info.value)  # parameters, not flags
    assert list(tmp_path.iterdir()) == []


def test_quick_with_explicit_seeds_uses_them(tmp_path, no_figures):
    document = reproduce(tmp_path / "r", scenarios=["one-peak"], quick=True, seeds=2, progress=False)
    assert document["config"]["seeds"] == 2 != QUICK_SEEDS
    assert {r["seed"] for r in document["runs"]} == {0, 1}


def test_a_repeated_scenario_is_refused(tmp_path):
    with pytest.raises(InvalidValueError, match="scenario 'one-peak' is given more than once"):
        reproduce(tmp_path / "r", scenarios=["one-peak", "one-peak"], quick=True, progress=False)
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------------------------------------ SIGTERM


@pytest.mark.xdist_group("serial")
def test_sigterm_handler_only_during_a_cli_run_and_only_in_the_main_thread(tmp_path, capsys, monkeypatch):
    previous = signal.getsignal(signal.SIGTERM)
    seen = {}

    def stop(staging, *args):
        seen[threading.current_thread().name] = signal.getsignal(signal.SIGTERM)
        raise InvalidValueError("stop here")

    monkeypatch.setattr(rep, "_reproduce_into", stop)
    argv = ["reproduce", "--quick", "--no-progress", "--out", str(tmp_path / "r")]
    assert run_cli(argv, capsys)[0] == 2
    assert seen.pop("MainThread") not in (previous, signal.SIG_DFL, signal.SIG_IGN)
    assert signal.getsignal(signal.SIGTERM) is previous  # restored

    worker = threading.Thread(target=main, args=(argv,), name="worker")
    worker.start()
    worker.join()
    assert seen == {"worker": previous}  # not touched from another thread (it could not be, either)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.xdist_group("serial")
def test_sigterm_in_process_runs_the_cleanup(tmp_path, capsys, monkeypatch):
    previous = signal.getsignal(signal.SIGTERM)

    def terminated(task):
        assert signal.getsignal(signal.SIGTERM) is not previous  # else the kill below would end pytest
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(10)  # the handler raises here
        raise AssertionError("SIGTERM was not turned into an exception")

    monkeypatch.setattr(rep, "run_task", terminated)
    status, out, err = run_cli(
        [
            "reproduce",
            "--quick",
            "--seeds",
            "1",
            "--scenario",
            "one-peak",
            "--no-progress",
            "--out",
            str(tmp_path / "r"),
        ],
        capsys,
    )
    assert status == 128 + signal.SIGTERM
    assert err == "rmdijkstra reproduce: terminated; nothing had finished, and nothing was written\n" and out == ""
    assert list(tmp_path.iterdir()) == []
    assert signal.getsignal(signal.SIGTERM) is previous


SLOW_RUN = """
import sys
import time
from pathlib import Path

import rmdijkstra.reproduce as rep
from rmdijkstra.cli.main import main


def slow(task):
    Path(sys.argv[2]).touch()  # the staging folder exists and the runs have begun
    time.sleep(60)


if __name__ == "__main__":
    out, started, jobs = sys.argv[1:]
    rep.run_task = slow
    sys.exit(main(["reproduce", "--quick", "--scenario", "one-peak", "--seeds", "1", "--no-progress",
                   "--jobs", jobs, "--out", out]))
"""


@pytest.mark.slow
@pytest.mark.xdist_group("serial")
@pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="POSIX signals")
@pytest.mark.parametrize("jobs, group", [(1, False), (2, True)], ids=["jobs=1", "jobs=2, the whole group"])
def test_sigterm_mid_run_leaves_no_staging_folder(tmp_path, jobs, group):
    # An earlier result folder, which must survive; the run is killed while its staging folder exists.
    out = tmp_path / "results"
    out.mkdir()
    (out / MARKER).write_text("")
    (out / "earlier.txt").write_text("keep me")
    script, started = tmp_path / "slow_run.py", tmp_path / "started"
    script.write_text(textwrap.dedent(SLOW_RUN))
    process = subprocess.Popen(
        [sys.executable, str(script), str(out), str(started), str(jobs)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 60
        while not started.exists() and process.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        assert started.exists(), process.communicate(timeout=5)
        assert [p.name for p in tmp_path.glob(".reproduce-*")]  # mid-run: the staging folder is there
        if group:  # as a terminal, timeout(1) or a batch system does: the workers too
            os.killpg(process.pid, signal.SIGTERM)
        else:
            process.send_signal(signal.SIGTERM)
        _stdout, stderr = process.communicate(timeout=30)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
    assert process.returncode == 128 + signal.SIGTERM, stderr
    assert stderr == "rmdijkstra reproduce: terminated; nothing had finished, and nothing was written\n"
    assert list(tmp_path.glob(".reproduce-*")) == [] and list(tmp_path.glob(".results.old-*")) == []
    assert sorted(p.name for p in out.iterdir()) == sorted([MARKER, "earlier.txt"])
