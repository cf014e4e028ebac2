"""Sensor-noise study: the whole system under each kind of sensor error, against the noiseless run.

    python benchmarks/noise.py --scenes-dir VALSET --scenes-dir VALAPTS --out results/noise
    python benchmarks/noise.py --scenes-dir VALSET --scene VALAPTS/val_3 --out results/noise   # a subset
    python benchmarks/noise.py ... --noiseless-records results/generalisation/validation_source/scenes/default

For every scene folder under each ``--scenes-dir`` (and each ``--scene``) and every condition of
:data:`CONDITIONS` (a named sensor model of :data:`houseditto.sim.camera.NOISE_MODELS` applied to
every render of the scan and of every observation, as ``houseditto run --noise NAME`` and ``houseditto
eval --noise NAME`` do; the system itself is the shipped one and knows nothing of it): ``houseditto
run``'s loop (:func:`houseditto.app.run_scene`), scored against the scene's joints. One JSON per
(condition, scene) under ``OUT/scenes/CONDITION/``, stamped with the config digest of the system with
that sensor model (a rerun skips what is done with the same digest; ``--report-only`` rebuilds the
table). Jobs run scene by scene, every condition of a scene before the next scene, so a run stopped
part-way leaves whole scenes to compare at equal N. ``--noiseless-records DIR``: the noiseless
condition of a scene is taken from ``DIR/<scene folder name>.json``, a record of
``benchmarks/generalisation.py``'s default variant (the same loop, scored the same way), when its
digest is the noiseless condition's — the same run, not repeated. ``--seed N``: the noisy
conditions' sensor (and the estimators' sampling) seeded with N, not the shipped 0 — the noise is drawn
along the sequence of renders, so the runs of two codes are not paired, and a change is measured over
several seeds (each in its own ``--out``; ``--report-only`` with the same ``--seed``).

Numbers per condition, pooled over scenes (95% bootstrap intervals over scenes): *parts found* = true
movable parts matched / true parts, and as a fraction of the noiseless run's; revolute and prismatic
axis error (deg, mean and median over matched parts), and the revolute mean as a multiple of the
noiseless one; tries per part = tried hotspots and coverage grasps / true parts. Targets (issue 20):
at σ = 5 mm the revolute axis error ≤ 2× the noiseless one and parts found ≥ 90% of the noiseless.
Written: ``OUT/noise.md``, ``OUT/noise.json``, ``OUT/noise.png``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from houseditto.eval.bootstrap import SceneBootstrap
from houseditto.io_utils import atomic_write_json, atomic_write_text

sys.path.insert(0, str(Path(__file__).parent))
from records import current_records, run_record, stale_note

CONDITIONS: dict[str, str] = {
    "none": "",
    "depth 2 mm": "depth-2mm",
    "depth 5 mm": "depth-5mm",
    "depth 10 mm": "depth-10mm",
    "10% dropped": "dropped-10pct",
    "pose 1 cm / 1°": "pose-1cm-1deg",
    "pose jitter 1 cm / 1°": "pose-jitter-1cm-1deg",
}
"""Each condition's sensor model, by its name in :data:`houseditto.sim.camera.NOISE_MODELS` (depth σ
at 1 m range, growing with range²; pixels dropped; camera pose error σ per axis and in orientation;
``""``: exact renders)."""


def _slug(name: str) -> str:
    return "".join(c if c.isalnum() else "-" for c in name).strip("-")


def _config(condition: str, seed: int = 0):
    """The shipped system with the condition's sensor model; a noisy condition's sensor (and the
    estimators' sampling) seeded with ``seed`` (the noiseless one always with the shipped seed: its
    runs are the generalisation records')."""
    from dataclasses import replace

    from houseditto.app import DEFAULT

    noise = CONDITIONS[condition]
    return replace(DEFAULT, noise=noise, seed=seed if noise else DEFAULT.seed)


def digest(condition: str, seed: int = 0) -> str:
    """The config digest (settings, weights by content, the package's code) of the shipped system with
    the condition's sensor model (and ``seed``, :func:`_config`)."""
    from houseditto.eval.provenance import config_digest

    return config_digest(_config(condition, seed))


def run_one(job: tuple[str, str, str, int]) -> str:
    """Worker: one (condition, scene folder, output file, sensor seed); returns a one-line summary."""
    import tempfile

    from houseditto.app import run_scene
    from houseditto.threads import limit_threads

    limit_threads(1)
    condition, scene, out_file, seed = job
    stamp = digest(condition, seed)  # of the code this process loaded, read before the run (not after it)
    with tempfile.TemporaryDirectory() as tmp:
        summary = run_scene(scene, tmp, _config(condition, seed), progress=False)
    record = {"condition": condition, "digest": stamp, "scene": f"{Path(scene).parent.name}/{Path(scene).name}",
              **run_record(summary)}
    atomic_write_json(out_file, record)
    return f"{condition} {record['scene']}: {record['found']}/{record['true_parts']}"


def reuse_noiseless(jobs: list[tuple[str, str, str]], dirs: list[str], noiseless_digest: str) -> list:
    """Write the noiseless records that a generalisation record of the same digest gives (module
    docstring); returns the jobs left to run."""
    left = []
    for job in jobs:
        condition, scene, out_file = job[:3]
        source = next((f for f in (Path(d) / f"{Path(scene).name}.json" for d in dirs) if f.is_file()), None)
        rec = json.loads(source.read_text()) if source and not CONDITIONS[condition] else None
        if rec is None or rec.get("digest") != noiseless_digest:
            left.append(job)
            continue
        scored = {k: v for k, v in rec.items() if k != "variant"}
        atomic_write_json(out_file, {**scored, "condition": condition, "digest": noiseless_digest,
                                     "scene": f"{Path(scene).parent.name}/{Path(scene).name}", "from": str(source)})
    return left


def report(out: Path, seed: int = 0) -> str:
    """The table from ``out/scenes/*/*.json`` at equal N (the scenes every condition ran), of the
    noisy conditions' runs with sensor ``seed``."""
    found = {c: current_records(out / "scenes" / _slug(c), digest(c, seed)) for c in CONDITIONS}
    runs = {c: f[0] for c, f in found.items() if f[0]}  # conditions not run at all are left out, not the scenes
    common = sorted(set.intersection(*(set(r) for r in runs.values()))) if runs else []
    lines = ["| condition | scenes | true parts | parts found | × noiseless | revolute axis° mean / median (N) | "
             "× noiseless | prismatic axis° mean / median (N) | tries per part |", "|---" * 9 + "|"]
    table = {}
    base = None
    for c in runs:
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
               "prismatic_median": float(np.median(pri)) if pri else float("nan"), "prismatic_n": len(pri),
               "tries_per_part": sum(r["tried"] for r in recs) / max(1, sum(r["true_parts"] for r in recs))}
        if c == "none":
            base = row
        nan = float("nan")
        row["found_vs_noiseless"] = row["found"] / base["found"] if base and base["found"] else nan
        row["revolute_vs_noiseless"] = row["revolute_mean"] / base["revolute_mean"] if base else nan
        table[c] = row
        rev, pri = (f"{row[k + '_mean']:.2f} / {row[k + '_median']:.2f} ({row[k + '_n']})" if row[k + "_n"] else "— (0)"
                    for k in ("revolute", "prismatic"))
        lines.append(f"| {c} | {row['scenes']} | {row['true_parts']} | {v:.2f} [{lo:.2f}, {hi:.2f}] | "
                     f"{row['found_vs_noiseless']:.2f} | {rev} | {row['revolute_vs_noiseless']:.2f} | {pri} | "
                     f"{row['tries_per_part']:.2f} |")
    lines.append(stale_note({c: f[1] for c, f in found.items()}))
    text = "\n".join(lines).rstrip("\n")
    atomic_write_text(out / "noise.md", text + "\n")
    atomic_write_json(out / "noise.json", {"scenes": common, "sensor_seed": seed, "table": table})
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
    ap.add_argument("--scene", action="append", default=[], help="one scene folder (repeatable)")
    ap.add_argument("--out", required=True)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--report-only", action="store_true")
    ap.add_argument("--conditions", default=",".join(CONDITIONS),
                    help="comma-separated conditions to run (default: all; the noiseless one is always run)")
    ap.add_argument("--noiseless-records", action="append", default=[],
                    help="a folder of generalisation.py default-variant records to take the noiseless runs from")
    ap.add_argument("--seed", type=int, default=0,
                    help="seed of the noisy conditions' sensor and of the estimators' sampling (default 0, the "
                         "shipped one; the noise is drawn along the sequence of renders, so two codes' runs "
                         "are not paired and a change is measured over several seeds, each in its own --out)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    conditions = ["none", *(c.strip() for c in args.conditions.split(",") if c.strip() and c.strip() != "none")]
    unknown = [c for c in conditions if c not in CONDITIONS]
    if unknown:
        print(f"unknown condition {unknown[0]!r}; choose from {', '.join(CONDITIONS)}", file=sys.stderr)
        return 2
    if not args.report_only:
        found = {d: [p.parent for p in sorted(Path(d).glob("*/scene.json"))] for d in args.scenes_dir}
        found |= {s: [Path(s)] if (Path(s) / "scene.json").is_file() else [] for s in args.scene}
        empty = [d for d, sc in found.items() if not sc]
        if empty or not found:
            print(f"{empty[0] if empty else '--scenes-dir'}: no scene folders", file=sys.stderr)
            return 2
        scenes = [s for sc in found.values() for s in sc]
        # scene-major: a run stopped part-way leaves whole scenes done under every condition (equal N)
        jobs = [(c, str(s), str(out / "scenes" / _slug(c) / f"{s.parent.name}__{s.name}.json"), args.seed)
                for s in scenes for c in conditions]
        digests = {c: digest(c, args.seed) for c in conditions}  # once per condition: each hashes the weight files
        jobs = [j for j in jobs if not (Path(j[2]).exists()
                                        and json.loads(Path(j[2]).read_text()).get("digest") == digests[j[0]])]
        jobs = reuse_noiseless(jobs, args.noiseless_records, digests["none"])
        from tqdm import tqdm

        from houseditto.workers import worker_pool

        with worker_pool(args.workers) as pool:
            for line in tqdm(pool.map(run_one, jobs), total=len(jobs), desc="noise", unit="run"):
                tqdm.write(line)
    print(report(out, args.seed))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
