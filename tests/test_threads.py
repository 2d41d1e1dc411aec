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

# The watch runs the rmdijkstra this session imported (PYTHONPATH may point at another checkout).
SRC = Path(rmdijkstra.__file__).resolve().parents[1]

# Run in a fresh interpreter with OpenBLAS's default threads; prints one JSON line.
_WATCH = textwrap.dedent(
    r"""
    import json, os, sys, threading, time
    import numpy as np
    import scipy.linalg  # both OpenBLAS libraries (numpy's, scipy's) load and start their workers now
    from threadpoolctl import threadpool_info, threadpool_limits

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

    def settled():
        # Two reads 0.3 s apart that agree: the workers sleep (after a job they spin a while first).
        previous = counters()
        for _ in range(200):
            time.sleep(0.3)
            current = counters()
            if current == previous:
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

    def newton_step():
        curve, _, _ = minimise_energy(as_surface("sin(x)*cos(y)"), long_curve, bounds, max_steps=1)
        return float(np.abs(curve.nodes).sum())

    cases = {
        "3 sin(3x)": lambda: rmdijkstra.plan("3*sin(3*x)", (1, 1), (9, 9), bounds=bounds, method="geodesic"),
        "three-peaks": lambda: rmdijkstra.scenario("three-peaks").plan("geodesic"),
        "wave": lambda: rmdijkstra.plan("2*sin(x)*cos(y)", (1, 1), (9, 9), bounds=bounds, method="geodesic"),
        "tanh cliff": lambda: rmdijkstra.plan("3*tanh(4*(x-5))", (1, 2), (9, 8), bounds=bounds, method="geodesic"),
        "user class": lambda: rmdijkstra.plan(Ripples(), (1, 1), (9, 9), bounds=bounds, method="geodesic"),
        "raster": lambda: rmdijkstra.plan(dem, (100, 150), (1900, 1800), method="geodesic"),
        "obstacle": lambda: rmdijkstra.plan("2*sin(x)*cos(y)", (1, 1), (9, 9), bounds=bounds, method="geodesic",
                                            obstacles=[shapely.box(4, 4, 6, 6)]),
        "Newton step, 1500 elements": newton_step,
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

CASES = ["3 sin(3x)", "three-peaks", "wave", "tanh cliff", "user class", "raster", "obstacle",
         "Newton step, 1500 elements", "thin_matmul, 100000 x 19 by 19 x 19"]


@pytest.fixture(scope="module")
def watched():
    """The watch's findings, from a fresh interpreter with numpy's default threads; skips where none can be watched."""
    if not Path("/proc/self/task").is_dir() or (os.cpu_count() or 1) < 2:
        pytest.skip("needs Linux's /proc and two cores: OpenBLAS starts no worker thread on one")
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS",
                                                               "MKL_NUM_THREADS", "PYTHONPATH")}
    env["PYTHONPATH"] = str(SRC)
    env["MPLBACKEND"] = "Agg"
    done = subprocess.run([sys.executable, "-c", _WATCH], env=env, capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr[-3000:]
    found = json.loads(done.stdout.strip().splitlines()[-1])
    if found["threads"] < 2 or found["workers"] < 1:
        pytest.skip(f"BLAS runs {found['threads']} thread(s) here, with {found['workers']} workers: nothing to watch")
    assert found["control"] > 0, "a 36-million multiply-add product woke no worker: the watch cannot see threads"
    return found


@pytest.mark.parametrize("case", CASES)
def test_the_default_threads_wake_no_blas_worker(watched, case):
    """No BLAS call of the case is handed to a worker thread (on 8f0cdab the banded Cholesky's were)."""
    assert watched["cases"][case]["woke"] == 0


@pytest.mark.parametrize("case", CASES)
def test_the_default_threads_give_the_one_thread_result_float_for_float(watched, case):
    found = watched["cases"][case]
    assert found["same"], found
    assert np.isfinite(found["length"])


def test_the_watched_lengths_are_the_known_ones(watched):
    """The subprocess planned what this tree plans: the issue's case and the README's three-peaks length."""
    assert watched["cases"]["three-peaks"]["length"] == pytest.approx(15.3431706200, rel=1e-10)
    assert watched["cases"]["3 sin(3x)"]["length"] == pytest.approx(47.4104736513598, rel=1e-12)


# ---------------------------------------------------------------- the condensed solve itself


def _assembled(blocks: np.ndarray, held: np.ndarray) -> np.ndarray:
    """The dense matrix of a chain of local blocks, by hand: overlapping end nodes summed, held rows the identity."""
    K, m, _ = blocks.shape
    p = m // 2 - 1
    n = 2 * (K * p + 1)
    matrix = np.zeros((n, n))
    for k in range(K):  # a loop over elements, in the reference only
        matrix[2 * p * k:2 * p * k + m, 2 * p * k:2 * p * k + m] += blocks[k]
    matrix[held] = 0.0
    matrix[:, held] = 0.0
    matrix[held, held] = 1.0
    return matrix


@st.composite
def chains(draw):
    K = draw(st.integers(1, 6))
    p = draw(st.integers(1, 7))
    m, n = 2 * (p + 1), 2 * (K * p + 1)
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    factors = rng.standard_normal((K, m, m))
    blocks = factors @ np.swapaxes(factors, 1, 2) / m  # each positive semidefinite
    blocks += draw(st.sampled_from([0.0, -0.3, -3.0])) * np.eye(m)  # or not
    held = rng.random(n) < draw(st.sampled_from([0.0, 0.2, 0.6]))
    return blocks, held, rng.standard_normal((n, draw(st.integers(1, 3))))


@given(chains(), st.sampled_from([0.0, 1e-3, 0.5]))
def test_the_condensed_solve_is_the_dense_one(chain, shift):
    """Static condensation solves the assembled matrix (plus the shift), or says it is not definite exactly
    when its smallest eigenvalue is negative (clear of rounding)."""
    from rmdijkstra.geodesic.elements import ElementSystem

    blocks, held, rhs = chain
    system = ElementSystem(blocks, held)
    matrix = _assembled(blocks, held) + shift * np.eye(len(held))
    np.testing.assert_array_equal(system.dense(), _assembled(blocks, held))
    assert system.diagonal_scale() == (float(np.abs(np.diag(_assembled(blocks, held))).max()) or 1.0)
    smallest = np.linalg.eigvalsh(matrix).min()
    step = system.solve(rhs, shift)
    scale = np.abs(matrix).max()
    if smallest > 1e-6 * scale:
        assert step is not None
        reference = np.linalg.solve(matrix, rhs)
        bound = 1e-13 * np.linalg.cond(matrix) * np.abs(reference).max()
        np.testing.assert_allclose(step, reference, rtol=0, atol=bound)
        single = system.solve(rhs[:, 0], shift)
        assert single.shape == (len(held),)
        np.testing.assert_allclose(single, step[:, 0], rtol=0, atol=bound)  # one column: LAPACK's order differs
    elif smallest < -1e-6 * scale:
        assert step is None


def test_a_chain_of_degree_one_has_no_interior():
    """Degree 1: every unknown is on a break; the Schur complement is the whole matrix."""
    from rmdijkstra.geodesic.elements import ElementSystem

    blocks = np.array([np.diag([2.0, 3.0, 4.0, 5.0]), np.diag([1.0, 1.0, 2.0, 8.0])])
    system = ElementSystem(blocks, np.zeros(6, bool))
    np.testing.assert_allclose(system.solve(np.ones(6)), 1 / np.array([2.0, 3.0, 5.0, 6.0, 2.0, 8.0]), rtol=1e-15)


def test_an_indefinite_interior_is_found_whatever_the_ends():
    """An interior unknown with a negative diagonal (-1) makes the matrix indefinite: no step, and a shift
    past it (1.5, the scale 2 times 0.75) makes it definite again: the step is 1 / (d + shift)."""
    from rmdijkstra.geodesic.elements import ElementSystem

    diagonal = np.array([2.0, 2.0, -1.0, 2.0, 2.0, 2.0])
    system = ElementSystem(np.diag(diagonal)[None], np.zeros(6, bool))
    assert system.solve(np.ones(6)) is None
    assert system.diagonal_scale() == 2.0
    np.testing.assert_allclose(system.solve(np.ones(6), 1.5), 1 / (diagonal + 1.5), rtol=1e-15)


def test_held_unknowns_step_by_their_right_hand_side():
    """A held unknown's row and column are the identity's, in every element that shares it."""
    from rmdijkstra.geodesic.elements import ElementSystem

    rng = np.random.default_rng(3)
    factors = rng.standard_normal((3, 6, 6))
    blocks = factors @ np.swapaxes(factors, 1, 2) + np.eye(6)
    held = np.zeros(14, bool)
    held[[0, 1, 4, 7, 12, 13]] = True  # the ends, a break's x (4) and an interior y (7)
    rhs = rng.standard_normal(14)
    step = ElementSystem(blocks, held).solve(rhs)
    np.testing.assert_array_equal(step[held], rhs[held])
    np.testing.assert_allclose(step, np.linalg.solve(_assembled(blocks, held), rhs), rtol=1e-12, atol=1e-12)


# ---------------------------------------------------------------- thin products


@given(st.integers(1, 40_000), st.integers(1, 30), st.integers(0, 30), st.integers(0, 2**32 - 1))
def test_thin_products_are_numpys_float_for_float(m, k, n, seed):
    """In chunks or not, every row of ``thin_matmul(a, b)`` is that of ``a @ b`` (n = 0: b a vector)."""
    from rmdijkstra.geodesic.products import thin_matmul

    rng = np.random.default_rng(seed)
    a = rng.standard_normal((m, k))
    b = rng.standard_normal((k, n) if n else k)
    np.testing.assert_array_equal(thin_matmul(a, b), a @ b)
