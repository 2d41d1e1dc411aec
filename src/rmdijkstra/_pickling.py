"""What pickles: plain :mod:`pickle` where it can, cloudpickle while a batch ships objects to its workers.

A surface or an obstacle rule defined by a lambda does not pickle. A result drops such a field from its
pickled state (:func:`picklable` says which), except inside :func:`cloudpickled`, which pickles it whole.
Infrastructure below every domain object: :mod:`rmdijkstra.batch` and the results both use it.
"""

from __future__ import annotations

import contextvars
import pickle
from typing import Any

__all__ = ["cloudpickled", "picklable"]

# Set while a batch ships objects to its workers with cloudpickle (:func:`cloudpickled`), which pickles what
# pickle cannot: a surface or an obstacle rule defined by a lambda.
_CLOUDPICKLING = contextvars.ContextVar("rmdijkstra_cloudpickling", default=False)


def picklable(value: Any) -> bool:
    """Whether ``value`` pickles: by :mod:`pickle`, or by cloudpickle inside :func:`cloudpickled`."""
    try:
        pickle.dumps(value)
    except Exception:  # noqa: BLE001 - whatever a user's object raises, it does not pickle
        if not _CLOUDPICKLING.get():
            return False
        import cloudpickle  # optional (the dask extra brings it); only reached inside cloudpickled()

        try:
            cloudpickle.dumps(value)
        except Exception:  # noqa: BLE001 - nor does cloudpickle
            return False
    return True


def cloudpickled(value: Any) -> bytes:
    """``value`` pickled by cloudpickle, with every surface and rule in it kept (not dropped as pickle must);
    plain :func:`pickle.loads` reads it back where cloudpickle is installed."""
    import cloudpickle  # optional: the caller checks that it is installed

    token = _CLOUDPICKLING.set(True)
    try:
        return cloudpickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL)
    finally:
        _CLOUDPICKLING.reset(token)
