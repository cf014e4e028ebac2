"""How many threads the numerical libraries of a houseditto process use: one each, by default.

NumPy's and SciPy's OpenBLAS start a thread per core for every matrix product, and torch one per
core for every kernel. The package's operations are many and small — a 320 × 240 view's (N, 4) ×
(4, 4) back-projection, batched 3 × 3 SVDs, one farthest-point-sampling step over 32 × 1,024
points — so the hand-off costs more than it saves, and on a machine whose cores another process
keeps busy (a second benchmark worker, a training) it is ruinous: with two threads on a busy 2-core
machine that back-projection took 23 ms instead of 0.3 ms, and a batched (1,024, 3) × (3, 1)
product 20–80× longer than on one thread. :func:`limit_threads` sets both libraries' pools;
every worker process (:func:`~houseditto.workers.worker_pool`) and every command calls it.

A process that has the machine to itself (``houseditto run``) may use more threads where the pieces
are large (:func:`limit_threads` with ``threads`` > 1): torch's kernels, and the geometric stage's
candidate fits (:func:`compute_threads`), which run side by side — their k-d tree queries and array
operations release the GIL — and give the same answers as one after the other; its robot renders a
look's views in as many helper processes beside it (:mod:`houseditto.sim.side_render`: PyBullet holds
the GIL while it renders), with the same pixels. OpenBLAS stays on one.
"""

from __future__ import annotations

_compute_threads = 1


def limit_threads(threads: int = 1) -> None:
    """OpenBLAS (NumPy's and SciPy's) to one thread; torch's intra-op pool and the package's own
    (:func:`compute_threads`) to ``threads``. Torch's is set now when torch is loaded, else through
    ``OMP_NUM_THREADS``, which torch reads when it loads (so a command that never needs torch does not
    pay its import)."""
    import os
    import sys

    from threadpoolctl import threadpool_limits

    global _compute_threads
    threadpool_limits(1, user_api="blas")
    n = max(1, int(threads))
    _compute_threads = n
    if "torch" in sys.modules:
        sys.modules["torch"].set_num_threads(n)
    else:
        os.environ["OMP_NUM_THREADS"] = str(n)


def compute_threads() -> int:
    """How many threads the package's own independent pieces of work may run on (the last
    :func:`limit_threads`; 1 in a process that never called it)."""
    return _compute_threads


def available_cores() -> int:
    """The cores this process may run on (its CPU affinity, else the machine's count)."""
    import os

    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1
