"""Sensor-noise study: the whole system under each kind of sensor error, against the noiseless run.

    python benchmarks/noise.py --scenes-dir VALSET --scenes-dir VALAPTS --out results/noise

For every scene folder under each ``--scenes-dir`` and every condition of :data:`CONDITIONS` (a
:class:`~houseditto.sim.camera.SensorNoise` applied to every render of the scan and of every
observation; the system itself is the shipped one and knows nothing of it): ``houseditto run``'s loop
(:func:`houseditto.app.run_scene`), scored against the scene's joints. One JSON per (condition, scene)
under ``OUT/scenes/CONDITION/``, stamped with a digest of the system and the condition (a rerun skips
what is done with the same digest; ``--report-only`` rebuilds the table).

Numbers per condition, pooled over scenes (95% bootstrap intervals over scenes): *parts found* = true
movable parts matched / true parts, and as a fraction of the noiseless run's; revolute and prismatic
axis error (deg, mean and median over matched parts), and the revolute mean as a multiple of the
noiseless one. Targets (issue 20): at σ = 5 mm the revolute axis error ≤ 2× the noiseless one and parts
found ≥ 90% of the noiseless. Written: ``OUT/noise.md``, ``OUT/noise.json``, ``OUT/noise.png``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from houseditto.eval.bootstrap import SceneBootstrap
from houseditto.io_utils import atomic_write_json, atomic_write_text
from houseditto.sim.camera import SensorNoise

CONDITIONS: dict[str, SensorNoise | None] = {
    "none": None,
    "depth 2 mm": SensorNoise(depth_sigma_m=0.002, missing_fraction=0.0, pose_sigma_m=0.0, pose_sigma_deg=0.0),
    "depth 5 mm": SensorNoise(depth_sigma_m=0.005, missing_fraction=0.0, pose_sigma_m=0.0, pose_sigma_deg=0.0),
    "depth 10 mm": SensorNoise(depth_sigma_m=0.010, missing_fraction=0.0, pose_sigma_m=0.0, pose_sigma_deg=0.0),
    "10% dropped": SensorNoise(depth_sigma_m=0.0, missing_fraction=0.10, pose_sigma_m=0.0, pose_sigma_deg=0.0),
    "pose 1 cm / 1°": SensorNoise(depth_sigma_m=0.0, missing_fraction=0.0, pose_sigma_m=0.01, pose_sigma_deg=1.0),
}
"""Each condition's sensor model (depth σ at 1 m range, growing with range²; pixels dropped; camera pose
error σ per axis and in orientation)."""


def _slug(name: str) -> str:
    return "".join(c if c.isalnum() else "-" for c in name).strip("-")


def digest(condition: str) -> str:
    """The shipped system's config digest (weights by content) and the condition's sensor model."""
    import hashlib

    from houseditto.app import DEFAULT
    from houseditto.eval.provenance import config_digest

    return hashlib.sha256(f"{config_digest(DEFAULT)} {CONDITIONS[condition]!r}".encode()).hexdigest()


def run_one(job: tuple[str, str, str]) -> str:
    """Worker: one (condition, scene folder, output file); returns a one-line summary."""
    import tempfile

    import torch

    from houseditto.app import DEFAULT, run_scene

    torch.set_num_threads(1)
    condition, scene, out_file = job
    with tempfile.TemporaryDirectory() as tmp:
        summary = run_scene(scene, tmp, DEFAULT, progress=False, noise=CONDITIONS[condition])
    ev = summary["evaluation"]
    types = [t["joint_type"] for t in ev["truth_parts"]]
    record = {"condition": condition, "digest": digest(condition),
              "scene": f"{Path(scene).parent.name}/{Path(scene).name}",
              "true_parts": ev["true_parts"], "found": len(ev["found"]), "predicted": ev["predicted_parts"],
              "true_revolute": types.count("revolute"), "true_prismatic": types.count("prismatic"),
              "axis_deg": {jt: [r["axis_deg"] for r in ev["rows"] if r["joint_type"] == jt]
                           for jt in ("prismatic", "revolute")},
              "tried": summary["stats"]["hotspots_tried"]}
    atomic_write_json(out_file, record)
    return f"{condition} {record['scene']}: {record['found']}/{record['true_parts']}"


def report(out: Path) -> str:
    """The table from ``out/scenes/*/*.json`` at equal N (the scenes every condition ran)."""
    runs = {c: {p.stem: json.loads(p.read_text()) for p in (out / "scenes" / _slug(c)).glob("*.json")}
            for c in CONDITIONS}
    common = sorted(set.intersection(*(set(r) for r in runs.values()))) if runs else []
    lines = ["| condition | scenes | true parts | parts found | × noiseless | revolute axis° mean / median (N) | "
             "× noiseless | prismatic axis° mean / median (N) |", "|---|---|---|---|---|---|---|---|"]
    table, base = {}, None
    for c in CONDITIONS:
        recs = [runs[c][s] for s in common]
        if not recs:
            continue
        boot = SceneBootstrap(len(recs))
        v, lo, hi = boot.ratio([r["found"] for r in recs], [r["true_parts"] for r in recs])
        rev = [a for r in recs for a in r["axis_deg"]["revolute"]]
        pri = [a for r in recs for a in r["axis_deg"]["prismatic"]]
        row = {"scenes": len(recs), "true_parts": sum(r["true_parts"] for r in recs), "found": v, "found_lo": lo,
               "found_hi": hi, "revolute_mean": float(np.mean(rev)) if rev else float("nan"),
               "revolute_median": float(np.median(rev)) if rev else float("nan"), "revolute_n": len(rev),
               "prismatic_mean": float(np.mean(pri)) if pri else float("nan"),
               "prismatic_median": float(np.median(pri)) if pri else float("nan"), "prismatic_n": len(pri)}
        base = base or row
        row["found_vs_noiseless"] = row["found"] / base["found"] if base["found"] else float("nan")
        row["revolute_vs_noiseless"] = row["revolute_mean"] / base["revolute_mean"]
        table[c] = row
        lines.append(f"| {c} | {row['scenes']} | {row['true_parts']} | {v:.2f} [{lo:.2f}, {hi:.2f}] | "
                     f"{row['found_vs_noiseless']:.2f} | {row['revolute_mean']:.2f} / {row['revolute_median']:.2f} "
                     f"({row['revolute_n']}) | {row['revolute_vs_noiseless']:.2f} | {row['prismatic_mean']:.2f} / "
                     f"{row['prismatic_median']:.2f} ({row['prismatic_n']}) |")
    text = "\n".join(lines)
    atomic_write_text(out / "noise.md", text + "\n")
    atomic_write_json(out / "noise.json", {"scenes": common, "table": table})
    if table:
        _plot(table, out / "noise.png")
    return text


def _plot(table: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(table)
    fig, ax = plt.subplots(figsize=(7, 3.5))
    x = np.arange(len(names))
    ax.bar(x - 0.2, [table[n]["found_vs_noiseless"] for n in names], 0.4, label="parts found × noiseless")
    ax.bar(x + 0.2, [table[n]["revolute_vs_noiseless"] for n in names], 0.4, label="revolute axis error × noiseless")
    ax.axhline(1.0, color="grey", lw=0.8)
    ax.set_xticks(x, names, rotation=20, fontsize=8)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes-dir", action="append", default=[], help="a folder of scene folders (repeatable)")
    ap.add_argument("--out", required=True)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--report-only", action="store_true")
    args = ap.parse_args(argv)
    out = Path(args.out)
    if not args.report_only:
        scenes = [p.parent for d in args.scenes_dir for p in sorted(Path(d).glob("*/scene.json"))]
        if not scenes:
            print(f"{', '.join(args.scenes_dir) or '--scenes-dir'}: no scene folders", file=sys.stderr)
            return 2
        jobs = [(c, str(s), str(out / "scenes" / _slug(c) / f"{s.parent.name}__{s.name}.json"))
                for c in CONDITIONS for s in scenes]
        jobs = [j for j in jobs if not (Path(j[2]).exists()
                                        and json.loads(Path(j[2]).read_text()).get("digest") == digest(j[0]))]
        from tqdm import tqdm

        from houseditto.workers import worker_pool

        with worker_pool(args.workers) as pool:
            for line in tqdm(pool.map(run_one, jobs), total=len(jobs), desc="noise", unit="run"):
                tqdm.write(line)
    print(report(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
