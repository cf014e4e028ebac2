"""The speed report: time the demo run and our PointNet++ layers against a straightforward
implementation (side by side in one run), then rebuild ``speed.md`` from every speed record.

    python benchmarks/speed.py --out results/speed
    python benchmarks/speed.py --out results/speed --all --eval-scene VAL_0   # every record (about 1.5 h)
    python benchmarks/speed.py --out results/speed --report-only              # speed.md alone, nothing timed

Writes ``OUT/stages.md`` / ``.json`` (:mod:`houseditto.speed`, the same as ``houseditto bench``) and
``OUT/pointnet.json`` (:mod:`benchmarks.pointnet_speed`); ``--all`` also the geometric stage's records
(:mod:`benchmarks.geometry_speed`, exact and through the default sensor model), the scaling curves
(:mod:`benchmarks.scaling`) and one val scene's evaluation profile (:mod:`benchmarks.eval_speed`), one
after the other. ``OUT/speed.md`` is :mod:`benchmarks.speed_report`. Timings are wall clock on
whatever else the machine runs: compare ratios measured in one run, not seconds across runs.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from houseditto.speed import stage_report

sys.path.insert(0, str(Path(__file__).parent))
import eval_speed
import geometry_speed
import pointnet_speed
import scaling
import speed_report


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/speed")
    ap.add_argument("--scene", default=None, help="scene.json of the timed run (default: the demo apartment)")
    ap.add_argument("--repeats", type=int, default=5, help="PointNet++ timings: repeats per size")
    ap.add_argument("--threads", type=int, default=2,
                    help="threads of the timed run (default 2, as `houseditto run` on the 2-core machine)")
    ap.add_argument("--all", action="store_true", help="also the geometric stage, scaling and evaluation records")
    ap.add_argument("--eval-scene", default=None,
                    help="with --all: the scene folder whose evaluation is profiled (val apartment 0: "
                         "`houseditto scene --split val --seed 0 --out DIR`)")
    ap.add_argument("--report-only", action="store_true", help="rebuild OUT/speed.md from the records (nothing timed)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    if args.all and not args.eval_scene:
        ap.error("--all needs --eval-scene")
    if not args.report_only:
        stage_report(args.scene, out, args.threads)
        pointnet_speed.main(["--out", str(out / "pointnet.json"), "--repeats", str(args.repeats)])
    if args.all and not args.report_only:
        geometry_speed.main(["--scenes", "12", "--parts", "6", "--out", str(out / "geometry.json")])
        geometry_speed.main(["--scenes", "12", "--parts", "6", "--noise", "default",
                             "--cache", "data/geometry_speed_noisy.npz", "--out", str(out / "geometry_noisy.json")])
        scaling.main(["--out", str(out / "scaling")])
        eval_speed.main(["--scene", args.eval_scene, "--out", str(out / "eval")])
    return speed_report.main(["--out", str(out)])


if __name__ == "__main__":
    raise SystemExit(main())
