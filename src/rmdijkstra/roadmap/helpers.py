"""Helper threads that never outlive the call that started them, an interrupt's included.

A Ctrl-C (or the command line's SIGTERM) raises in the main thread wherever it waits, a thread's join too.
A helper thread still running in C code then writes into arrays its caller has dropped, and one still
running when the interpreter finalises crashes it (scipy's ``cKDTree.query(workers=-1)`` joins its daemon
threads that way, and a SIGTERM during a large k-NN build ended in SIGSEGV). So every helper thread the
roadmap starts is started here: on the way out, normal or not, the work not yet begun is cancelled, the
work under way is waited for (a further interrupt meanwhile is held, not lost) and the threads are joined,
before the first interrupt goes on to the caller.
"""

from __future__ import annotations

import contextlib
import itertools
import os
import signal
import threading
from collections.abc import Callable, Iterator
from concurrent.futures import Future, ThreadPoolExecutor, wait

import numpy as np

__all__ = ["HelperThreads", "query_in_threads", "cores"]


def cores() -> int:
    """The cores this process may run on (what scipy's ``workers=-1`` would use)."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)


#: The signals an interrupt arrives by (Ctrl-C, and the command line's SIGTERM), where they can be held.
_INTERRUPTS = (signal.SIGINT, signal.SIGTERM) if hasattr(signal, "pthread_sigmask") else ()


@contextlib.contextmanager
def _interrupts_deferred() -> Iterator[None]:
    """Within the block, an interrupt to the main thread waits until its end, then arrives as usual.

    Starting a thread is not atomic: an interrupt between ``ThreadPoolExecutor`` starting one and recording
    it left a thread nobody joins. A thread started here inherits the mask, so it never takes the signal
    either (Python runs signal handlers in the main thread only).
    """
    if not _INTERRUPTS or threading.current_thread() is not threading.main_thread():
        yield
        return
    before = signal.pthread_sigmask(signal.SIG_BLOCK, _INTERRUPTS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, before)


def _through_interrupts(step: Callable[[], object]) -> KeyboardInterrupt | None:
    """Run ``step`` (a wait) to its end: a KeyboardInterrupt meanwhile restarts it; the first is returned."""
    held = None
    while True:
        try:
            step()
            return held
        except KeyboardInterrupt as interrupt:  # the threads still run: stopping now would orphan them
            held = held if held is not None else interrupt


class HelperThreads:
    """A thread pool, as a context manager, whose threads are all joined before its block is left.

    Parameters
    ----------
    workers : int
        Threads at most.
    name : str
        Their name's prefix (``threading.enumerate()`` shows them by it).
    """

    def __init__(self, workers: int, name: str) -> None:
        self._pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix=name)
        self._futures: list[Future] = []

    def submit(self, function: Callable, *args, **kwargs) -> Future:
        """``function(*args, **kwargs)`` in a helper thread (recorded before an interrupt can arrive)."""
        with _interrupts_deferred():
            future = self._pool.submit(function, *args, **kwargs)
            self._futures.append(future)
        return future

    def results(self, futures: list[Future]) -> list:
        """The futures' results, once every one has finished (so none is still running if one failed)."""
        held = _through_interrupts(lambda: wait(futures))
        if held is not None:
            raise held
        return [future.result() for future in futures]

    def __enter__(self) -> HelperThreads:
        return self

    def __exit__(self, kind, error, trace) -> None:
        for future in self._futures:
            future.cancel()  # only work not yet begun; what runs in C cannot be stopped, only waited for
        held = _through_interrupts(lambda: wait(self._futures))
        later = _through_interrupts(lambda: self._pool.shutdown(wait=True))
        held = later if held is None else held
        if held is not None and error is None:  # an exception already on its way (the first interrupt) wins
            raise held


def query_in_threads(
    threads: HelperThreads, tree, points: np.ndarray, k: int, pieces: int
) -> tuple[np.ndarray, np.ndarray]:
    """``tree.query(points, k)`` split into ``pieces`` one-thread queries run by ``threads``.

    The same as ``tree.query(points, k, workers=pieces)`` (each point's query is independent), but the
    threads are this module's, so none is left running when an interrupt arrives.

    Parameters
    ----------
    threads : HelperThreads
    tree : scipy.spatial.cKDTree
    points : (m, 2) float
    k : int
    pieces : int

    Returns
    -------
    distance : (m, k) float
    near : (m, k) int
    """
    if pieces <= 1:  # no helper thread at all
        distance, near = tree.query(points, k=k, workers=1)
        return np.asarray(distance).reshape(-1, k), np.asarray(near).reshape(-1, k)
    bounds = np.linspace(0, len(points), max(1, min(pieces, len(points))) + 1).astype(np.intp)
    futures = [threads.submit(tree.query, points[lo:hi], k=k, workers=1) for lo, hi in itertools.pairwise(bounds)]
    found = threads.results(futures)
    distance = np.concatenate([np.asarray(d).reshape(-1, k) for d, _ in found])
    near = np.concatenate([np.asarray(n).reshape(-1, k) for _, n in found])
    return distance, near
