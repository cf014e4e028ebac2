"""Generalisation ablation: the whole system (``houseditto run``'s loop) on a folder of scenes, per variant.

    python benchmarks/generalisation.py --scenes-dir VALSET --out results/generalisation/validation_source \
        --variants default,no-adaptation,no-coverage,apartment-weights

For every scene folder under ``--scenes-dir`` and every variant (a :class:`SystemConfig`, see
:data:`VARIANTS`): scan, map, verify, interact (hotspots, then the coverage phase) exactly as
``houseditto run``, and score the parts found against the scene's URDF joints
(:func:`houseditto.eval.scene_match.evaluate_scene`). Per (variant, scene) one JSON under
``OUT/scenes/VARIANT/``, stamped with the variant's config digest (weights by content): a rerun
skips what is done, and ``--report-only`` rebuilds the table from those files alone.

Numbers (pooled over scenes, 95% bootstrap interval over scenes, :mod:`houseditto.eval.bootstrap`):
*recall* = true movable parts matched by a found part / true movable parts; *precision* = found parts
that match a true part / found parts; *prismatic* / *revolute recall* the same per joint type; axis
errors (deg) = mean and median over matched parts; *tries per part* = tried hotspots and coverage grasps /
true movable parts (both phases run to their budgets, so this counts the budget; each record also keeps
``new_part_at_try``, the try count at which each new part was found); *scenes with a part* = scenes
with ≥ 1 movable part where ≥ 1 was found.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from houseditto.eval.bootstrap import SceneBootstrap
from houseditto.eval.provenance import config_digest, git_commit, weight_digests
from houseditto.io_utils import atomic_write_json, atomic_write_text
from houseditto.pipeline.system import SystemConfig
from houseditto.weights import packaged

sys.path.insert(0, str(Path(__file__).parent))
from records import current_records, run_record, stale_note


def _variants() -> dict[str, SystemConfig]:
    base = SystemConfig()
    ex = base.explore
    return {
        "default": base,
        "no-adaptation": replace(base, explore=replace(ex, adapt=replace(ex.adapt, enabled=False))),
        "no-coverage": replace(base, explore=replace(ex, coverage=replace(ex.coverage, enabled=False))),
        "no-fronts": replace(base, explore=replace(ex, fronts=replace(ex.fronts, enabled=False))),
        "skip-near-4cm": replace(base, explore=replace(ex, skip_near_part_m=0.04)),
        "skip-near-1.5cm": replace(base, explore=replace(ex, skip_near_part_m=0.015)),
        "no-deferred": replace(base, explore=replace(ex, max_deferred_tries=0)),
        "no-static-regions": replace(base, explore=replace(ex, static_regions=replace(ex.static_regions,
                                                                                      enabled=False))),
        "static-regions-hard": replace(base, explore=replace(ex, static_regions=replace(ex.static_regions,
                                                                                        failure_rate=0.0))),
        "observe-240x180": replace(base, observe=replace(base.observe, width=240, height=180)),
        "coverage-no-stop": replace(base, explore=replace(ex, coverage=replace(
            ex.coverage, min_score=0.0, patience=0))),
        "coverage-map-order": replace(base, explore=replace(ex, coverage=replace(
            ex.coverage, verifier_prior=False, min_score=0.0, patience=0))),
        "apartment-weights": replace(base, affordance_weights=packaged("affordance_apartments.pt"),
                                     verifier_weights=packaged("verifier_apartments.pt"),
                                     explore=replace(ex, adapt=replace(ex.adapt, enabled=False))),
        "no-colour-removal": replace(base, affordance_weights=packaged("affordance_broad_colour.pt")),
        "verifier-normals": replace(base, verifier_weights=packaged("verifier_normals.pt")),
        "verifier-tiles": replace(base, verifier_weights=packaged("verifier_tiles.pt")),
        "apartment-weights-no-coverage": replace(
            base, affordance_weights=packaged("affordance_apartments.pt"),
            verifier_weights=packaged("verifier_apartments.pt"),
            explore=replace(ex, adapt=replace(ex.adapt, enabled=False),
                            coverage=replace(ex.coverage, enabled=False))),
    }


VARIANTS = _variants()
"""``default``: the shipped system; ``no-adaptation``: without the test-time re-ranking;
``no-coverage``: without the coverage phase; ``no-fronts``: every verified hotspot kept, those on the
back and sides of a free-standing object too (:mod:`houseditto.pipeline.fronts`); ``skip-near-4cm``,
``skip-near-1.5cm``: a grasp is skipped within 4 cm (the setting before 2026-12-24) or 1.5 cm of a
found part's segment, not 2 cm;
``no-deferred``: no hotspot deferred near a failure is tried
(the hotspot phase ends with the fresh ones); ``no-static-regions``: without the static-plane
memory (the release's loop); ``static-regions-hard``: one failure rules a plane out (``failure_rate``
0: every other candidate on it skipped, however sure the verifier); ``observe-240x180``: the close look's
three renders at 240 × 180, not 320 × 240 (cheaper renders and fusion, sparser clouds);
``coverage-no-stop``: the coverage phase without its stop rule (to ``max_tries``: the records
:mod:`benchmarks.stop_rules` replays); ``coverage-map-order``: the same with the tiles in the map's
order, not the verifier's; ``no-colour-removal``: the map trained on the same broad
data without colour removal (``--colour-free-p 0``; the verifier as shipped); ``apartment-weights``:
the previous release's map and verifier (trained on the plain apartments only, with colour), coverage
on, no adaptation;
``apartment-weights-no-coverage``: that release's loop as it was before the coverage phase."""


def run_one(job: tuple[str, str, str]) -> str:
    """Worker: one (variant, scene folder, output file); returns a one-line summary."""
    import tempfile

    from houseditto.app import run_scene
    from houseditto.threads import limit_threads

    limit_threads(1)
    variant, scene, out_file = job
    cfg = VARIANTS[variant]
    digest = config_digest(cfg)  # of the code this process loaded, read before the run (not after it)
    with tempfile.TemporaryDirectory() as tmp:
        summary = run_scene(scene, tmp, cfg, progress=False)
    record = {"variant": variant, "scene": Path(scene).name, "digest": digest, **run_record(summary)}
    atomic_write_json(out_file, record)
    return f"{variant} {record['scene']}: {record['found']}/{record['true_parts']} parts, {record['tried']} tries"


def _ratio(boot, records, num, den) -> str:
    v, lo, hi = boot.ratio([r[num] for r in records], [r[den] for r in records])
    return f"{v:.2f} [{lo:.2f}, {hi:.2f}]" if np.isfinite(v) else "–"


def _mean_axis(records, jt) -> str:
    vals = [a for r in records for a in r["axis_deg"][jt]]
    return f"{np.mean(vals):.2f} / {np.median(vals):.2f} ({len(vals)})" if vals else "–"


def report(out: Path, variants: list[str]) -> str:
    """The ablation table from ``out/scenes/*/*.json`` (markdown), also written as ``ablation.md/json``."""
    lines = ["| variant | scenes | true parts | recall | precision | prismatic recall | revolute recall | "
             "axis err prismatic (deg: mean / median, N) | "
             "axis err revolute (deg: mean / median, N) | tries per part | scenes with a part |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    table = {}
    found = {v: current_records(out / "scenes" / v, config_digest(VARIANTS[v])) for v in variants}
    done = {v: set(f[0]) for v, f in found.items()}
    common = set.intersection(*done.values()) if done else set()  # equal N: the scenes every variant ran
    for v in variants:
        records = [found[v][0][name] for name in sorted(common)]
        if not records:
            continue
        boot = SceneBootstrap(len(records))
        tries = sum(r["tried"] for r in records) / max(sum(r["true_parts"] for r in records), 1)
        with_part = sum(r["found"] > 0 for r in records if r["true_parts"])
        n_scenes = sum(1 for r in records if r["true_parts"])
        row = [v, str(len(records)), str(sum(r["true_parts"] for r in records)),
               _ratio(boot, records, "found", "true_parts"), _ratio(boot, records, "found", "predicted"),
               _ratio(boot, records, "found_prismatic", "true_prismatic"),
               _ratio(boot, records, "found_revolute", "true_revolute"),
               _mean_axis(records, "prismatic"), _mean_axis(records, "revolute"), f"{tries:.2f}",
               f"{with_part}/{n_scenes}"]
        lines.append("| " + " | ".join(row) + " |")
        table[v] = dict(zip(["variant", "scenes", "true_parts", "recall", "precision", "prismatic_recall",
                             "revolute_recall", "axis_prismatic", "axis_revolute", "tries_per_part",
                             "scenes_with_a_part"], row))
    left_out = sorted(set.union(*done.values()) - common) if done else []
    if left_out:
        lines.append(f"\nScenes not yet run by every variant, left out: {', '.join(left_out)}.")
    lines.append(stale_note({v: f[1] for v, f in found.items()}))
    text = "\n".join(lines).rstrip("\n")
    atomic_write_text(out / "ablation.md", text + "\n")
    atomic_write_json(out / "ablation.json", {"commit": git_commit(), "table": table,
                                              "weights": {v: weight_digests(VARIANTS[v]) for v in variants}})
    return text


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes-dir", help="a folder of scene folders (each with scene.json)")
    ap.add_argument("--out", required=True)
    ap.add_argument("--variants", default="default,no-adaptation,no-coverage,apartment-weights")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--report-only", action="store_true")
    args = ap.parse_args(argv)
    variants = args.variants.split(",")
    unknown = [v for v in variants if v not in VARIANTS]
    if unknown:
        print(f"unknown variant {unknown[0]!r}; choose from {', '.join(VARIANTS)}", file=sys.stderr)
        return 2
    out = Path(args.out)
    if not args.report_only:
        if not args.scenes_dir or not Path(args.scenes_dir).is_dir():
            print(f"{args.scenes_dir}: not a folder of scenes", file=sys.stderr)
            return 2
        scenes = sorted(p.parent for p in Path(args.scenes_dir).glob("*/scene.json"))
        jobs = []
        for v in variants:
            digest = config_digest(VARIANTS[v])
            for s in scenes:
                f = out / "scenes" / v / f"{s.name}.json"
                if f.exists() and json.loads(f.read_text()).get("digest") == digest:
                    continue
                jobs.append((v, str(s), str(f)))
        from tqdm import tqdm

        from houseditto.workers import worker_pool

        with worker_pool(args.workers) as pool:
            for line in tqdm(pool.map(run_one, jobs), total=len(jobs), desc="generalisation", unit="run"):
                tqdm.write(line)
    print(report(out, variants))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
