"""``houseditto collect``: run :func:`explore_scene` over a range of scene seeds, resumably.

Local workers write their own shard (atomic), so a killed run loses at most the scenes in flight; a
rerun skips finished scenes. Executors: ``local`` (a process pool, default both cores) or ``ray`` (the
same tasks on a Ray cluster; ``pip install 'houseditto[ray]'``): each task writes into a scratch
folder of its own node and returns the files, which the driver writes, so the nodes need no shared
disk. A scene that fails, or a task whose worker dies, is recorded under ``failures/`` and skipped,
never fatal.
"""

from __future__ import annotations

import json
import subprocess
import traceback
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

from houseditto.data.exploration import CollectConfig, explore_scene
from houseditto.data.storage import build_manifest, done_seeds, shard_stem, write_manifest, write_shard
from houseditto.errors import HousedittoError
from houseditto.io_utils import atomic_write_json


@dataclass(frozen=True)
class SceneOutcome:
    """What a worker reports for one scene."""

    seed: int
    """The scene's seed."""
    ok: bool
    """Whether its shard was written."""
    message: str = ""
    """A one-line summary, or why it failed."""


def collect_one(root: str, seed: int, cfg: CollectConfig) -> SceneOutcome:
    """Worker entry point: explore one scene and write its shard, or record why it failed."""
    root_p = Path(root)
    try:
        result = explore_scene(seed, cfg)
        summary = write_shard(root_p, seed, result)
        return SceneOutcome(seed, True, f"{summary['positives']} positives, {summary['samples']} samples")
    except Exception as exc:
        return record_failure(root_p, seed, exc)


def record_failure(root: Path, seed: int, exc: Exception) -> SceneOutcome:
    """Write why scene ``seed`` failed to ``root/failures/`` (called inside the ``except``)."""
    atomic_write_json(root / "failures" / f"{shard_stem(seed)}.json",
                      {"seed": seed, "error": f"{exc.__class__.__name__}: {exc}", "traceback": traceback.format_exc()})
    return SceneOutcome(seed, False, f"{exc.__class__.__name__}: {exc}")


def ensure_config(root: Path, config: dict, mismatch: str) -> None:
    """Write ``root/config.json`` for a new folder; for an existing one (a resume) it must equal
    ``config``, else :class:`HousedittoError` (``mismatch`` says what differs)."""
    config = json.loads(json.dumps(config))
    cfg_path = root / "config.json"
    if cfg_path.exists():
        if json.loads(cfg_path.read_text()) != config:
            raise HousedittoError(f"{cfg_path}: {mismatch}; use a new --out folder")
    else:
        root.mkdir(parents=True, exist_ok=True)
        atomic_write_json(cfg_path, config)


def code_version() -> str:
    from houseditto import __version__

    try:
        sha = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, timeout=5,
                             cwd=Path(__file__).parent).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        sha = ""
    return f"{__version__}+{sha}" if sha else __version__


def _local(job: Callable, root: str, seeds: list[int], cfg, workers: int) -> Iterator[SceneOutcome]:
    if workers <= 1:
        for s in seeds:
            yield job(root, s, cfg)
        return
    from concurrent.futures import as_completed
    from concurrent.futures.process import BrokenProcessPool

    from houseditto.workers import worker_pool

    pending = list(seeds)
    while pending:
        with worker_pool(workers) as pool:
            futures = {pool.submit(job, root, s, cfg): s for s in pending}
            try:
                for fut in as_completed(futures):
                    pending.remove(futures[fut])
                    yield fut.result()
            except BrokenProcessPool:  # a worker died (segfault, OOM): record the scenes in flight
                for fut, s in futures.items():
                    if not fut.done() or fut.exception() is not None:
                        if s in pending:
                            pending.remove(s)
                            yield SceneOutcome(s, False, "worker process died")


def on_worker(job: Callable, seed: int, cfg) -> tuple[SceneOutcome, dict[str, bytes]]:
    """Run ``job`` for one scene into a scratch folder of the machine it runs on, and return what it
    wrote (path relative to the dataset → bytes) for the driver to write: a Ray worker on another node
    shares no disk with the driver."""
    import tempfile

    with tempfile.TemporaryDirectory(prefix="hd_scene_") as tmp:
        outcome = job(tmp, seed, cfg)
        files = {p.relative_to(tmp).as_posix(): p.read_bytes() for p in sorted(Path(tmp).rglob("*")) if p.is_file()}
    return outcome, files


def _ray(job: Callable, root: str, seeds: list[int], cfg, workers: int) -> Iterator[SceneOutcome]:
    """The scenes as Ray tasks (:func:`on_worker`); the driver writes every file they return under
    ``root`` (atomically), and a task that dies (its worker crashed, its node left) is recorded under
    ``failures/`` like a scene that raised, and the run goes on."""
    try:
        import ray
    except ImportError:
        raise HousedittoError("the Ray executor needs the 'ray' extra: pip install 'houseditto[ray]'") from None
    from houseditto.io_utils import atomic_write_bytes

    if not ray.is_initialized():
        ray.init(ignore_reinit_error=True, log_to_driver=False)
    task = ray.remote(max_retries=0)(on_worker)
    refs = {task.remote(job, s, cfg): s for s in seeds}
    while refs:
        (ready,), _ = ray.wait(list(refs), num_returns=1)
        seed = refs.pop(ready)
        try:
            outcome, files = ray.get(ready)
        except Exception as exc:  # the task died, not the scene: record and go on
            yield record_failure(Path(root), seed, exc)
            continue
        for rel, data in files.items():
            atomic_write_bytes(Path(root) / rel, data)
        yield outcome


EXECUTORS: dict[str, Callable[..., Iterator[SceneOutcome]]] = {"local": _local, "ray": _ray}


def run_scenes(job: Callable, root: Path, seeds: list[int], cfg, workers: int, desc: str, progress: bool,
               executor: str = "local") -> None:
    """Run ``job(root, seed, cfg) -> SceneOutcome`` for every seed whose shard ``root`` lacks (a
    resume skips finished scenes), with a progress bar; failures are reported, never fatal."""
    from tqdm import tqdm

    from houseditto.logs import log

    if executor not in EXECUTORS:
        raise HousedittoError(f"unknown executor {executor!r}; choose from {', '.join(EXECUTORS)}")
    for stale in (root / "shards").glob(".*.tmp"):  # half-written by a killed run (atomic writes' temp files)
        stale.unlink(missing_ok=True)
    todo = [s for s in seeds if s not in done_seeds(root)]
    bar = tqdm(total=len(seeds), initial=len(seeds) - len(todo), desc=desc, unit="scene", disable=not progress)
    failed = 0
    for outcome in EXECUTORS[executor](job, str(root), todo, cfg, workers):
        failed += not outcome.ok
        bar.set_postfix(failed=failed)
        if not outcome.ok:
            log.warning("scene %d skipped: %s", outcome.seed, outcome.message)
        bar.update(1)
    bar.close()


def collect(out: str | Path, split: str, seeds: list[int], cfg: CollectConfig | None = None,
            executor: str = "local", workers: int = 2, progress: bool = True) -> dict:
    """Collect ``seeds`` (already split-offset scene seeds) into ``out``; returns the manifest. Seeds of
    the sealed test split are refused (:func:`houseditto.assets.splits.check_not_sealed`)."""
    from houseditto.assets.splits import check_not_sealed

    check_not_sealed(seeds, f"collect {out}")
    cfg = CollectConfig() if cfg is None else cfg
    root = Path(out)
    ensure_config(root, {"split": split, "collect": cfg.to_dict()},
                  "this dataset was collected with another split or config")
    run_scenes(collect_one, root, seeds, cfg, workers, f"collect {split}", progress, executor)
    manifest = build_manifest(root, cfg.to_dict(), split, seeds, code_version())
    write_manifest(root, manifest)
    return manifest
