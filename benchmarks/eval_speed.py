"""Where the time of ``houseditto eval`` goes: one scene's evaluation with every stage timed.

    python benchmarks/eval_speed.py --scene /path/to/scene_folder --out results/speed/eval
    python benchmarks/eval_speed.py --scene ... --out ... --no-baselines     # ours' loop alone

The scene is evaluated exactly as one worker of ``houseditto eval`` does it (:func:`~houseditto.eval.
benchmark.evaluate_scene`, one thread), with the stages of :data:`houseditto.speed.STAGES` and the
evaluation's own (each loop, the precision-at-N pulls, Table II) timed by :class:`~houseditto.speed.
StageTimer`. Writes ``OUT/eval_stages.md`` and ``OUT/eval_stages.json`` (rows, the scene, its tries
per loop, the commit). ``--records DIR`` adds what a whole split costs from the ``seconds`` its
per-scene files recorded (``DIR/*.json``, e.g. ``results/test/benchmark_scenes``): their sum, and that
sum over the workers, the wall time of ``houseditto eval`` when the scenes keep every worker busy.
"""

from __future__ import annotations

import argparse
import json
import platform
from pathlib import Path

from houseditto.eval.provenance import git_commit
from houseditto.io_utils import atomic_write_json, atomic_write_text
from houseditto.speed import STAGES, StageTimer, markdown

EVAL_STAGES: tuple[tuple[str, str], ...] = (
    ("evaluate scene", "houseditto.eval.benchmark:evaluate_scene"),
    ("hotspot lists", "houseditto.eval.benchmark:_hotspots"),
    ("loop", "houseditto.eval.benchmark:_run_loop"),
    ("try", "houseditto.pipeline.loop.trial:try_hotspot"),
    ("precision-at-N pulls", "houseditto.eval.recording:hotspot_pulls"),
    ("table II", "houseditto.eval.benchmark:_table2"),
)
"""The evaluation's own stages, timed beside :data:`houseditto.speed.STAGES` (less ``run`` and ``export``)."""


def profile_scene(scene, cfg) -> tuple[list[dict], dict]:
    """``scene`` evaluated with the :class:`~houseditto.eval.benchmark.BenchmarkConfig` ``cfg`` on one
    thread, every stage timed: the rows (:meth:`~houseditto.speed.StageTimer.rows`) and its result."""
    from houseditto.threads import limit_threads

    limit_threads(1)
    stages = EVAL_STAGES + tuple(s for s in STAGES if s[0] not in ("run", "export"))
    with StageTimer(stages) as timer:
        import houseditto.eval.benchmark as bench  # the wrapped evaluate_scene, looked up inside
        result = bench.evaluate_scene(scene, cfg)
    return timer.rows(), result


def split_seconds(records: Path) -> list[float]:
    """The evaluation seconds every per-scene file in ``records`` recorded."""
    return [json.loads(f.read_text())["seconds"] for f in sorted(records.glob("*.json"))]


def split_cost(records: Path, workers: int) -> dict:
    """The recorded seconds of every per-scene file in ``records``: count, sum, and sum / ``workers``."""
    seconds = split_seconds(records)
    total = sum(seconds)
    return {"scenes": len(seconds), "sum_s": total, "workers": workers, "wall_s_if_balanced": total / workers}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", required=True, help="a scene folder (scene.json) or file")
    ap.add_argument("--out", default="results/speed/eval")
    ap.add_argument("--no-baselines", action="store_true", help="ours' loop alone, as `houseditto eval --no-baselines`")
    ap.add_argument("--records", default=None, help="a benchmark_scenes folder: add the split's recorded cost")
    ap.add_argument("--workers", type=int, default=2, help="workers the split's cost is divided over (default 2)")
    args = ap.parse_args(argv)
    from houseditto.eval.benchmark import BenchmarkConfig

    rows, result = profile_scene(args.scene, BenchmarkConfig(baselines=not args.no_baselines))
    tries = {k: v["tried"] for k, v in result["loops"].items()}
    title = (f"`houseditto eval` on one scene ({result['scene']}, {len(result['parts'])} parts): "
             f"{rows[0]['seconds']:.0f} s on 1 thread; tries per loop {tries} ({platform.machine()})")
    lines = [markdown(rows, title)]
    doc = {"commit": git_commit(), "title": title, "scene": result["scene"], "tries": tries, "rows": rows}
    if args.records:
        doc["split"] = cost = split_cost(Path(args.records), args.workers)
        lines.append(f"The split in `{args.records}`: {cost['scenes']} scenes, {cost['sum_s'] / 60:.1f} min of "
                     f"evaluation in all, {cost['wall_s_if_balanced'] / 60:.1f} min over {args.workers} workers.\n")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "eval_stages.md", "\n".join(lines))
    atomic_write_json(out / "eval_stages.json", doc)
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
