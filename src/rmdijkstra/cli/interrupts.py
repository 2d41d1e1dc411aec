"""How the command line stops: SIGTERM as an exception (as Ctrl-C is), and what an interruption kept.

A command that is interrupted prints or keeps what had finished, and sets ``kept`` on the
:class:`KeyboardInterrupt` (or :class:`~rmdijkstra.errors.Interrupted`) to say so; the entry point
prints it as its one line and exits with 128 + the signal's number (130 for Ctrl-C, 143 for SIGTERM).
"""

from __future__ import annotations

import contextlib
import signal
import threading

from ..errors import Terminated

__all__ = ["sigterm_raises", "after_the_results"]


@contextlib.contextmanager
def sigterm_raises():
    """Within the block, SIGTERM raises :class:`~rmdijkstra.errors.Terminated` in the main thread, so that a
    command's cleanup runs and what finished is printed or kept, as for Ctrl-C.

    Signal handlers belong to the whole process, so this is done only by the command line, only from the
    main thread (elsewhere the block runs unchanged), and the previous handler is restored afterwards.
    Yields a dict whose ``"sigterm"`` says whether the signal came.
    """
    received = {"sigterm": False}
    if not hasattr(signal, "SIGTERM") or threading.current_thread() is not threading.main_thread():
        yield received
        return

    def handler(signum, frame):
        if not received["sigterm"]:  # once: a second SIGTERM must not cut the cleanup short
            received["sigterm"] = True
            raise Terminated()

    previous = signal.signal(signal.SIGTERM, handler)
    # A SIGTERM to the whole group ends the workers too, and the process pool's manager thread may fail on
    # their closed pipes, before or after the signal reaches this process: its traceback would follow the
    # one-line message. Threads' exceptions are held until the block ends, and dropped if it was terminated.
    held: list[threading.ExceptHookArgs] = []
    previous_hook = threading.excepthook
    threading.excepthook = held.append
    try:
        yield received
    finally:
        # None: a handler not installed from Python, which cannot be reinstated; the default is the closest.
        signal.signal(signal.SIGTERM, signal.SIG_DFL if previous is None else previous)
        threading.excepthook = previous_hook
        if not received["sigterm"]:
            for exception in held:
                previous_hook(exception)


@contextlib.contextmanager
def after_the_results(files: str):
    """Within the block, the results are printed already: an interruption says so, and that ``files`` (what
    the block writes) may not be complete."""
    try:
        yield
    except KeyboardInterrupt as stop:
        # The command line's last line says what was kept (main reads it): any exception may carry it.
        stop.kept = f"the results are printed above, but {files} may not be complete"  # type: ignore[attr-defined]
        raise
