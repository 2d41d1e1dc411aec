"""Many runs at once: in this process, on a local pool of processes, or on a Dask cluster.

One engine runs every batch of the package (:meth:`Planner.query_many
<rmdijkstra.Planner.query_many>`, :func:`plan_many`, :func:`rmdijkstra.reproduce.reproduce`):
``function(shared, item)`` for every item, in order. What the items share
(a :class:`~rmdijkstra.Planner`, the surfaces of a list of plans) is sent to
each worker once, and the items travel in chunks, each with its own arguments only:

* ``jobs=1``: in this process, one after another;
* ``jobs=N``: a local pool of N processes (:class:`concurrent.futures.ProcessPoolExecutor`),
  each handed the shared object once, when it starts (its BLAS on one thread);
* ``client=``: a :class:`dask.distributed.Client`, or a scheduler's address, where the
  shared object is scattered to every worker (``broadcast=True``) and the chunks are mapped over it.
  (Dask's nanny starts its workers with one BLAS thread each; nothing here changes a worker's settings.)

Everything sent goes by cloudpickle where it is installed (Dask brings it), so
a surface or an obstacle rule defined by a lambda goes too. No result depends
on where it ran or on what ran before it there, so a batch's results equal a
serial run's, float for float. A failed item does not stop the others, nor
does a worker that dies (its items fail, the rest are kept): with
``errors="return"`` an exception stands in a failed item's place; with
``errors="raise"`` the first is raised once every item has run, naming its
index, with every result, failures included, in its ``results``. An item
refused before the batch (a :class:`Refused`, such as a pair outside the
bounds) fails in its place the same way. Ctrl-C keeps what finished: it
raises :class:`~rmdijkstra.errors.Interrupted` with every finished item's
result, after ending a pool's workers or cancelling a cluster's tasks.
"""

from __future__ import annotations

import importlib.util
import pickle
import signal
import threading
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any

from ._pickling import cloudpickled
from ._validation import _short, as_flag, as_positive_int, choice, shown
from .errors import Interrupted, InvalidTypeError, InvalidValueError, MissingExtraError, RMDijkstraError

__all__ = ["run_batch", "Refused", "check_client", "connect", "ERRORS", "CHUNKS_PER_WORKER"]

#: What a failed item does: raise once every item has run, or stand in its place.
ERRORS = ("raise", "return")

#: Items travel in chunks, about this many per worker (or Dask worker thread): few enough that a chunk's
#: round trip is small beside its work, many enough that the bar moves and the workers finish together.
CHUNKS_PER_WORKER = 8

_DASK_EXTRA = "dask"
# How long a scheduler named by its address has to answer (connection and handshake, each), and a
# cluster without workers to get one.
_CONNECT_SECONDS = 10.0
_WORKER_WAIT_SECONDS = 10
# Beyond the connection's own limit, how long Dask's handshake on it may take (Dask sets none).
_HANDSHAKE_SECONDS = 1.0
# Beyond every step's limit, how long the thread that runs them may take to end.
_PROBE_SLACK_SECONDS = 5.0


def run_batch(
    function: Callable[[Any, Any], Any],
    items: Iterable,
    *,
    shared: Any = None,
    client=None,
    jobs: int = 1,
    errors: str = "raise",
    progress: bool = True,
    what: str = "task",
    describe: Callable[[int, BaseException, int], None] | None = None,
    pack: Callable[[Any, Any], Any] | None = None,
    unpack: Callable[[Any, Any], Any] | None = None,
    client_name: str = "client",
    on_done: Callable[[int, bool, Any], None] | None = None,
) -> list:
    """``function(shared, item)`` for every item, in order: in this process, a local pool, or on Dask.

    Parameters
    ----------
    function : callable
        ``function(shared, item) -> result``, defined at a module's top level (workers import it by name).
    items : iterable
        One argument per run. A :class:`Refused` item is not run: its error is its outcome, in its place
        (a pair found bad before the batch, which must not stop the others).
    shared : object, optional
        What every run needs (a Planner): sent once to each worker.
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
        ``describe(index, error, failures)`` rewords the raised failure (adds the index its own way); by
        default an rmdijkstra error's message gains "<what> <index> of <n>".
    pack, unpack : callable, optional
        ``pack(shared, result)`` on a worker before a result is sent back, ``unpack(shared, packed)`` here
        once it arrives: what a result holds of the shared object (a planner's samples) need not travel.
        ``unpack(shared, pack(shared, r))`` must equal ``r``; neither runs in this process's own runs.
    client_name : str
        The parameter the caller calls ``client`` ("scheduler" for the reproduction), for messages.
    on_done : callable, optional
        ``on_done(index, ok, value)`` here, as each item's outcome arrives (a checkpoint's writer).

    Returns
    -------
    list
        One result per item, in the items' order.

    Raises
    ------
    InvalidValueError, InvalidTypeError
        Before any run: a bad ``jobs``, ``errors``, ``progress`` or ``client``, both ``client`` and
        ``jobs`` > 1, a cluster without workers, a scheduler that does not answer within
        :data:`_CONNECT_SECONDS`, or what cannot be sent to another process.
    MissingExtraError
        ``client`` given without Dask installed.
    Interrupted
        Ctrl-C (or the command line's SIGTERM, as :class:`~rmdijkstra.errors.Terminated`) during the runs:
        a KeyboardInterrupt whose ``results`` hold every finished item's outcome and None for the rest,
        with ``done`` (the finished indices) and ``index`` (the first unfinished one). A pool's workers
        are ended first, and a cluster's tasks cancelled.
    Exception
        With ``errors="raise"``, the first failed run's own exception, once every run is done.
    """
    jobs, progress = _checked_arguments(errors, jobs, progress, client, client_name)
    items = list(items)
    if not items:
        return []
    outcomes: list = [None] * len(items)
    finished = [False] * len(items)
    todo = [index for index, item in enumerate(items) if not isinstance(item, Refused)]
    work = _Work(function, pack)
    with _bar(len(items), what, progress) as bar:

        def record(first: int, chunk: list[tuple[bool, Any]], remote: bool = False) -> None:
            """The outcomes of todo[first], todo[first + 1], ...: kept, and told to ``on_done``."""
            for position, (ok, value) in zip(todo[first : first + len(chunk)], chunk):
                if remote and ok and unpack is not None:
                    value = unpack(shared, value)
                outcomes[position], finished[position] = (ok, value), True
                if on_done is not None:
                    on_done(position, ok, value)
            bar.update(len(chunk))

        try:
            _mark_refused(items, outcomes, finished, bar)
            _run_where_asked(work, [items[index] for index in todo], shared, client, client_name, jobs, record)
        except KeyboardInterrupt as stop:
            raise _interrupted(stop, outcomes, finished, what) from None
    return _results(outcomes, errors, describe, what)


def _checked_arguments(errors: str, jobs: int, progress: bool, client, client_name: str) -> tuple[int, bool]:
    """:func:`run_batch`'s ``errors``, ``jobs``, ``progress`` and ``client`` checked, before any run: ``jobs`` and
    ``progress`` as they are used."""
    choice(errors, "errors", ERRORS)
    jobs = as_positive_int(jobs, "jobs")
    progress = as_flag(progress, "progress")
    check_client(client, jobs, client_name)
    return jobs, progress


def _mark_refused(items: list, outcomes: list, finished: list[bool], bar) -> None:
    """A :class:`Refused` item's error is its outcome, in its place, counted on the bar before any run."""
    for index, item in enumerate(items):
        if isinstance(item, Refused):
            outcomes[index], finished[index] = (False, item.error), True
            bar.update()


def _run_where_asked(work: _Work, runs: list, shared, client, client_name: str, jobs: int, record) -> None:
    """Every run, here (``jobs=1``, or a single run), on the Dask ``client``, or on a pool of ``jobs``;
    ``record(first, chunk)`` as outcomes arrive."""
    if client is None and (jobs == 1 or len(runs) <= 1):
        for index, item in enumerate(runs):
            record(index, [_outcome(work.function, shared, item)])
    elif client is not None:
        _on_dask(work, runs, shared, client, client_name, record)
    else:
        _on_pool(work, runs, shared, jobs, record)


def _results(outcomes: list, errors: str, describe, what: str) -> list:
    """Every outcome's value, in order; with ``errors="raise"`` the first failure raised instead, named (by
    ``describe``, or as "<what> <index> of <n>") and holding ``index`` and every value in ``results``."""
    results = [value for _, value in outcomes]
    failed = [index for index, (ok, _) in enumerate(outcomes) if not ok]
    if failed and errors == "raise":
        index = failed[0]
        error = results[index]
        if describe is not None:
            describe(index, error, len(failed))
        else:
            name_index(error, f"{what} {index} of {len(outcomes)}", len(failed))
        error.index, error.results = index, results
        raise error
    return results


class Refused:
    """An item of a batch refused before it ran: its ``error`` stands in its place, and the others run.

    Parameters
    ----------
    error : Exception
        What was wrong with it (an :class:`InvalidValueError` naming the item).
    """

    def __init__(self, error: Exception) -> None:
        self.error = error


def _interrupted(stop: KeyboardInterrupt, outcomes: list, finished: list[bool], what: str) -> Interrupted:
    """The :class:`Interrupted` (or, for the command line's SIGTERM, :class:`Terminated`) that carries what
    finished before ``stop``."""
    kind = type(stop) if isinstance(stop, Interrupted) else Interrupted
    done = [index for index, flag in enumerate(finished) if flag]
    results = [outcome[1] if flag else None for outcome, flag in zip(outcomes, finished)]
    first = next((index for index, flag in enumerate(finished) if not flag), None)
    message = (
        f"{kind.verb} after {len(done)} of {len(outcomes)} {what}s had finished (their results are in "
        "the error's .results, None for the others)"
    )
    return kind(message, results, done, first)


def check_client(client, jobs: int, name: str = "client") -> None:
    """Refuse a ``client`` (called ``name`` by the caller) that is neither None, a scheduler's address nor a
    :class:`dask.distributed.Client`, or one given with ``jobs`` > 1; before any work."""
    if client is None:
        return
    if jobs != 1:
        raise InvalidValueError(
            f"give {shown(name)} (a Dask cluster) or {shown('jobs')} (a local pool), not both: "
            f"got {shown('jobs')} {jobs}"
        )
    if not isinstance(client, str) and not isinstance(client, dask_client_class(name)):
        raise InvalidTypeError(
            f"{shown(name)} must be a dask.distributed.Client or a scheduler's address, got {_short(client)}"
        )


def _bar(total: int, what: str, progress: bool):
    """A tqdm bar of ``total`` items; on a terminal only (``disable=None``), not at all without ``progress``."""
    from tqdm import tqdm

    return tqdm(total=total, desc=f"{what}s", unit=what, disable=None if progress else True, leave=False)


def name_index(error: BaseException, where: str, failures: int) -> None:
    """Put ``where`` (the item's index) into an rmdijkstra error's message, and how many others failed;
    a note on any other error (Python 3.11 on), whose message stays its own."""
    others = f"; {failures - 1} other run(s) failed too" if failures > 1 else ""
    tail = f"{where}{others} (every run's result is in the error's .results)"
    if isinstance(error, RMDijkstraError) and len(error.args) == 1 and isinstance(error.args[0], str):
        error.args = (f"{error.args[0]}; {tail}",)
    elif hasattr(error, "add_note"):
        error.add_note(tail)


def _outcome(function, shared, item) -> tuple[bool, Any]:
    """(True, result) or (False, the exception): one run, whatever it raised but an interruption."""
    try:
        return True, function(shared, item)
    except Exception as error:  # noqa: BLE001 - a run's failure is its result; the others go on
        return False, error


# --- what travels -----------------------------------------------------------------------------------------


def _dumps(value) -> bytes:
    """``value`` pickled to send: by cloudpickle where installed (a lambda surface goes too), else by pickle."""
    if importlib.util.find_spec("cloudpickle") is None:
        return pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL)
    return cloudpickled(value)


class Shipped:
    """A value pickled once, here, to be sent to other processes (as a pool's argument, or scattered by Dask).

    Pickling it sends the bytes made when it was made; unpickling it there gives a Shipped whose
    :attr:`value` is the value. Where the value cannot be pickled, making it is the error, before any run.

    Parameters
    ----------
    value : object
    what : str
        What the value is, for the error ("the planner", "tasks 8 to 15").
    """

    def __init__(self, value, what: str) -> None:
        self.value = value
        try:
            self._bytes = _dumps(value)
        except Exception as error:  # noqa: BLE001 - whatever cannot be pickled cannot go to another process
            raise InvalidValueError(
                f"{what} ({type(value).__name__}) cannot be sent to worker processes: "
                f"{type(error).__name__}: {error}; run with {shown('jobs')}=1, or define the "
                "surface's and the rules' functions at a module's top level"
            ) from None

    def __reduce__(self):
        return _landed, (self._bytes,)


def _landed(data: bytes) -> Shipped:
    """A Shipped unpickled in the process it was sent to."""
    shipped = Shipped.__new__(Shipped)
    shipped.value, shipped._bytes = pickle.loads(data), data
    return shipped


class _Work:
    """What a worker runs: the function on each item of a chunk, each result packed, each failure kept."""

    def __init__(self, function, pack=None) -> None:
        self.function, self.pack = function, pack

    def run(self, shared, chunk: list) -> Shipped:
        outcomes = []
        for item in chunk:
            ok, value = _outcome(self.function, shared, item)
            if ok and self.pack is not None:
                value = self.pack(shared, value)
            outcomes.append((ok, value))
        try:
            return Shipped(outcomes, "the results")
        except InvalidValueError:  # one of them does not pickle (a user's own exception): each on its own
            return Shipped([_sendable(outcome) for outcome in outcomes], "the results")


def _sendable(outcome: tuple[bool, Any]) -> tuple[bool, Any]:
    """The outcome, or for one that does not pickle, an RMDijkstraError that says what it was."""
    try:
        _dumps(outcome)
    except Exception:  # noqa: BLE001 - whatever it was, the caller must hear of it
        ok, value = outcome
        return False, RMDijkstraError(
            f"the run's {'result' if ok else 'error'} could not be sent back: {type(value).__name__}: {_short(value)}"
        )
    return outcome


def _chunks(items: list, workers: int) -> list[tuple[int, list]]:
    """(first index, items) of about :data:`CHUNKS_PER_WORKER` chunks per worker, in order."""
    size = max(1, -(-len(items) // (workers * CHUNKS_PER_WORKER)))
    return [(start, items[start : start + size]) for start in range(0, len(items), size)]


def _shipped_chunks(chunks: list[tuple[int, list]]) -> list[Shipped]:
    return [Shipped(chunk, f"items {start} to {start + len(chunk) - 1}") for start, chunk in chunks]


def _lost(chunk_size: int, error: BaseException, where: str) -> list[tuple[bool, Any]]:
    """The outcomes of a chunk whose worker failed under it (it died, or the cluster lost it)."""
    lost = RMDijkstraError(
        f"the {where} running it failed ({type(error).__name__}: {error}); the other chunks' results are kept"
    )
    return [(False, lost)] * chunk_size


# --- a local pool of processes ------------------------------------------------------------------------------

_WORKER_SHARED: Any = None


def _start_worker(shared: Shipped | None = None) -> None:
    """In a pool's worker process: hold the shared object, let SIGTERM end it, and run BLAS on one thread
    (several workers' BLAS threads on a few cores would only contend)."""
    from threadpoolctl import threadpool_limits

    global _WORKER_SHARED
    if hasattr(signal, "SIGTERM"):
        signal.signal(signal.SIGTERM, signal.SIG_DFL)  # whatever handler a fork inherited
    # Ctrl-C reaches the whole foreground group: the batch's own process answers it (keeping what finished,
    # ending the workers); a worker that died of it first would only lose its chunk's finished items.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # A fork inherits the command line's hook that holds threads' exceptions for its own process: here they print.
    threading.excepthook = threading.__excepthook__
    threadpool_limits(limits=1, user_api="blas")
    _WORKER_SHARED = None if shared is None else shared.value


def _run_chunk(work: _Work, chunk: Shipped) -> Shipped:
    """A pool worker's task: one chunk, against the shared object it was started with."""
    return work.run(_WORKER_SHARED, chunk.value)


def end_workers(pool: ProcessPoolExecutor) -> None:
    """Terminate a pool's worker processes and shut it down, dropping its queued runs."""
    # The executor has no public way to end running tasks; its process table is the documented-in-source way.
    for process in list(getattr(pool, "_processes", {}).values()):
        if process.is_alive():
            process.terminate()
    pool.shutdown(wait=True, cancel_futures=True)


def _on_pool(work: _Work, items: list, shared, jobs: int, record) -> None:
    """Run every item on a new pool of ``jobs`` processes (ended with the batch), telling ``record(first,
    outcomes)`` each chunk's outcomes as it finishes.

    A worker that dies breaks the whole pool, and every chunk not finished by then with it: those chunks
    run again, one at a time on a pool of one, so that only a chunk that kills its worker again is lost.
    """
    chunks = _chunks(items, jobs)
    sent = _shipped_chunks(chunks)  # everything pickled before any process starts
    start = None if shared is None else Shipped(shared, "what the runs share")

    def new_pool(workers: int) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(max_workers=workers, initializer=_start_worker, initargs=(start,))

    broken: list[int] = []
    pool = new_pool(min(jobs, len(chunks)))
    try:
        pending = {pool.submit(_run_chunk, work, chunk): index for index, chunk in enumerate(sent)}
        while pending:
            finished, _ = wait(pending, return_when=FIRST_COMPLETED)
            for future in finished:
                index = pending.pop(future)
                try:
                    outcomes = future.result().value
                except Exception:  # noqa: BLE001 - the pool broke (a worker died) under this chunk or beside it
                    broken.append(index)
                    continue
                record(chunks[index][0], outcomes, remote=True)
        fresh = not broken  # a broken pool runs nothing more
        for index in sorted(broken):
            if not fresh:
                pool.shutdown(wait=True)
                pool, fresh = new_pool(1), True
            try:
                outcomes = pool.submit(_run_chunk, work, sent[index]).result().value
            except Exception as error:  # noqa: BLE001 - it killed its worker again: its items fail, alone
                outcomes, fresh = _lost(len(chunks[index][1]), error, "worker process"), False
            record(chunks[index][0], outcomes, remote=True)
    except BaseException:
        # Interrupted: the workers are this batch's own, so end them too. Leaving them to finish in the
        # background let the interpreter's exit hook write to a closed pipe, after the one-line message.
        end_workers(pool)
        raise
    pool.shutdown()


# --- a Dask cluster -----------------------------------------------------------------------------------------


def _distributed(name: str = "client"):
    try:
        import dask.distributed as distributed
    except ImportError:
        raise MissingExtraError(
            f"{shown(name)} runs the batch on a Dask cluster, which needs the "
            f"'{_DASK_EXTRA}' extra: pip install \"rmdijkstra[{_DASK_EXTRA}]\""
        ) from None
    return distributed


def dask_client_class(name: str = "client") -> type:
    """:class:`dask.distributed.Client`, or the :class:`MissingExtraError` that names the extra (and ``name``)."""
    return _distributed(name).Client


def connect(address: str, name: str = "client"):
    """The :class:`dask.distributed.Client` of the scheduler at ``address``; the caller closes it.

    The scheduler must accept the connection and answer a handshake within :data:`_CONNECT_SECONDS` each:
    Dask's own ``timeout=`` bounds the connection only, and a listener that accepts and never answers
    would hang the client for as long as it stays open.

    Parameters
    ----------
    address : str
        ``"tcp://host:port"``, as ``dask scheduler`` prints it.
    name : str
        The caller's name for the address ("client", "scheduler"), for messages.

    Raises
    ------
    MissingExtraError
        Without Dask.
    InvalidValueError
        A malformed address, or one where no scheduler answers within :data:`_CONNECT_SECONDS`.
    """
    distributed = _distributed(name)
    seconds = _CONNECT_SECONDS
    try:
        _handshake(address, seconds)
        return distributed.Client(address, timeout=seconds)
    except (ValueError, TypeError) as error:
        raise InvalidValueError(
            f"{shown(name)} {address!r} is not a Dask scheduler's address ({error}); one looks like tcp://10.0.0.5:8786"
        ) from None
    except (OSError, TimeoutError) as error:
        raise InvalidValueError(
            f"{shown(name)} {address!r}: no Dask scheduler answered there within {seconds:g} s ({error})"
        ) from None


def _handshake(address: str, seconds: float) -> None:
    """Connect to ``address`` and ask it who it is, in at most ``seconds`` for each; raise what went wrong.

    It runs on an event loop of its own in a thread of its own (the caller's thread may run a loop already,
    as a notebook's does), which every step's limit ends in time.
    """
    import asyncio

    from distributed.comm import connect as open_comm

    async def ask() -> None:
        # open_comm gives up connecting after ``seconds`` (OSError), but waits for the handshake unbounded.
        comm = await asyncio.wait_for(open_comm(address, timeout=seconds), seconds + _HANDSHAKE_SECONDS)
        try:
            await asyncio.wait_for(comm.write({"op": "identity", "reply": True}), seconds)
            try:
                await asyncio.wait_for(comm.read(), seconds)
            except asyncio.TimeoutError:
                raise TimeoutError(f"it accepted the connection but did not answer for {seconds:g} s") from None
        finally:
            comm.abort()

    outcome: list[BaseException | None] = []

    def run() -> None:
        try:
            asyncio.run(ask())
            outcome.append(None)
        except BaseException as error:  # noqa: BLE001 - handed to the caller's thread
            outcome.append(error)

    thread = threading.Thread(target=run, name="rmdijkstra-scheduler-handshake", daemon=True)
    thread.start()
    limit = 3 * seconds + _HANDSHAKE_SECONDS + _PROBE_SLACK_SECONDS  # connection, request and answer
    thread.join(limit)
    if not outcome:
        raise TimeoutError(f"the handshake did not end within {limit:g} s")
    if isinstance(outcome[0], asyncio.TimeoutError) and not str(outcome[0]):
        raise TimeoutError("it accepted the connection, then sent no Dask handshake") from None
    if outcome[0] is not None:
        raise outcome[0]


def _dask_run(work: _Work, shared: Shipped | None, chunk: Shipped) -> Shipped:
    """A Dask task: one chunk, against the shared object scattered to the worker."""
    return work.run(None if shared is None else shared.value, chunk.value)


def _threads(client, name: str) -> int:
    """The cluster's worker threads, once it has a worker (waiting a little for one to join)."""
    workers = client.scheduler_info()["workers"]
    if not workers:
        try:
            client.wait_for_workers(1, timeout=_WORKER_WAIT_SECONDS)
        except TimeoutError:
            raise InvalidValueError(
                f"{shown(name)}: the Dask cluster at {client.scheduler.address} has no workers "
                f"(waited {_WORKER_WAIT_SECONDS} s); start some with: dask worker "
                f"{client.scheduler.address}"
            ) from None
        workers = client.scheduler_info()["workers"]
    return max(1, sum(worker.get("nthreads", 1) for worker in workers.values()))


def _on_dask(work: _Work, items: list, shared, client, name: str, record) -> None:
    """Run every item on the Dask cluster of ``client`` (a Client, or an address connected to here), telling
    ``record(first, outcomes)`` each chunk's outcomes as it finishes."""
    distributed = _distributed(name)
    own = isinstance(client, str)
    if own:
        client = connect(client, name)
    try:
        chunks = _chunks(items, _threads(client, name))
        sent = _shipped_chunks(chunks)
        remote = (
            client.scatter(Shipped(shared, "what the runs share"), broadcast=True, hash=False)
            if shared is not None
            else None
        )
        # pure=False: every chunk is a task of its own, even where two are equal.
        futures = client.map(_dask_run, [work] * len(sent), [remote] * len(sent), sent, pure=False)
        position = {future.key: index for index, future in enumerate(futures)}
        try:
            for future in distributed.as_completed(futures):
                index = position[future.key]
                try:
                    outcomes = future.result().value
                except Exception as error:  # noqa: BLE001 - the cluster lost the chunk (a worker died): it fails
                    outcomes = _lost(len(chunks[index][1]), error, "Dask task")
                record(chunks[index][0], outcomes, remote=True)
        except BaseException:
            client.cancel(futures)
            raise
    finally:
        if own:
            client.close()
