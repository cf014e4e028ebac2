"""Local worker processes that die with the process that started them.

A ``spawn`` worker of :class:`concurrent.futures.ProcessPoolExecutor` outlives its parent when the
parent is killed (``SIGKILL``, an out-of-memory kill, a closed terminal): it finishes its job and
goes on writing results nobody reads — into files a restarted job is writing too. Every pool of the
package (:func:`worker_pool`) starts its workers with :func:`start_worker`: single-threaded
(:func:`~houseditto.threads.limit_threads`: the workers share the cores), with a watcher thread that
ends the worker within ``PARENT_POLL_S`` of the parent's death.
"""

from __future__ import annotations

import os
import threading
import time

PARENT_POLL_S = 1.0
"""How often (s) a worker checks that its parent is still alive."""


def worker_pool(workers: int):
    """A ``spawn`` :class:`~concurrent.futures.ProcessPoolExecutor` of ``workers`` processes, each
    ending itself when this process dies (module docstring)."""
    from concurrent.futures import ProcessPoolExecutor
    from multiprocessing import get_context

    return ProcessPoolExecutor(workers, mp_context=get_context("spawn"), initializer=start_worker,
                               initargs=(os.getpid(),))


def start_worker(parent_pid: int) -> None:
    """Worker initializer: one thread per numerical library, and a daemon thread that ends this
    process once ``parent_pid`` is gone (the worker is then re-parented, so its parent id changes)."""
    from houseditto.threads import limit_threads

    limit_threads(1)

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(PARENT_POLL_S)
        os._exit(1)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()
