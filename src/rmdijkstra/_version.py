"""The installed distribution's version, read when ``rmdijkstra.__version__`` is first asked for.

:mod:`importlib.metadata` reads the installed metadata (a few tens of milliseconds): only ``--version`` and
the records that name the version pay for it.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("rmdijkstra")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0+unknown"

__all__ = ["__version__"]
