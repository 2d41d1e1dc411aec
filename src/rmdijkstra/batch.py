"""Many runs at once: in this process, on a local pool of processes, or on a Dask cluster.

One engine runs every batch of the package (:meth:`Planner.query_many
<rmdijkstra.Planner.query_many>`, :func:`plan_many`, :func:`rmdijkstra.reproduce.reproduce`):
``function(shared, item)`` for every item, in order. What the items share
(a :class:`~rmdijkstra.Planner`, the surfaces of a list of plans) is sent to
each worker once, and every item carries only its own arguments:

* ``jobs=1``: in this process, one after another;
* ``jobs=N``: a local pool of N processes (:class:`concurrent.futures.ProcessPoolExecutor`),
  each handed the shared object once, when it starts;
* ``client=``: a :class:`dask.distributed.Client`, or a scheduler's address, where the
  shared object is scattered to every worker (``broadcast=True``) and the items are mapped over it.

Every run computes the same floats wherever it runs (the workers run BLAS on
one thread, as :func:`threadpoolctl.threadpool_limits` sets, and no result
depends on what a worker ran before), so a batch's results equal a serial
run's, float for float. A failed item does not stop the others: with
``errors="return"`` its exception stands in its place; with ``errors="raise"``
the first failure is raised once every item has run, naming its index, with
every result, failures included, in its ``results``.
"""

from __future__ import annotations

import pickle
import signal
import threading
from concurrent.futures import ProcessPoolExecutor
from typing import Any, Callable, Sequence

from ._validation import as_positive_int, choice, shown
from .errors import InvalidTypeError, InvalidValueError, MissingExtraError, RMDijkstraError

__all__ = ["run_batch", "connect", "dask_client_class", "start_worker", "end_workers", "ERRORS", "CHUNKS_PER_WORKER"]

#: What a failed item does: raise once every item has run, or stand in its place.
ERRORS = ("raise", "return")

#: Items are sent to a local pool in chunks, about this many per worker: few enough that each chunk's
#: round trip is small beside its work, many enough that the bar moves and the workers finish together.
CHUNKS_PER_WORKER = 8

_DASK_EXTRA = "dask"
# How long a scheduler named by its address has to answer.
_CONNECT_TIMEOUT = "10s"


def run_batch(function: Callable[[Any, Any], Any], items: Sequence, *, shared: Any = None, client=None,
              jobs: int = 1, errors: str = "raise", progress: bool = True, what: str = "task",
              describe: Callable[[int, BaseException], None] | None = None,
              pack: Callable[[Any, Any], Any] | None = None, unpack: Callable[[Any, Any], Any] | None = None) -> list:
    """``function(shared, item)`` for every item, in order; in this process, a local pool, or on Dask.

    Parameters
    ----------
    function : callable
        ``function(shared, item) -> result``, defined at a module's top level (the workers import it by name).
    items : sequence
        One argument per run; each is pickled on its own.
    shared : object, optional
        What every run needs (a Planner): pickled once, and sent once to each worker.
    client : dask.distributed.Client or str, optional
        Run on this Dask cluster; a string is a scheduler's address (``"tcp://10.0.0.5:8786"``), connected
        to for this batch and closed after it. Needs ``pip install "rmdijkstra[dask]"``.
    jobs : int
        Without a client: 1 runs here, N > 1 on a local pool of N processes.
    errors : {"raise", "return"}
        A failed run's exception stands in its place (``"return"``), or the first is raised once every run
        is done (``"raise"``), with ``index`` (its item's) and ``results`` (every run's, failures included).
    progress : bool
        A bar on stderr while the runs go, when stderr is a terminal (tqdm's).
    what : str
        What an item is, for the bar and the raised error's message ("pair", "task").
    describe : callable, optional
        ``describe(index, error)`` rewords a failure before it is raised (adds the index its own way);
        by default an rmdijkstra error's message gains "<what> <index> of <n>".
    pack, unpack : callable, optional
        ``pack(shared, result)`` on a worker before a result is sent back, ``unpack(shared, packed)`` here
        once it arrives: what a result holds of the shared object (a planner's samples) need not travel.
        ``unpack(shared, pack(shared, r))`` must equal ``r``; neither runs in this process's own runs.

    Returns
    -------
    list
        One result per item, in the items' order.

    Raises
    ------
    InvalidValueError, InvalidTypeError
        A bad ``jobs``, ``errors`` or ``client``, or both ``client`` and ``jobs`` > 1.
    MissingExtraError
        ``client`` given without Dask installed.
    Exception
        With ``errors="raise"``, the first failed run's own exception, once every run is done.
    """
    choice(errors, "errors", ERRORS)
    jobs = as_positive_int(jobs, "jobs")
    if client is not None and jobs != 1:
        raise InvalidValueError(f"give {shown('client')} (a Dask cluster) or {shown('jobs')} (a local pool), not both: "
                                f"got {shown('jobs')}={jobs}")
    items = list(items)
    if not items:
        return []
    bar = _bar(len(items), what, progress)
    work = _Work(function, pack)
    try:
        if client is None and (jobs == 1 or len(items) == 1):
            outcomes = [_outcome(function, shared, item, bar) for item in items]
        else:
            chunks = _on_dask(work, items, shared, client, bar) if client is not None \
                else _on_pool(work, items, shared, jobs, bar)
            outcomes = [(ok, unpack(shared, value) if ok and unpack is not None else value) for ok, value in chunks]
    finally:
        bar.close()
    results = [outcome for _, outcome in outcomes]
    failed = [index for index, (ok, _) in enumerate(outcomes) if not ok]
    if failed and errors == "raise":
        index = failed[0]
        error = results[index]
        if describe is not None:
            describe(index, error)
        else:
            _name_index(error, f"{what} {index} of {len(items)}", len(failed))
        error.index, error.results = index, results
        raise error
    return results


def _bar(total: int, what: str, progress: bool):
    from tqdm import tqdm

    # disable=None: a bar on a terminal, none when stderr is a file or a pipe.
    return tqdm(total=total, desc=f"{what}s", unit=what, disable=None if progress else True, leave=False)


def _name_index(error: BaseException, where: str, failures: int) -> None:
    """Put ``where`` (the item's index) into an rmdijkstra error's message; a note on any other."""
    others = f"; {failures - 1} other run(s) failed too" if failures > 1 else ""
    tail = f"{where}{others} (every run's result is in the error's .results)"
    if isinstance(error, RMDijkstraError) and len(error.args) == 1 and isinstance(error.args[0], str):
        error.args = (f"{error.args[0]}; {tail}",)
    elif hasattr(error, "add_note"):  # (Python 3.11 on) someone else's error keeps its message, with a note
        error.add_note(tail)


def _outcome(function, shared, item, bar=None) -> tuple[bool, Any]:
    """(True, result) or (False, the exception): one run, whatever it raised but an interruption."""
    try:
        outcome = True, function(shared, item)
    except Exception as error:  # noqa: BLE001 - a run's failure is its result; the others go on
        outcome = False, error
    if bar is not None:
        bar.update()
    return outcome


# --- a local pool of processes ------------------------------------------------------------------------------

_WORKER_SHARED: Any = None


def _dumps(shared) -> bytes:
    """The shared object pickled once for every worker: by cloudpickle where installed (Dask brings it; it
    pickles a surface defined by a lambda), else by pickle."""
    try:
        import cloudpickle as pickler
    except ImportError:
        pickler = pickle
    try:
        return pickler.dumps(shared, protocol=pickle.HIGHEST_PROTOCOL)
    except Exception as error:  # noqa: BLE001 - what cannot be pickled cannot go to another process
        raise InvalidValueError(f"what the runs share ({type(shared).__name__}) cannot be sent to worker "
                                f"processes: {type(error).__name__}: {error}; run with {shown('jobs')}=1, or define "
                                "the surface's functions at a module's top level") from None


def start_worker(shared: bytes | None = None) -> None:
    """In a worker process: hold the shared object, let SIGTERM end it, and run BLAS on one thread.

    Several workers' BLAS threads on a few cores would only contend, and one thread makes each result the
    same float as in a serial run.
    """
    from threadpoolctl import threadpool_limits

    global _WORKER_SHARED
    if hasattr(signal, "SIGTERM"):
        signal.signal(signal.SIGTERM, signal.SIG_DFL)  # whatever handler a fork inherited
    # A fork inherits the command line's hook that holds threads' exceptions for its own process: here they print.
    threading.excepthook = threading.__excepthook__
    threadpool_limits(limits=1, user_api="blas")
    _WORKER_SHARED = None if shared is None else pickle.loads(shared)


class _Work:
    """What a worker runs: the function on each item of a chunk, each result packed, each failure kept."""

    def __init__(self, function, pack=None) -> None:
        self.function, self.pack = function, pack

    def run(self, shared, chunk: list) -> list[tuple[bool, Any]]:
        outcomes = []
        for item in chunk:
            ok, value = _outcome(self.function, shared, item)
            if ok and self.pack is not None:
                value = self.pack(shared, value)
            outcomes.append(_sendable((ok, value)))
        return outcomes


def _chunks(items: list, workers: int) -> list[list]:
    """The items in order, in about :data:`CHUNKS_PER_WORKER` chunks per worker."""
    size = max(1, -(-len(items) // (workers * CHUNKS_PER_WORKER)))
    return [items[start:start + size] for start in range(0, len(items), size)]


def _run_chunk(work: _Work, chunk: list) -> list[tuple[bool, Any]]:
    return work.run(_WORKER_SHARED, chunk)


def _sendable(outcome: tuple[bool, Any]) -> tuple[bool, Any]:
    """The outcome, or for an exception that does not pickle back, an RMDijkstraError that says what it was."""
    ok, value = outcome
    if ok:
        return outcome
    try:
        pickle.loads(pickle.dumps(value))
    except Exception:  # noqa: BLE001 - any exception at all must reach the caller
        return False, RMDijkstraError(f"{type(value).__name__}: {value}")
    return outcome


def end_workers(pool: ProcessPoolExecutor) -> None:
    """Terminate a pool's worker processes and shut it down, dropping its queued runs."""
    # The executor has no public way to end running tasks; its process table is the documented-in-source way.
    for process in list(getattr(pool, "_processes", {}).values()):
        if process.is_alive():
            process.terminate()
    pool.shutdown(wait=True, cancel_futures=True)


def _on_pool(work: _Work, items: list, shared, jobs: int, bar) -> list[tuple[bool, Any]]:
    chunks = _chunks(items, jobs)
    initargs = (None if shared is None else _dumps(shared),)
    pool = ProcessPoolExecutor(max_workers=min(jobs, len(chunks)), initializer=start_worker, initargs=initargs)
    outcomes = []
    try:
        for done in pool.map(_run_chunk, [work] * len(chunks), chunks):  # keeps the items' order
            outcomes.extend(done)
            bar.update(len(done))
    except BaseException:
        # Interrupted or failed: the workers are this batch's own, so end them too. Leaving them to finish in
        # the background let the interpreter's exit hook write to a closed pipe, after the one-line message.
        end_workers(pool)
        raise
    pool.shutdown()
    return outcomes


# --- a Dask cluster -----------------------------------------------------------------------------------------

def _distributed(name: str = "client"):
    try:
        import dask.distributed as distributed
    except ImportError:
        raise MissingExtraError(f"{shown(name)} runs the batch on a Dask cluster, which needs the "
                                f"'{_DASK_EXTRA}' extra: pip install \"rmdijkstra[{_DASK_EXTRA}]\"") from None
    return distributed


_BLAS_ON_ONE_THREAD = False


def _dask_run(work: _Work, shared, chunk: list) -> list[tuple[bool, Any]]:
    """One chunk on a Dask worker, whose BLAS runs on one thread from its first chunk on, as a local pool's
    worker's does. (Dask's nanny starts its workers so already, with OMP_NUM_THREADS=1; this holds for
    workers started otherwise too, and costs a few milliseconds once, not once per chunk.)"""
    global _BLAS_ON_ONE_THREAD
    if not _BLAS_ON_ONE_THREAD:
        from threadpoolctl import threadpool_limits

        threadpool_limits(limits=1, user_api="blas")
        _BLAS_ON_ONE_THREAD = True
    return work.run(shared, chunk)


def dask_client_class(name: str = "client") -> type:
    """:class:`dask.distributed.Client`, or the :class:`MissingExtraError` that names the extra (and ``name``)."""
    return _distributed(name).Client


def connect(address: str, name: str = "client"):
    """A :class:`dask.distributed.Client` of the scheduler at ``address``; the caller closes it.

    Raises :class:`MissingExtraError` without Dask, and an :class:`InvalidValueError` naming ``name`` where
    no scheduler answers at ``address``.
    """
    distributed = _distributed(name)
    try:
        return distributed.Client(address, timeout=_CONNECT_TIMEOUT)
    except (ValueError, TypeError) as error:
        raise InvalidValueError(f"{shown(name)} {address!r} is not a Dask scheduler's address ({error}); one looks "
                                "like tcp://10.0.0.5:8786") from None
    except (OSError, TimeoutError) as error:
        raise InvalidValueError(f"{shown(name)} {address!r}: no Dask scheduler answered there within "
                                f"{_CONNECT_TIMEOUT} ({type(error).__name__}: {error})") from None


def _on_dask(work: _Work, items: list, shared, client, bar) -> list[tuple[bool, Any]]:
    distributed = _distributed("client")
    own = isinstance(client, str)
    if own:
        client = connect(client)
    elif not isinstance(client, distributed.Client):
        raise InvalidTypeError(f"{shown('client')} must be a dask.distributed.Client or a scheduler's address, "
                               f"got {type(client).__name__}")
    try:
        remote = client.scatter(shared, broadcast=True, hash=False) if shared is not None else None
        threads = max(1, sum(worker.get("nthreads", 1) for worker in client.scheduler_info()["workers"].values()))
        chunks = _chunks(items, threads)
        # pure=False: every chunk is a task of its own, even where two are equal.
        futures = client.map(_dask_run, [work] * len(chunks), [remote] * len(chunks), chunks, pure=False)
        position = {future.key: index for index, future in enumerate(futures)}
        done: list = [None] * len(chunks)
        try:
            for future in distributed.as_completed(futures):
                done[position[future.key]] = future.result()
                bar.update(len(done[position[future.key]]))
        except BaseException:
            client.cancel(futures)
            raise
        return [outcome for chunk in done for outcome in chunk]
    finally:
        if own:
            client.close()
