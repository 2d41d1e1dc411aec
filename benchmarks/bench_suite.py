"""The test suite's wall time, side by side with the commit issue 26 measured (8f0cdab), in one run.

Issue 26 set its targets (the whole suite under 120 s on two cores, ``-m "not slow"`` under 60 s) against
"today the 1281 tests take about 260 s", measured at 8f0cdab with that commit's own command, ``pytest``
(serial: pytest-xdist came with issue 26). The machine we share runs at different speeds on different
days, so a suite time alone is not comparable across sessions: this script runs the old suite and the new
one, one after the other on a quiet machine, and prints each wall time with what it would be on the day
the issue measured 260 s (scaled by 260 / the old suite's time today).

    python benchmarks/bench_suite.py                   # old suite, then ours (whole, and not slow)
    python benchmarks/bench_suite.py --skip-old        # ours only, absolute times
    python benchmarks/bench_suite.py --repeat 2        # two interleaved rounds: the median and the best of each

The old commit is checked out in a temporary worktree and run with this checkout's virtual environment
(its PYTHONPATH pointing at the worktree's ``src``; this checkout is the one the environment installed).
Every suite runs as CI and a user run it, with bytecode written: PYTHONDONTWRITEBYTECODE, where it is set,
is left out of their environment (it makes every worker and every subprocess compile the package again: 5 s
of each collection), and both trees are compiled once before the first run, as ``pip install .`` and a
first collection leave them. The host's speed is timed beside every run (a Python loop, on one core and on two:
:func:`host_speed`), and a third table gives each run at the fastest speed seen. Not part of the tests; takes
about 10 minutes.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: The commit issue 26 measured, and its suite's time then (seconds, on two cores).
ISSUE_COMMIT, ISSUE_SECONDS = "8f0cdab", 260.0
#: How the suite is run: the old commit's own command, and ours (the README's, with two workers).
OLD_COMMAND = ["pytest", "-q", "-p", "no:cacheprovider"]
NEW_RUNS = {
    "whole suite": ["pytest", "-q", "-p", "no:cacheprovider", "-n", "2"],
    '-m "not slow"': ["pytest", "-q", "-p", "no:cacheprovider", "-n", "2", "-m", "not slow"],
}
TARGETS = {"whole suite": 120.0, '-m "not slow"': 60.0}


#: The host's speed, measured beside every suite run: this many additions in a Python loop, on one core alone and
#: on two at once (on the shared machine the same loop took 1.4 s and 2.4 s an hour apart, and the two cores'
#: throughput moved apart from one core's, which scaling by the serial old suite cannot cancel).
SPIN_ADDITIONS = 10_000_000


def _spin(_: object = None) -> float:
    """Seconds of :data:`SPIN_ADDITIONS` additions in a Python loop."""
    began, total = time.perf_counter(), 0
    for i in range(SPIN_ADDITIONS):
        total += i
    return time.perf_counter() - began


def host_speed() -> tuple[float, float]:
    """The spin loop's seconds alone, and the slower of two copies run at once in two processes."""
    alone = _spin()
    with multiprocessing.Pool(2) as pool:
        both = max(pool.map(_spin, range(2)))
    return alone, both


def suite_environment(cwd: Path, is_old: bool) -> dict[str, str]:
    """The environment a suite runs in: bytecode written, the old tree's ``src`` first on the path."""
    env = {key: value for key, value in os.environ.items() if key not in ("PYTHONDONTWRITEBYTECODE", "PYTHONPATH")}
    env["MPLBACKEND"] = "Agg"
    if is_old:
        env["PYTHONPATH"] = str(cwd / "src")
    return env


def run_suite(command: list[str], cwd: Path, is_old: bool) -> tuple[float, str]:
    """Wall seconds of one pytest run in ``cwd``, and its summary line."""
    env = suite_environment(cwd, is_old)
    began = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", *command], cwd=cwd, env=env, capture_output=True, text=True, check=False
    )
    seconds = time.perf_counter() - began
    lines = [line for line in done.stdout.splitlines() if re.search(r"\d+ (passed|failed)", line)]
    return seconds, lines[-1] if lines else f"exit {done.returncode}: {done.stdout[-300:]}{done.stderr[-300:]}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--old", default=ISSUE_COMMIT, help=f"the baseline commit (default {ISSUE_COMMIT})")
    parser.add_argument("--skip-old", action="store_true", help="time only this checkout's suite")
    parser.add_argument(
        "--repeat", type=int, default=1, help="rounds of old, whole, not slow, interleaved; the median of each"
    )
    args = parser.parse_args()

    runs = [] if args.skip_old else [(f"{args.old} (serial, its own command)", OLD_COMMAND, True)]
    runs += [(f"this checkout, {name}", command, False) for name, command in NEW_RUNS.items()]
    timed: dict[str, list[tuple[float, str]]] = {name: [] for name, _, _ in runs}
    spins: dict[str, list[float]] = {name: [] for name, _, _ in runs}
    with tempfile.TemporaryDirectory() as folder:
        old = Path(folder) / "old"
        if not args.skip_old:
            subprocess.run(["git", "worktree", "add", "-q", "--detach", str(old), args.old], cwd=ROOT, check=True)
        try:
            for tree in [ROOT] if args.skip_old else [old, ROOT]:
                subprocess.run(
                    [sys.executable, "-m", "compileall", "-q", "src", "tests"],
                    cwd=tree,
                    check=False,
                    capture_output=True,
                    env=suite_environment(tree, tree != ROOT),
                )
            # Interleaved, so that a machine slowing down or speeding up meets every suite alike; the host's speed
            # measured before and after each run (one core for the serial old suite, two for ours).
            for _ in range(args.repeat):
                for name, command, is_old in runs:
                    before = host_speed()
                    timed[name].append(run_suite(command, old if is_old else ROOT, is_old))
                    after = host_speed()
                    spins[name].append(0.5 * (before[0 if is_old else 1] + after[0 if is_old else 1]))
        finally:
            if not args.skip_old:
                subprocess.run(["git", "worktree", "remove", "--force", str(old)], cwd=ROOT, check=True)

    # The median, and the best of the rounds: the machine's load from other jobs only ever adds time, so the best
    # is the least disturbed (on the shared machine the same suite took 71 s and 98 s an hour apart).
    for statistic, pick in (("median", statistics.median), ("best", min)):
        picked = {name: pick(seconds for seconds, _ in results) for name, results in timed.items()}
        scale = None if args.skip_old else ISSUE_SECONDS / picked[runs[0][0]]
        print(f"\n{'suite (' + statistic + ')':<40} {'wall s':>8} {'at 260 s':>9} {'target':>7}  runs (s); last result")
        for name, results in timed.items():
            scaled = f"{picked[name] * scale:9.1f}" if scale else f"{'-':>9}"
            target = next((f"{t:7.0f}" for key, t in TARGETS.items() if name.endswith(key)), f"{'':>7}")
            each = ", ".join(f"{seconds:.0f}" for seconds, _ in results)
            print(f"{name:<40} {picked[name]:8.1f} {scaled} {target}  {each}; {results[-1][1]}")
        if scale:
            print(
                f"'at 260 s': the {statistic} wall time scaled by {ISSUE_SECONDS:.0f} / {picked[runs[0][0]]:.1f} "
                "(the old suite's today)."
            )
    # Each run at the host's fastest speed seen: its wall time times the fastest spin of its kind (one core or two)
    # over its own spin. A model (a suite is not a spin loop), but one that load on either core moves alike.
    fastest = {
        kind: min(spin for (name, _, is_old) in runs if is_old == kind for spin in spins[name])
        for kind in (True, False)
    }
    steady = {
        name: min(seconds * fastest[is_old] / spin for (seconds, _), spin in zip(timed[name], spins[name]))
        for name, _, is_old in runs
    }
    scale = None if args.skip_old else ISSUE_SECONDS / steady[runs[0][0]]
    print(
        f"\n{'suite (best, at the fastest spin seen)':<40} {'wall s':>8} {'at 260 s':>9} {'target':>7}  spin s each run"
    )
    for name, _, _ in runs:
        scaled = f"{steady[name] * scale:9.1f}" if scale else f"{'-':>9}"
        target = next((f"{t:7.0f}" for key, t in TARGETS.items() if name.endswith(key)), f"{'':>7}")
        print(f"{name:<40} {steady[name]:8.1f} {scaled} {target}  {', '.join(f'{spin:.2f}' for spin in spins[name])}")


if __name__ == "__main__":
    main()
