"""Where the benchmark's scenes are evaluated: in this process, a local process pool, or a Ray cluster.

Every executor runs the same function on the same arguments and each scene is evaluated from its own
seeds, so the per-scene results do not depend on the executor (a test compares Ray and the local pool).
A worker (pool process or Ray task) computes with one torch thread, so that workers do not
oversubscribe the cores; the in-process executor keeps torch's thread setting.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

from houseditto.errors import HousedittoError

EXECUTORS = ("local", "ray")


@dataclass(frozen=True)
class ExecutorConfig:
    """How scenes are spread over processes or machines."""

    name: str = "local"
    """``local`` (``workers`` > 1: that many worker processes on this machine; 1: in this process) or ``ray``."""
    workers: int = 2
    """Local: scenes evaluated at once, one process each. Ray: at most this many scenes in flight (0: no cap)."""
    ray_address: str | None = None
    """Ray: the cluster to join (e.g. ``ray://head:10001`` or ``auto``); ``None`` starts a local Ray instance."""
    ray_cpus: float = 1.0
    """Ray: CPUs reserved per scene task (the cluster runs as many scenes at once as its CPUs allow)."""
    ray_memory_gb: float = 0.0
    """Ray: memory reserved per scene task (GiB; 0: no reservation)."""


def run_jobs(fn: Callable, jobs: list[tuple], cfg: ExecutorConfig) -> Iterator[tuple[int, dict]]:
    """Yield ``(k, fn(*jobs[k], one_thread))`` for every job as it finishes (any order)."""
    if cfg.name not in EXECUTORS:
        raise HousedittoError(f"unknown executor {cfg.name!r}; choose from {', '.join(EXECUTORS)}")
    if not jobs:
        return
    if cfg.name == "ray":
        yield from _ray(fn, jobs, cfg)
    elif cfg.workers > 1:
        yield from _pool(fn, jobs, cfg.workers)
    else:
        for k, args in enumerate(jobs):
            yield k, fn(*args, False)


def _pool(fn: Callable, jobs: list[tuple], workers: int) -> Iterator[tuple[int, dict]]:
    from concurrent.futures import as_completed

    from houseditto.workers import worker_pool

    with worker_pool(min(workers, len(jobs))) as pool:
        futures = {pool.submit(fn, *args, True): k for k, args in enumerate(jobs)}
        for fut in as_completed(futures):
            yield futures[fut], fut.result()


def _ray(fn: Callable, jobs: list[tuple], cfg: ExecutorConfig) -> Iterator[tuple[int, dict]]:
    try:
        import ray
    except ImportError:
        raise HousedittoError("the Ray executor needs the 'ray' extra: pip install 'houseditto[ray]'") from None
    if not ray.is_initialized():
        ray.init(address=cfg.ray_address, ignore_reinit_error=True, log_to_driver=False, include_dashboard=False)
    options = {"num_cpus": cfg.ray_cpus, "max_retries": 0}
    if cfg.ray_memory_gb > 0:
        options["memory"] = int(cfg.ray_memory_gb * 2**30)
    task = ray.remote(fn).options(**options)
    pending = list(enumerate(jobs))
    in_flight: dict = {}
    cap = cfg.workers if cfg.workers > 0 else len(jobs)
    while pending or in_flight:
        while pending and len(in_flight) < cap:
            k, args = pending.pop(0)
            in_flight[task.remote(*args, True)] = k
        ready, _ = ray.wait(list(in_flight), num_returns=1)
        k = in_flight.pop(ready[0])
        yield k, ray.get(ready[0])
