"""Where the time goes: every stage of ``houseditto run`` timed on one scene (``houseditto bench``).

Each stage is a function or method of the package (:data:`STAGES`); for one run it is wrapped (every
reference to it in the loaded modules replaced) by a timer that adds its wall time to the path of
stages active when it was called, so ``renders`` under ``scan`` and ``renders`` under ``observe`` are
told apart, and a stage's time includes its children's. No profiler runs: the wrappers cost a few
microseconds a call. The table gives each path's total seconds, calls, milliseconds per call and share
of the whole run (wall clock, 1 thread unless told: :func:`~houseditto.threads.limit_threads`).
"""

from __future__ import annotations

import functools
import importlib
import sys
import time
from collections import defaultdict
from pathlib import Path

STAGES: tuple[tuple[str, str], ...] = (
    ("run", "houseditto.app:run_scene"),
    ("scene build", "houseditto.sim.world:PyBulletWorld.__init__"),
    ("scan", "houseditto.sim.robot:SimRobot.scan"),
    ("renders side by side", "houseditto.sim.side_render:SideRenderer.render"),
    ("renders", "houseditto.sim.camera:render"),
    ("back-projection", "houseditto.sim.camera:backproject"),
    ("fusion", "houseditto.sim.camera:fuse"),
    ("affordance map", "houseditto.pipeline.affordance_map:predict_affordance"),
    ("network", "houseditto.models.affordance:AffordanceNet.forward"),
    ("NMS", "houseditto.pipeline.hotspots:find_hotspots"),
    ("verifier", "houseditto.pipeline.verifier:verifier_features"),
    ("windows", "houseditto.pipeline.verifier:ScanWindows.__call__"),
    ("coverage tiles", "houseditto.pipeline.loop.coverage:coverage_tiles"),
    ("interaction", "houseditto.pipeline.loop.explore:explore_hotspots"),
    ("observe", "houseditto.sim.robot:SimRobot.observe"),
    ("pull physics", "houseditto.sim.robot:SimRobot.pull"),
    ("estimate", "houseditto.pipeline.articulation:ArticulationEstimator.estimate"),
    ("network", "houseditto.models.articulation:ArticulationNet.forward"),
    ("geometric stage", "houseditto.pipeline.geometric.acceptance:refine_with_geometry"),
    ("fit", "houseditto.pipeline.geometric.fit:fit_moving_part"),
    ("segmentation", "houseditto.pipeline.geometric.segmentation:part_segmentation"),
    ("re-ranking", "houseditto.pipeline.loop.adaptation:OutcomeRanker.scores"),
    ("merging", "houseditto.pipeline.loop.partbook:PartBook.add"),
    ("consolidation", "houseditto.pipeline.loop.partbook:PartBook.consolidated"),
    ("reset", "houseditto.sim.robot:SimRobot.reset"),
    ("export", "houseditto.app:export_all"),
)
"""(name, ``module:qualname``) of every timed stage."""


class StageTimer:
    """Wraps :data:`STAGES` while active (a context manager); ``totals`` maps a stage path (tuple of
    names) to [seconds, calls]."""

    def __init__(self, stages=STAGES):
        self.stages = stages
        self.totals: dict[tuple, list] = defaultdict(lambda: [0.0, 0])
        self._stack: list[str] = []
        self._undo: list[tuple] = []

    def _wrap(self, name: str, fn):
        @functools.wraps(fn)
        def timed(*args, **kwargs):
            self._stack.append(name)
            path = tuple(self._stack)
            t = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                entry = self.totals[path]
                entry[0] += time.perf_counter() - t
                entry[1] += 1
                self._stack.pop()
        return timed

    def __enter__(self) -> StageTimer:
        for name, target in self.stages:
            module_name, qual = target.split(":")
            owner = importlib.import_module(module_name)
            *outer, attr = qual.split(".")
            for part in outer:
                owner = getattr(owner, part)
            original = getattr(owner, attr)
            wrapped = self._wrap(name, original)
            self._replace(owner, attr, original, wrapped)
            if not outer:  # a function: also every `from module import fn` binding
                for mod in list(sys.modules.values()):
                    if getattr(mod, "__name__", "").startswith("houseditto") and mod is not owner \
                            and getattr(mod, attr, None) is original:
                        self._replace(mod, attr, original, wrapped)
        return self

    def _replace(self, owner, attr, original, wrapped) -> None:
        setattr(owner, attr, wrapped)
        self._undo.append((owner, attr, original))

    def __exit__(self, *exc) -> None:
        for owner, attr, original in reversed(self._undo):
            setattr(owner, attr, original)
        self._undo.clear()

    def rows(self) -> list[dict]:
        """One row per stage path, depth-first in call order, with its share of the whole run."""
        whole = max((s for p, (s, _) in self.totals.items() if len(p) == 1), default=0.0) or 1.0
        children = defaultdict(list)
        for path in self.totals:
            children[path[:-1]].append(path)
        out = []

        def walk(parent):
            for path in sorted(children[parent], key=lambda p: -self.totals[p][0]):
                seconds, calls = self.totals[path]
                out.append({"stage": " / ".join(path), "depth": len(path) - 1, "seconds": seconds, "calls": calls,
                            "ms_per_call": 1000 * seconds / calls, "share": seconds / whole})
                walk(path)
        walk(())
        return out


def markdown(rows: list[dict], title: str) -> str:
    lines = [f"### {title}", "", "| stage | seconds | calls | ms per call | share of the run |",
             "|---|---|---|---|---|"]
    for r in rows:
        name = "&nbsp;&nbsp;" * r["depth"] + r["stage"].rsplit(" / ", 1)[-1]
        lines.append(f"| {name} | {r['seconds']:.2f} | {r['calls']} | {r['ms_per_call']:.1f} | "
                     f"{100 * r['share']:.1f}% |")
    return "\n".join(lines) + "\n"


def profile_run(scene: str | Path | None, out_dir: str | Path, cfg=None, threads: int = 1) -> tuple[list[dict], dict]:
    """Run the system once on ``scene`` (None: the default scene) with every stage timed, on ``threads``
    threads (:func:`~houseditto.threads.limit_threads`); the rows (:meth:`StageTimer.rows`) and the
    run's summary."""
    from houseditto import app
    from houseditto.threads import limit_threads

    limit_threads(threads)
    with StageTimer() as timer:  # app.run_scene looked up inside: the wrapped one
        summary = app.run_scene(scene, out_dir, cfg or app.DEFAULT, progress=False)
    return timer.rows(), summary


def stage_report(scene: str | Path | None, out: str | Path, threads: int = 1) -> str:
    """Profile one run of ``scene`` (:func:`profile_run`, its outputs in a temporary folder) and write
    ``out/stages.md`` and ``out/stages.json`` (rows, headline, stats, commit); returns the markdown."""
    import platform
    import tempfile

    from houseditto.eval.provenance import git_commit
    from houseditto.io_utils import atomic_write_json, atomic_write_text

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="hd_bench_") as tmp:
        rows, summary = profile_run(scene, tmp, threads=threads)
    st, head = summary["stats"], summary["headline"]
    title = (f"`houseditto run` on {scene or 'the demo apartment'}: {rows[0]['seconds']:.1f} s, "
             f"{head['parts found']} parts found, {st['hotspots_tried']} tries, {st['pulls']} pulls "
             f"({platform.machine()}, {threads} thread(s))")
    text = markdown(rows, title)
    atomic_write_text(out / "stages.md", text)
    atomic_write_json(out / "stages.json", {"commit": git_commit(), "title": title, "rows": rows,
                                            "headline": head, "stats": st})
    return text
