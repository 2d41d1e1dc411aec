"""The neighbours' probing on a real DEM: what it costs per route, and what it finds, with it and without.

Random routes on matplotlib's jacksboro DEM (a projected GeoTIFF, as ``real_terrain.py`` writes it), each
planned with ``method="geodesic"`` through one Planner, with the probing (this checkout) and without it
(``NEIGHBOUR_OFFSETS`` emptied: nothing is shifted, every other step the same), side by side in one run,
quiet and with ``--busy`` (one spinning process per core beside it). CPU seconds per route, the length
each finds, and whether each claims converged.

    python benchmarks/bench_neighbours.py [--routes 12] [--busy]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np  # first: numpy's BLAS starts with its default threads

import rmdijkstra
from rmdijkstra.geodesic import neighbours

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_cli import write_dem
from bench_threads import by_phase

# Routes at least this fraction of the DEM's diagonal long: short ones have little room for neighbours.
_SHORTEST = 0.25
SEED = 27


def routes(dem, count: int, seed: int = SEED) -> list[tuple[np.ndarray, np.ndarray]]:
    """``count`` random (start, goal) pairs inside the DEM's cells, each at least :data:`_SHORTEST` of its
    diagonal apart."""
    rng = np.random.default_rng(seed)
    low = np.array([dem.x.min(), dem.y.min()])
    high = np.array([dem.x.max(), dem.y.max()])
    margin = 0.02 * (high - low)
    found = []
    while len(found) < count:
        start, goal = rng.uniform(low + margin, high - margin, (2, 2))
        if np.hypot(*(goal - start)) >= _SHORTEST * np.hypot(*(high - low)):
            found.append((start, goal))
    return found


def plan_all(planner, pairs, probing: bool) -> list[dict]:
    """Each route planned (CPU seconds, length, converged, neighbours' account), with or without probing."""
    offsets = neighbours.NEIGHBOUR_OFFSETS
    if not probing:
        neighbours.NEIGHBOUR_OFFSETS = ()
    rows = []
    try:
        for start, goal in pairs:
            began = time.process_time()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # unconverged routes say so in their diagnostics
                found = planner.query(start, goal)
            rows.append(
                {
                    "cpu": time.process_time() - began,
                    "length": found.length,
                    "converged": bool(found.diagnostics["converged"]),
                    "neighbours": found.diagnostics["neighbours"],
                }
            )
    finally:
        neighbours.NEIGHBOUR_OFFSETS = offsets
    return rows


def measure(dem, pairs):
    planner = rmdijkstra.Planner(dem, method="geodesic")
    # Every route once first: a route builds the finer lattices it needs once per planner, outside the timings.
    plan_all(planner, pairs, probing=False)
    return plan_all(planner, pairs, probing=False), plan_all(planner, pairs, probing=True)


def _probes(account) -> str:
    """The neighbours' account in a few words: probes screened, rounds, shorter ones found."""
    if account is None:
        return "none (not probed)"
    return f"{account['probes']} in {account['rounds']} rounds, {account['shorter']} shorter"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--routes", type=int, default=12, help="random routes (12)")
    parser.add_argument("--busy", action="store_true", help="again beside one busy process per core")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        dem = rmdijkstra.read_dem(write_dem(Path(folder))[0])
    pairs = routes(dem, args.routes)
    print(f"jacksboro {len(dem.x)} x {len(dem.y)} cells, {len(pairs)} routes, seed {SEED}")
    print("| phase | route | CPU s without → with | length without → with (m) | shorter by | converged | probes |")
    print("|---|---|---|---|---|---|---|")
    for phase, (without, with_) in by_phase(args.busy, lambda: measure(dem, pairs)):
        for index, (old, new) in enumerate(zip(without, with_, strict=True)):
            print(
                f"| {phase} | {index} | {old['cpu']:.2f} → {new['cpu']:.2f} | {old['length']:.4f} → "
                f"{new['length']:.4f} | {old['length'] - new['length']:.4f} | "
                f"{old['converged']} → {new['converged']} | {_probes(new['neighbours'])} |"
            )
        ratio = statistics.median(n["cpu"] / o["cpu"] for o, n in zip(without, with_, strict=True))
        shorter = sum(n["length"] < o["length"] * (1 - 1e-9) for o, n in zip(without, with_, strict=True))
        longer = sum(n["length"] > o["length"] * (1 + 1e-9) for o, n in zip(without, with_, strict=True))
        total = sum(o["cpu"] for o in without), sum(n["cpu"] for n in with_)
        print(
            f"| {phase} | all | {total[0]:.1f} → {total[1]:.1f} (median ratio {ratio:.2f}) | shorter on {shorter}, "
            f"longer on {longer} | | | |"
        )


if __name__ == "__main__":
    main()
