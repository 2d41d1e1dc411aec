"""A helper thread is joined even when an interrupt arrives while it is being started.

``ThreadPoolExecutor.submit`` starts a thread and then records it; an interrupt between the two (a k-NN
helper that, at once, makes the main thread receive Ctrl-C) left a thread that the pool's shutdown never
joined. The submit now holds interrupts until the thread is recorded.
"""

from __future__ import annotations

import signal
import threading
import time

import pytest

from rmdijkstra.roadmap.helpers import HelperThreads

pytestmark = pytest.mark.skipif(not hasattr(signal, "pthread_kill"), reason="needs POSIX signals")

# How long the started helper goes on after it has signalled: long enough to be found running if unjoined.
_RUNS_ON = 0.3


def _interrupt_main_then_work(main: int, finished: list) -> None:
    signal.pthread_kill(main, signal.SIGINT)
    time.sleep(_RUNS_ON)
    finished.append("done")


def test_an_interrupt_sent_as_a_helper_starts_leaves_no_helper_running():
    main, finished = threading.get_ident(), []
    with pytest.raises(KeyboardInterrupt):
        with HelperThreads(2, "rmdijkstra-test-helper") as threads:
            # The interrupt arrives in the submit, once the thread is recorded, or in the wait below.
            threads.results([threads.submit(_interrupt_main_then_work, main, finished)])
    assert finished == ["done"]  # the helper ran to its end before the interrupt left the block
    assert not [t for t in threading.enumerate() if t.name.startswith("rmdijkstra-test-helper")]


def test_the_mask_is_as_before_after_a_submit():
    before = signal.pthread_sigmask(signal.SIG_BLOCK, [])
    with HelperThreads(1, "rmdijkstra-test-mask") as threads:
        assert threads.results([threads.submit(lambda: 7)]) == [7]
    assert signal.pthread_sigmask(signal.SIG_BLOCK, []) == before
