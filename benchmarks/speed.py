"""The speed report: every stage of ``houseditto run`` on the demo apartment, and our PointNet++ layers
against a straightforward implementation, side by side in one run.

    python benchmarks/speed.py --out results/speed
    python benchmarks/speed.py --out results/speed --report-only    # speed.md from the two files below

Writes ``OUT/stages.md`` / ``.json`` (:mod:`houseditto.speed`, the same as ``houseditto bench``),
``OUT/pointnet.json`` (:mod:`benchmarks.pointnet_speed`) and ``OUT/speed.md`` with both tables, the
commit and the machine. Timings are wall clock on whatever else the machine runs: compare ratios
measured in one run, not seconds across runs.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
from pathlib import Path

from houseditto.eval.provenance import git_commit
from houseditto.io_utils import atomic_write_text
from houseditto.speed import stage_report

sys.path.insert(0, str(Path(__file__).parent))
import pointnet_speed


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/speed")
    ap.add_argument("--scene", default=None, help="scene.json (default: the demo apartment)")
    ap.add_argument("--repeats", type=int, default=5, help="PointNet++ timings: repeats per size")
    ap.add_argument("--threads", type=int, default=2,
                    help="threads of the timed run (default 2, as `houseditto run` on the 2-core machine)")
    ap.add_argument("--report-only", action="store_true",
                    help="rebuild OUT/speed.md from OUT/stages.md and OUT/pointnet.json (nothing timed)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    if args.report_only:
        stages = (out / "stages.md").read_text().rstrip("\n")
    else:
        stages = stage_report(args.scene, out, args.threads)
        pointnet_speed.main(["--out", str(out / "pointnet.json"), "--repeats", str(args.repeats)])
    pointnet = json.loads((out / "pointnet.json").read_text())
    pn = pointnet["rows"]
    commit = json.loads((out / "stages.json").read_text()).get("commit", "") if args.report_only else git_commit()
    lines = [f"# Speed (commit {commit[:10]}, {platform.machine()}, {platform.python_version()}; the run's "
             "threads in its title, the PointNet++ comparison on 1)", "",
             "Regenerate: `python benchmarks/speed.py --out results/speed` (the run alone: "
             "`houseditto bench --threads 2`).", "", stages, "",
             "### PointNet++: ours against the straightforward implementation (`benchmarks/pointnet_speed.py`, "
             f"commit {(pointnet.get('commit') or 'not recorded')[:10]})", "",
             "| points | max abs difference | inference: ours / straightforward (s) | ratio | training step: ours / "
             "straightforward (s) | ratio |", "|---|---|---|---|---|---|"]
    for r in pn:
        i, t = r["inference"], r["training step"]
        lines.append(f"| {r['points']} | {r['max_abs_difference']:.1e} | "
                     f"{i['ours_s']:.3f} / {i['straightforward_s']:.3f} | {i['ratio']:.2f}× | "
                     f"{t['ours_s']:.3f} / {t['straightforward_s']:.3f} | {t['ratio']:.2f}× |")
    atomic_write_text(out / "speed.md", "\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
