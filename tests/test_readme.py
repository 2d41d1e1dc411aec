"""The README's Python example runs as written."""

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


@pytest.mark.skipif(not README.exists(), reason="README.md is not beside the tests")
def test_readme_python_example_runs():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    assert blocks, "the README has a python example"
    namespace: dict = {}
    for block in blocks:
        exec(compile(block, str(README), "exec"), namespace)  # the README's own code, not user input
    plt.close("all")
    assert namespace["result"].length > 0
    assert namespace["h"].shape == (300, 2, 2)


def _commands(language: str) -> list[str]:
    """The ``rmdijkstra ...`` lines of the README's code blocks in ``language``, continuations joined."""
    text = README.read_text()
    commands = []
    for block in re.findall(rf"```{language}\n(.*?)```", text, flags=re.S):
        for line in block.replace("\\\n", " ").splitlines():
            line = line.split("  #")[0].strip().removeprefix("$ ")
            if line.startswith("rmdijkstra "):
                commands.append(line)
    return commands


@pytest.mark.skipif(not README.exists(), reason="README.md is not beside the tests")
def test_readme_command_line_examples_run(tmp_path, monkeypatch, capsys):
    import shlex

    from rmdijkstra.cli.main import main

    import shutil

    import matplotlib.cbook as cbook

    monkeypatch.chdir(tmp_path)  # the examples write their figures and results here
    # The DEM example reads matplotlib's topobathy.npz from the folder it runs in, as the README says.
    shutil.copy(cbook.get_sample_data("topobathy.npz", asfileobj=False), tmp_path)
    # The obstacles example reads the checkout's docs/examples/walls.geojson, as the README says.
    shutil.copytree(README.parent / "docs" / "examples", tmp_path / "docs" / "examples")
    commands = _commands("bash")
    assert len(commands) >= 10, commands
    cluster = None
    for command in commands:
        argv = shlex.split(command)[1:]
        if argv[0] == "reproduce" and "--quick" not in argv:
            # The full reproduction takes a minute; the same command on the quick settings and one seed.
            argv += ["--quick", "--seeds", "1", "--no-progress"]
        if "--scheduler" in argv:  # the README's cluster: here, a LocalCluster of two worker processes
            if cluster is None:
                cluster = _local_cluster()
            argv[argv.index("--scheduler") + 1] = cluster.scheduler_address
        try:
            status = main(argv)
        except SystemExit as exit_:  # --version
            status = exit_.code
        out, err = capsys.readouterr()
        assert status == 0, (command, err)
        assert "Traceback" not in err
    if cluster is not None:
        cluster.close()
    assert cluster is not None, "the README shows reproduce --scheduler"


def _local_cluster():
    import logging

    from dask.distributed import LocalCluster

    return LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None, silence_logs=logging.ERROR)


@pytest.mark.skipif(not README.exists(), reason="README.md is not beside the tests")
def test_readme_sample_output_is_what_the_command_prints(capsys):
    from rmdijkstra.cli.main import main

    text = README.read_text()
    block = re.search(r"```text\n\$ (rmdijkstra [^\n]*)\n(.*?)```", text, flags=re.S)
    command, shown = block.group(1), block.group(2)
    assert main(command.split()[1:]) == 0
    printed = capsys.readouterr().out
    # Everything but the time, which is a measurement.
    strip = [line for line in shown.splitlines() if not line.strip().startswith("time")]
    assert strip == [line for line in printed.splitlines() if not line.strip().startswith("time")]
