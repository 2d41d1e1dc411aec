"""The ``rmdijkstra`` command line: one module per subcommand, ``main(argv=None)`` in :mod:`.main`."""

from .main import main

__all__ = ["main"]
