"""How many threads the numerical libraries of a houseditto process use: one each, by default.

NumPy's and SciPy's OpenBLAS start a thread per core for every matrix product, and torch one per
core for every kernel. The package's operations are many and small — a 320 × 240 view's (N, 4) ×
(4, 4) back-projection, batched 3 × 3 SVDs, one farthest-point-sampling step over 32 × 1,024
points — so the hand-off costs more than it saves, and on a machine whose cores another process
keeps busy (a second benchmark worker, a training) it is ruinous: with two threads on a busy 2-core
machine that back-projection took 23 ms instead of 0.3 ms, and a batched (1,024, 3) × (3, 1)
product 20–80× longer than on one thread. :func:`limit_threads` sets both libraries' pools;
every worker process (:func:`~houseditto.workers.worker_pool`) and every command calls it.
"""

from __future__ import annotations


def limit_threads(torch_threads: int = 1) -> None:
    """OpenBLAS (NumPy's and SciPy's) to one thread, torch's intra-op pool to ``torch_threads``: set
    now when torch is loaded, else through ``OMP_NUM_THREADS``, which torch reads when it loads (so a
    command that never needs torch does not pay its import)."""
    import os
    import sys

    from threadpoolctl import threadpool_limits

    threadpool_limits(1, user_api="blas")
    n = max(1, int(torch_threads))
    if "torch" in sys.modules:
        sys.modules["torch"].set_num_threads(n)
    else:
        os.environ["OMP_NUM_THREADS"] = str(n)
