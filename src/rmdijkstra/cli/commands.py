"""The commands, as ``rmdijkstra --help`` lists them, and the options whose value may start with '-'.

Light on purpose: the entry point reads this to list the commands and to prepare the command line, and
imports only the module of the command it runs (which imports the library it needs), so that
``rmdijkstra --help`` imports neither numpy nor the library's algorithms.
"""

from __future__ import annotations

__all__ = ["HELP", "PROBLEM_VALUE_OPTIONS", "REPRODUCE_VALUE_OPTIONS", "VALUE_OPTIONS"]

#: Each command's line in ``rmdijkstra --help``, in the order they are listed.
HELP = {
    "plan": "plan a shortest path on a surface (to one goal or several)",
    "field": "the distance field from one source or several: contours and/or JSON",
    "reproduce": "rerun the paper's experiments: tables and figures",
}

#: ``plan``'s and ``field``'s options whose value may start with '-' (a negative number or expression).
PROBLEM_VALUE_OPTIONS = {
    "--surface",
    "--bounds",
    "--start",
    "--goal",
    "--samples",
    "--seed",
    "--quadrature",
    "--k",
    "--radius",
    "--stencil",
    "--resolution",
    "--cell-step",
    "--rtol",
    "--memory-budget",
    "--plot",
    "--source",
    "--target",
    "--goals",
    "--mask-below",
    "--dem",
    "--geojson",
    "--gpx",
    "--profile",
    "--obstacles",
    "--max-slope",
    "--max-uphill",
    "--max-downhill",
}
#: ``reproduce``'s.
REPRODUCE_VALUE_OPTIONS = {"--seeds", "--jobs", "--scheduler", "--quadrature"}
#: Each command's options whose value may start with '-'.
VALUE_OPTIONS = {"plan": PROBLEM_VALUE_OPTIONS, "field": PROBLEM_VALUE_OPTIONS, "reproduce": REPRODUCE_VALUE_OPTIONS}
