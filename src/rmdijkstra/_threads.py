"""Objects that hold a lock for the threads of one process, and pickle without it."""

from __future__ import annotations

import threading

__all__ = ["HoldsLock"]


class HoldsLock:
    """A mixin: ``self._lock`` guards shared state; pickling drops it and unpickling makes a new one."""

    _lock: threading.Lock

    def __getstate__(self):
        state = dict(self.__dict__)
        state.pop("_lock", None)  # a lock belongs to one process
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._lock = threading.Lock()
