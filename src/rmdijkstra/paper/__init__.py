"""The paper's side of the library: its scenarios (:mod:`.scenarios`) and the reproduction of its Section IV
(:mod:`.reproduce`). The paper uses the library; nothing in the library imports this package back.

Each module is imported by name (``rmdijkstra.paper.reproduce``): importing the package imports neither.
"""
