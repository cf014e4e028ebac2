"""One thread per numerical library in every worker and command (houseditto.threads)."""

from __future__ import annotations

import os
import subprocess
import sys


def _blas_threads() -> list[int]:
    from threadpoolctl import threadpool_info

    return [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]


def _worker_threads() -> tuple[list[int], int]:
    import numpy  # noqa: F401  (load OpenBLAS as a worker's jobs do)
    import torch

    return _blas_threads(), torch.get_num_threads()


def test_pool_workers_compute_single_threaded():
    from houseditto.workers import worker_pool

    with worker_pool(1) as pool:
        blas, torch_threads = pool.submit(_worker_threads).result(timeout=120)
    assert blas and set(blas) == {1} and torch_threads == 1


def test_limit_threads_before_torch_loads_reaches_torch_when_it_does():
    code = ("import sys; from houseditto.threads import limit_threads; limit_threads(1); "
            "assert 'torch' not in sys.modules; import torch; print(torch.get_num_threads())")
    env = {k: v for k, v in os.environ.items() if k != "OMP_NUM_THREADS"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "1"


def test_run_threads_must_be_a_positive_integer(tmp_path):
    for bad in ("0", "-2", "two"):
        out = subprocess.run([sys.executable, "-m", "houseditto.cli", "run", "--threads", bad, "--out",
                              str(tmp_path / "o")], capture_output=True, text=True, timeout=120)
        assert out.returncode == 2 and "--threads" in out.stderr and "Traceback" not in out.stderr
        assert not (tmp_path / "o").exists()
