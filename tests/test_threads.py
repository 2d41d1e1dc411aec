"""The geodesic with numpy's default BLAS threads: no call is handed to OpenBLAS's threads, and the results
are the one-thread results float for float (issue 25: the default threads made it 5 to 40 times slower).

No timing is asserted. A threaded BLAS call is one that wakes an OpenBLAS worker thread, so a fresh
Python process (the test session runs BLAS on one thread, see conftest.py) reads its workers' CPU time and
context switches from /proc before and after each case, once they sleep: a case that threads nothing
leaves them as they were. A large matrix product, run last, must wake them: the watch can fail.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import rmdijkstra

# A process watched for its BLAS threads' CPU time: one at a time with the other "serial" tests under xdist.
pytestmark = pytest.mark.xdist_group("serial")

# The watch runs the rmdijkstra this session imported (PYTHONPATH may point at another checkout).
SRC = Path(rmdijkstra.__file__).resolve().parents[1]

# Run in a fresh interpreter with OpenBLAS's default threads; prints one JSON line.
_WATCH = textwrap.dedent(
    r"""
    import json, os, sys, threading, time
    import numpy as np
    import scipy.linalg  # both OpenBLAS libraries (numpy's, scipy's) load and start their workers now
    from threadpoolctl import threadpool_info, threadpool_limits

    SETTLE = 0.05
    MAIN = threading.get_native_id()
    WORKERS = [tid for tid in os.listdir("/proc/self/task") if int(tid) != MAIN]

    def counters():
        out = {}
        for tid in WORKERS:
            with open(f"/proc/self/task/{tid}/schedstat") as f:
                run = int(f.read().split()[0])
            with open(f"/proc/self/task/{tid}/status") as f:
                switches = sum(int(line.split()[1]) for line in f if "ctxt_switches" in line)
            out[tid] = (run, switches)
        return out

    def asleep():
        # Every worker blocked in the kernel (state S): after a job OpenBLAS's workers spin a while (running,
        # state R) before they wait on their condition variable.
        states = []
        for tid in WORKERS:
            with open(f"/proc/self/task/{tid}/stat") as f:
                states.append(f.read().rsplit(")", 1)[1].split()[0])
        return all(state == "S" for state in states)

    def settled():
        # Every worker asleep, and two reads SETTLE s apart that agree: the workers neither ran nor switched
        # between them. (A short wait only risks calling a worker still spinning "woken" by the next case, a
        # false alarm; it cannot hide a wake-up: the counters of a worker that ran differ in any case.)
        previous = counters()
        for _ in range(2000):
            time.sleep(SETTLE)
            current = counters()
            if current == previous and asleep():
                return current
            previous = current
        raise SystemExit("OpenBLAS's workers never settled")

    import rmdijkstra
    import shapely
    from rmdijkstra.geodesic.energy import minimise_energy
    from rmdijkstra.geodesic.refine import first_curve
    try:
        from rmdijkstra.geodesic.products import thin_matmul
    except ImportError:  # a checkout before it (8f0cdab): its products were plain matmul
        thin_matmul = np.matmul
    from rmdijkstra.surfaces.protocol import as_surface

    class Ripples:
        def height(self, x, y):
            return 2.0 * np.sin(x) * np.cos(0.7 * y)

        def gradient(self, x, y):
            return 2.0 * np.cos(x) * np.cos(0.7 * y), -1.4 * np.sin(x) * np.sin(0.7 * y)

    grid = np.linspace(0.0, 2000.0, 81)
    X, Y = np.meshgrid(grid, grid)
    dem = rmdijkstra.RasterSurface(60 * np.sin(X / 300) * np.cos(Y / 410) + 0.02 * X, x=grid, y=grid)
    bounds = (0, 10, 0, 10)
    long_x = np.linspace(0.0, 10.0, 3001)
    long_curve = first_curve(np.column_stack([long_x, 5 + np.sin(long_x)]), degree=18)  # 1500 elements
    rows = np.random.default_rng(0).standard_normal((100_000, 19))
    small = np.random.default_rng(1).standard_normal((19, 19))

    def newton_step(curve=long_curve):
        curve, _, _ = minimise_energy(as_surface("sin(x)*cos(y)"), curve, bounds, max_steps=1)
        return float(np.abs(curve.nodes).sum())

    high_x = np.linspace(0.0, 10.0, 101)
    high_curve = first_curve(np.column_stack([high_x, 5 + np.sin(high_x)]), degree=28)  # the comparison degree of 18

    cases = {
        "3 sin(3x)": lambda: rmdijkstra.plan("3*sin(3*x)", (1, 1), (9, 9), bounds=bounds, method="geodesic"),
        "three-peaks": lambda: rmdijkstra.scenario("three-peaks").plan("geodesic"),
        "wave": lambda: rmdijkstra.plan("2*sin(x)*cos(y)", (1, 1), (9, 9), bounds=bounds, method="geodesic"),
        "tanh cliff": lambda: rmdijkstra.plan("3*tanh(4*(x-5))", (1, 2), (9, 8), bounds=bounds, method="geodesic"),
        "user class": lambda: rmdijkstra.plan(Ripples(), (1, 1), (9, 9), bounds=bounds, method="geodesic"),
        "raster": lambda: rmdijkstra.plan(dem, (100, 150), (1900, 1800), method="geodesic"),
        "obstacle": lambda: rmdijkstra.plan("2*sin(x)*cos(y)", (1, 1), (9, 9), bounds=bounds, method="geodesic",
                                            obstacles=[shapely.box(4, 4, 6, 6)]),
        "slope limit (switchbacks)": lambda: rmdijkstra.plan("0.5773502691896257 * x", (0, 0), (10, 0),
                                                             bounds=(0, 10, -5, 5), method="geodesic", max_slope=20),
        "a planner's geodesic query": lambda: rmdijkstra.scenario("one-peak").planner(method="geodesic").query(
            (0, 0), (10, 10)),
        "Newton step, 1500 elements": newton_step,
        "Newton step, degree 28": lambda: newton_step(high_curve),
        "thin_matmul, 100000 x 19 by 19 x 19": lambda: float(thin_matmul(rows, small).sum()),
    }
    out = {"threads": max(i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"),
           "workers": len(WORKERS), "cases": {}}
    for name, fn in cases.items():
        before = settled()
        result = fn()
        after = settled()
        woke = sum(after[t][1] - before[t][1] for t in before) + sum(after[t][0] != before[t][0] for t in before)
        with threadpool_limits(limits=1, user_api="blas"):
            alone = fn()
        if isinstance(result, float):
            same = result == alone
        else:
            same = (result.length == alone.length and np.array_equal(result.vertices, alone.vertices)
                    and result.diagnostics.get("newton_steps") == alone.diagnostics.get("newton_steps"))
        out["cases"][name] = {"woke": woke, "same": bool(same),
                              "length": result if isinstance(result, float) else result.length}
    before = settled()
    rows @ small  # one product of 36 million multiply-adds: OpenBLAS threads it
    after = settled()
    out["control"] = sum(after[t][1] - before[t][1] for t in before) + sum(after[t][0] != before[t][0] for t in before)
    print(json.dumps(out))
    """
)

CASES = [
    "3 sin(3x)",
    "three-peaks",
    "wave",
    "tanh cliff",
    "user class",
    "raster",
    "obstacle",
    "slope limit (switchbacks)",
    "a planner's geodesic query",
    "Newton step, 1500 elements",
    "Newton step, degree 28",
    "thin_matmul, 100000 x 19 by 19 x 19",
]


@pytest.fixture(scope="module")
def watched():
    """The watch's findings, from a fresh interpreter with numpy's default threads; skips where none can be watched."""
    if not Path("/proc/self/task").is_dir() or (os.cpu_count() or 1) < 2:
        pytest.skip("needs Linux's /proc and two cores: OpenBLAS starts no worker thread on one")
    env = {
        k: v
        for k, v in os.environ.items()
        if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "PYTHONPATH")
    }
    env["PYTHONPATH"] = str(SRC)
    env["MPLBACKEND"] = "Agg"
    done = subprocess.run([sys.executable, "-c", _WATCH], env=env, capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr[-3000:]
    found = json.loads(done.stdout.strip().splitlines()[-1])
    if found["threads"] < 2 or found["workers"] < 1:
        pytest.skip(f"BLAS runs {found['threads']} thread(s) here, with {found['workers']} workers: nothing to watch")
    assert found["control"] > 0, "a 36-million multiply-add product woke no worker: the watch cannot see threads"
    return found


@pytest.mark.slow
@pytest.mark.parametrize("case", CASES)
def test_the_default_threads_wake_no_blas_worker(watched, case):
    """No BLAS call of the case is handed to a worker thread (on 8f0cdab the banded Cholesky's were)."""
    assert watched["cases"][case]["woke"] == 0


@pytest.mark.slow
@pytest.mark.parametrize("case", CASES)
def test_the_default_threads_give_the_one_thread_result_float_for_float(watched, case):
    found = watched["cases"][case]
    assert found["same"], found
    assert np.isfinite(found["length"])


@pytest.mark.slow
def test_the_watched_lengths_are_the_known_ones(watched):
    """The subprocess planned what this tree plans: the issue's case and the README's three-peaks length."""
    assert watched["cases"]["three-peaks"]["length"] == pytest.approx(15.3431706200, rel=1e-10)
    assert watched["cases"]["3 sin(3x)"]["length"] == pytest.approx(47.4104736513598, rel=1e-12)


# ---------------------------------------------------------------- the banded solve itself


def _lower_band(matrix: np.ndarray, u: int) -> np.ndarray:
    """(u + 1, n) lower banded storage of a symmetric matrix: ``band[r, c] = matrix[c + r, c]``."""
    n = len(matrix)
    band = np.zeros((u + 1, n))
    for r in range(u + 1):  # a loop over the band's rows, in the reference only
        band[r, : n - r] = np.diagonal(matrix, -r)
    return band


@st.composite
def banded_matrices(draw):
    n = draw(st.integers(2, 60))
    u = draw(st.integers(0, min(n - 1, 40)))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    factor = np.tril(rng.standard_normal((n, n))) * (np.abs(np.subtract.outer(np.arange(n), np.arange(n))) <= u)
    matrix = factor @ factor.T  # L L^T of a lower L of bandwidth u: banded with half-bandwidth u, semidefinite
    matrix += draw(st.sampled_from([0.0, 0.5, -0.5, -5.0])) * np.eye(n)
    return matrix, u, rng.standard_normal((n, draw(st.integers(1, 3))))


@given(banded_matrices())
def test_the_banded_step_is_the_dense_solve(case):
    """The Newton step's banded Cholesky (lower storage) solves the matrix, or returns None exactly when its
    smallest eigenvalue is negative (clear of rounding)."""
    from rmdijkstra.geodesic.energy import _cholesky_step

    matrix, u, rhs = case
    smallest = np.linalg.eigvalsh(matrix).min()
    scale = np.abs(matrix).max()
    step = _cholesky_step(_lower_band(matrix, u), rhs)
    if smallest > 1e-6 * scale:
        reference = np.linalg.solve(matrix, rhs)
        bound = 1e-13 * np.linalg.cond(matrix) * np.abs(reference).max()
        np.testing.assert_allclose(step, reference, rtol=0, atol=bound)
    elif smallest < -1e-6 * scale:
        assert step is None


def test_the_newton_step_reads_the_lower_band():
    """A 3 x 3 tridiagonal matrix, hand-solved: [[2, 1, 0], [1, 2, 1], [0, 1, 2]] x = (1, 1, 1) gives
    x = (1/2, 0, 1/2); its lower band is [[2, 2, 2], [1, 1, 0]] (the last entry unused)."""
    from rmdijkstra.geodesic.energy import _cholesky_step

    band = np.array([[2.0, 2.0, 2.0], [1.0, 1.0, 0.0]])
    np.testing.assert_allclose(_cholesky_step(band, np.ones(3)), [0.5, 0.0, 0.5], rtol=0, atol=1e-15)
    assert _cholesky_step(np.array([[1.0, 1.0, 1.0], [2.0, 2.0, 0.0]]), np.ones(3)) is None  # eigenvalues < 0


# ---------------------------------------------------------------- thin products


@given(st.integers(1, 40_000), st.integers(1, 30), st.integers(0, 30), st.integers(0, 2**32 - 1))
def test_thin_products_are_numpys_float_for_float(m, k, n, seed):
    """In chunks or not, every row of ``thin_matmul(a, b)`` is that of ``a @ b`` (n = 0: b a vector)."""
    from rmdijkstra.geodesic.products import thin_matmul

    rng = np.random.default_rng(seed)
    a = rng.standard_normal((m, k))
    b = rng.standard_normal((k, n) if n else k)
    np.testing.assert_array_equal(thin_matmul(a, b), a @ b)
