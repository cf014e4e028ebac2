"""``houseditto <verb>``: thin commands over library calls.

Imports of numpy/pybullet/torch happen inside the verbs, so ``houseditto --help`` is fast. User
mistakes print ``error: <file>: <problem>`` and exit with status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _cmd_scene(args) -> int:
    from houseditto.assets.apartment import split_seed, write_apartment, write_object_scene

    if args.category:
        path = write_object_scene(args.category, args.seed, args.out)
    else:
        seed = split_seed(args.split, args.seed)
        path = write_apartment(seed, args.out, args.rooms)
    from houseditto.assets.scene_spec import load_scene

    spec = load_scene(path)
    _say(args, f"wrote {path} ({len(spec.objects)} objects)")
    return 0


def _cmd_scan(args) -> int:
    from houseditto.assets.scene_spec import load_scene
    from houseditto.sim.camera import SensorNoise
    from houseditto.sim.sensing import ScanConfig, scan_scene
    from houseditto.sim.world import PyBulletWorld

    cfg = ScanConfig(stride_m=args.stride, width=args.width, height=args.height, voxel_m=args.voxel)
    with PyBulletWorld(load_scene(args.scene)) as world:
        cloud = scan_scene(world, cfg, SensorNoise() if args.noise else None, args.seed, progress=not args.quiet)
    cloud.save(args.out)
    _say(args, f"wrote {args.out}: {len(cloud):,} points from {cloud.meta['renders']} views")
    return 0


def _cmd_view(args) -> int:
    from houseditto.types import PointCloud
    from houseditto.viz.scene_views import write_cloud_viewer

    cloud = PointCloud.load(args.cloud)
    out = Path(args.out) if args.out else Path(args.cloud).with_suffix(".html")
    write_cloud_viewer(cloud, out, Path(args.cloud).name)
    _say(args, f"wrote {out}")
    return 0


def _parse_range(text: str) -> range:
    """'0:400' → range(0, 400); '7' → range(7, 8)."""
    try:
        if ":" in text:
            a, b = text.split(":", 1)
            r = range(int(a), int(b))
        else:
            r = range(int(text), int(text) + 1)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected START:END or an index, got {text!r}") from None
    if len(r) == 0:
        raise argparse.ArgumentTypeError(f"empty scene range {text!r}")
    return r


def _cmd_collect(args) -> int:
    from dataclasses import replace

    from houseditto.assets.apartment import split_seed
    from houseditto.data.collect import collect
    from houseditto.data.exploration import CollectConfig

    overrides = {k: getattr(args, k) for k in ("tries", "max_parts", "movable_fraction", "structure_fraction",
                                               "revolute_deg", "prismatic_m") if getattr(args, k) is not None}
    cfg = replace(CollectConfig(), **overrides)
    seeds = [split_seed(args.split, i) for i in args.scenes]
    m = collect(args.out, args.split, seeds, cfg, args.executor, args.workers, progress=not args.quiet)
    c = m["counts"]
    _say(args, f"{args.out}: {c['scenes']} scenes, {c['tries']} tries ({c['positive_tries']} positive), "
               f"{c['articulation_samples']} articulation samples, {len(m['scene_seeds']['failed'])} failed")
    return 0


def _cmd_mine(args) -> int:
    from houseditto.data.mining import MineConfig, mine

    weights = args.weights or str(_default_weights("affordance.pt"))
    t = mine(args.out, MineConfig(args.data, weights), args.scenes, args.workers, progress=not args.quiet)
    _say(args, f"{args.out}: {t['scenes']} scenes, {t['hotspots']} hotspots tried ({t['positives']} moved a part), "
               f"{t['failed']} failed")
    return 0


def _cmd_collect_verifier(args) -> int:
    from houseditto.assets.apartment import split_seed
    from houseditto.data.verifier_data import VerifierDataConfig, collect_verifier_data

    weights = args.weights or str(_default_weights("affordance.pt"))
    seeds = [split_seed(args.split, i) for i in args.scenes]
    t = collect_verifier_data(args.out, args.split, seeds, VerifierDataConfig(weights, candidates=args.candidates),
                              args.workers, progress=not args.quiet)
    _say(args, f"{args.out}: {t['scenes']} scenes, {t['hotspots']} hotspots tried ({t['positives']} moved a part), "
               f"{t['failed']} failed")
    return 0


def _cmd_data_stats(args) -> int:
    from houseditto.data.stats import dataset_stats, format_stats

    print(format_stats(dataset_stats(args.dir)))
    return 0


def _cmd_train_affordance(args) -> int:
    from dataclasses import replace

    from houseditto.train.affordance import AffordanceTrainConfig, train_affordance

    cfg = replace(AffordanceTrainConfig(), data=tuple(args.data), val=tuple(args.val), out=args.out,
                  label=args.label, epochs=args.epochs, batch_size=args.batch_size, lr=args.lr,
                  n_points=args.points, blocks_per_scene=args.blocks_per_scene, seed=args.seed,
                  threads=args.threads, max_minutes=args.max_minutes, init=args.init or "",
                  mined=tuple(args.mined))
    history = train_affordance(cfg, progress=not args.quiet)
    if history:
        last = history[-1]
        _say(args, f"{args.out}: epoch {last['epoch']}, val AP {last['val_ap']:.3f}, F1 {last['val_f1']:.3f}, "
                   f"hotspot precision (proxy) {last['hotspot_precision_proxy']:.3f}")
    return 0


def _cmd_train_articulation(args) -> int:
    from dataclasses import replace

    from houseditto.models.articulation import ArticulationNetConfig
    from houseditto.train.articulation import ArticulationTrainConfig, train_articulation

    out = args.out or f"runs/articulation_{args.variant}"
    cfg = replace(ArticulationTrainConfig(), data=tuple(args.data), val=tuple(args.val), out=out, epochs=args.epochs,
                  batch_size=args.batch_size, lr=args.lr, n_points=args.points, seed=args.seed, threads=args.threads,
                  max_minutes=args.max_minutes, net=ArticulationNetConfig(variant=args.variant))
    history = train_articulation(cfg, progress=not args.quiet)
    if history:
        last = history[-1]
        _say(args, f"{out}: epoch {last['epoch']}, val IoU {last.get('net_iou', float('nan')):.3f}")
    return 0


def _cmd_train_verifier(args) -> int:
    from dataclasses import replace

    from houseditto.train.verifier import VerifierTrainConfig, train_verifier

    cfg = replace(VerifierTrainConfig(), data=tuple(args.data), val=tuple(args.val), out=args.out, epochs=args.epochs,
                  batch_size=args.batch_size, lr=args.lr, n_points=args.points, seed=args.seed, threads=args.threads,
                  max_minutes=args.max_minutes)
    history = train_verifier(cfg, progress=not args.quiet)
    if history:
        last = history[-1]
        _say(args, f"{args.out}: epoch {last['epoch']}, val AP {last['val_ap']:.3f}, kept hotspots' precision "
                   f"{last['verified_precision']:.3f} ({last['verified_hotspots']}) vs affordance alone "
                   f"{last['affordance_precision']:.3f} ({last['affordance_hotspots']})")
    return 0


def _cmd_hotspots(args) -> int:
    import numpy as np

    from houseditto.pipeline.affordance_map import predict_affordance
    from houseditto.pipeline.hotspots import NMSConfig, find_hotspots, save_hotspots
    from houseditto.scan_io import load_scan
    from houseditto.train.affordance import load_affordance_model
    from houseditto.viz.scene_views import write_affordance_viewer

    scan = load_scan(args.scan, args.up)
    model = load_affordance_model(args.weights)
    scores = predict_affordance(model, scan, progress=not args.quiet)
    eyes = np.asarray(scan.meta.get("viewpoints") or [[*scan.xyz[:, :2].mean(axis=0), 1.2]])
    cfg = NMSConfig(min_score=args.min_score, radius_m=args.radius)
    if args.verifier:
        from houseditto.pipeline.verifier import find_verified_hotspots
        from houseditto.train.verifier import load_verifier_model

        hotspots = find_verified_hotspots(load_verifier_model(args.verifier), scan.xyz, scan.rgb, scores, eyes, cfg)
    else:
        hotspots = find_hotspots(scan.xyz, scores, eyes, cfg)
    save_hotspots(args.out, hotspots, str(args.scan), cfg, verifier=args.verifier or None)
    html = Path(args.html) if args.html else Path(args.out).with_suffix(".html")
    write_affordance_viewer(scan, scores, hotspots, html, f"hotspots: {Path(args.scan).name}")
    _say(args, f"wrote {args.out} ({len(hotspots)} hotspots, score ≥ {args.min_score}) and {html}")
    return 0


def _cmd_run(args) -> int:
    from dataclasses import replace

    from houseditto.errors import InputFileError
    from houseditto.pipeline.system import SystemConfig, run_recorded, run_scene

    cfg = SystemConfig(noise=args.noise, seed=args.seed, geometry=not args.no_geometry)
    if args.affordance_weights:
        cfg = replace(cfg, affordance_weights=args.affordance_weights)
    if args.articulation_weights:
        cfg = replace(cfg, articulation_weights=args.articulation_weights)
    if args.verifier_weights is not None:
        cfg = replace(cfg, verifier_weights=args.verifier_weights)
    if args.max_hotspots is not None:
        cfg = replace(cfg, explore=replace(cfg.explore, max_hotspots_tried=args.max_hotspots))
    if args.refine_rounds is not None:
        cfg = replace(cfg, explore=replace(cfg.explore, refine_rounds=args.refine_rounds))
    if args.scan or args.interactions:
        if not (args.scan and args.interactions):
            raise InputFileError(args.scan or args.interactions, "--scan and --interactions go together")
        run_recorded(args.scan, args.interactions, args.out, args.up, cfg, progress=not args.quiet)
    else:
        run_scene(args.scene, args.out, cfg, progress=not args.quiet)
    if not args.quiet:
        print(Path(args.out, "report.md").read_text())
        print(f"outputs in {args.out}/: articulation.json, scene.urdf, viewer.html, report.md")
    return 0


def _cmd_eval(args) -> int:
    import shlex
    import tempfile

    from houseditto.assets.apartment import generate_apartment, split_seed, write_apartment
    from houseditto.assets.scene_spec import resolve_scene_path
    from houseditto.errors import InputFileError
    from houseditto.eval.benchmark import run_benchmark

    out = Path(args.out)
    command = "houseditto " + " ".join(shlex.quote(a) for a in args.argv)
    with tempfile.TemporaryDirectory(prefix="hd_eval_") as tmp:
        if args.scenes_dir:
            root = Path(args.scenes_dir)
            paths = sorted(root.glob("*/scene.json"))
            if (root / "scene.json").is_file():
                paths.insert(0, root / "scene.json")
            if not paths:
                raise InputFileError(root, "no scene.json in the folder or its subfolders")
            paths = [resolve_scene_path(p) for p in paths]
        else:
            paths, parts, i = [], 0, 0
            while (args.scenes and len(paths) < args.scenes) or (not args.scenes and parts < args.min_parts):
                seed = split_seed(args.split, i)
                paths.append(write_apartment(seed, Path(tmp) / f"{args.split}_{i:03d}"))
                parts += sum(len([j for j in p.model.joints if j.movable]) for p in generate_apartment(seed)[1])
                i += 1
        run_benchmark(paths, out, command=command, progress=not args.quiet, workers=args.workers)
    if not args.quiet:
        print((out / "benchmark.md").read_text())
    return 0


def _say(args, msg: str) -> None:
    if not getattr(args, "quiet", False):
        print(msg)


def _default_weights(name: str) -> Path:
    from houseditto.train.checkpoint import WEIGHTS_DIR

    return WEIGHTS_DIR / name


def _categories() -> list[str]:
    from houseditto.assets.furniture import ARTICULATED

    return list(ARTICULATED)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="houseditto", description="Build the articulation model of an indoor scene by interacting with it.")
    p.add_argument("--quiet", action="store_true", help="no progress bars or messages")
    sub = p.add_subparsers(dest="verb", required=True, metavar="VERB")

    s = sub.add_parser("scene", help="generate an apartment (or one object) as DIR/scene.json + URDFs")
    s.add_argument("--seed", type=int, default=0, help="scene index within the split (default 0)")
    s.add_argument("--split", choices=["train", "val", "test"], default="test")
    s.add_argument("--rooms", type=int, default=None, choices=range(1, 7), metavar="{1..6}",
                   help="number of rooms (default: from the seed)")
    s.add_argument("--category", default=None, choices=_categories(), metavar="CATEGORY",
                   help="write a single object of this category instead: " + ", ".join(_categories()))
    s.add_argument("--out", required=True, help="output folder")
    s.set_defaults(func=_cmd_scene)

    s = sub.add_parser("scan", help="scan a scene into a fused point cloud (.npz)")
    s.add_argument("scene", help="scene.json or a folder holding one")
    s.add_argument("--out", required=True, help="output .npz")
    s.add_argument("--stride", type=float, default=2.0, help="viewpoint grid stride in metres")
    s.add_argument("--width", type=int, default=640)
    s.add_argument("--height", type=int, default=480)
    s.add_argument("--voxel", type=float, default=0.015, help="voxel size in metres")
    s.add_argument("--noise", action="store_true", help="apply the sensor-noise model")
    s.add_argument("--seed", type=int, default=0, help="noise seed")
    s.set_defaults(func=_cmd_scan)

    s = sub.add_parser("collect", help="exploration-driven data collection (resumable)")
    s.add_argument("--split", choices=["train", "val", "test"], required=True)
    s.add_argument("--scenes", type=_parse_range, required=True, help="scene indices START:END within the split")
    s.add_argument("--out", required=True, help="dataset folder (rerun to resume)")
    s.add_argument("--executor", choices=["local", "ray"], default="local")
    s.add_argument("--workers", type=int, default=2, help="local worker processes (default 2)")
    s.add_argument("--tries", type=int, default=None, help="interaction points tried per scene (default 250)")
    s.add_argument("--max-parts", type=int, default=None, help="parts per scene given articulation samples (6)")
    s.add_argument("--movable-fraction", type=float, default=None, help="share of tries on movable parts (0.5)")
    s.add_argument("--structure-fraction", type=float, default=None, help="share of tries on walls, floor (0.15)")
    s.add_argument("--revolute-deg", type=float, default=None, help="a revolute part moved past this counts (15)")
    s.add_argument("--prismatic-m", type=float, default=None, help="a prismatic part moved past this counts (0.05)")
    s.set_defaults(func=_cmd_collect)

    s = sub.add_parser("mine", help="hard examples: pull a model's own hotspots on training scans (resumable)")
    s.add_argument("--data", default="data/train", help="a dataset folder written by `houseditto collect`")
    s.add_argument("--weights", default=None, help="affordance weights whose hotspots are tried (default: shipped)")
    s.add_argument("--scenes", type=_parse_range, default=None, help="positions START:END in the dataset (all)")
    s.add_argument("--out", required=True, help="hard-example folder (rerun to resume)")
    s.add_argument("--workers", type=int, default=2, help="local worker processes (default 2)")
    s.set_defaults(func=_cmd_mine)

    s = sub.add_parser("collect-verifier", help="the verifier's data: pull the affordance net's hotspots on fresh "
                                               "scenes, keep the scan around each (resumable)")
    s.add_argument("--split", choices=["train", "val", "test"], required=True)
    s.add_argument("--scenes", type=_parse_range, required=True, help="scene indices START:END within the split")
    s.add_argument("--out", required=True, help="verifier data folder (rerun to resume)")
    s.add_argument("--weights", default=None, help="affordance weights whose hotspots are tried (default: shipped)")
    s.add_argument("--candidates", type=int, default=300, help="NMS hotspots tried per scene (300)")
    s.add_argument("--workers", type=int, default=2, help="local worker processes (default 2)")
    s.set_defaults(func=_cmd_collect_verifier)

    s = sub.add_parser("train", help="train a network (CPU; rerun with the same --out to resume)")
    train_sub = s.add_subparsers(dest="model", required=True, metavar="MODEL")
    t = train_sub.add_parser("affordance", help="the affordance network (self-supervised or annotation labels)")
    t.add_argument("--data", nargs="+", default=["data/train"], help="training dataset folder(s)")
    t.add_argument("--val", nargs="+", default=["data/val"], help="validation dataset folder(s)")
    t.add_argument("--out", default="runs/affordance", help="run folder: last.pt, best.pt, history.json")
    t.add_argument("--label", choices=["tried", "tried-static", "annotation"], default="tried",
                   help="tried: pull outcomes only; tried-static: plus every static point as a known negative "
                        "(a pull on static geometry cannot move a part); annotation: every part point positive")
    t.add_argument("--mined", nargs="*", default=[], help="hard-example folder(s) from `houseditto mine`")
    t.add_argument("--init", default=None, help="start from these weights (fine-tuning)")
    t.add_argument("--epochs", type=int, default=12)
    t.add_argument("--batch-size", type=int, default=8)
    t.add_argument("--lr", type=float, default=1e-3)
    t.add_argument("--points", type=int, default=2048, help="points per training block")
    t.add_argument("--blocks-per-scene", type=int, default=16)
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--threads", type=int, default=0, help="torch threads (0: torch's default)")
    t.add_argument("--max-minutes", type=float, default=0.0, help="stop after the epoch that passes this")
    t.set_defaults(func=_cmd_train_affordance)

    t = train_sub.add_parser("articulation", help="the Ditto-style articulation network (or an ablation)")
    t.add_argument("--variant", choices=["full", "no-heatmap", "screwnet"], default="full")
    t.add_argument("--data", nargs="+", default=["data/train"])
    t.add_argument("--val", nargs="+", default=["data/val"])
    t.add_argument("--out", default=None, help="run folder (default runs/articulation_VARIANT)")
    t.add_argument("--epochs", type=int, default=15)
    t.add_argument("--batch-size", type=int, default=8)
    t.add_argument("--lr", type=float, default=1e-3)
    t.add_argument("--points", type=int, default=1024, help="points per observation cloud")
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--threads", type=int, default=0)
    t.add_argument("--max-minutes", type=float, default=0.0)
    t.set_defaults(func=_cmd_train_articulation)

    t = train_sub.add_parser("verifier", help="the hotspot verifier (a second look at each hotspot)")
    t.add_argument("--data", nargs="+", default=["data/train_verifier"], help="`houseditto collect-verifier` folder(s)")
    t.add_argument("--val", nargs="+", default=["data/val_verifier"])
    t.add_argument("--out", default="runs/verifier", help="run folder: last.pt, best.pt, history.json")
    t.add_argument("--epochs", type=int, default=5)
    t.add_argument("--batch-size", type=int, default=16)
    t.add_argument("--lr", type=float, default=1e-3)
    t.add_argument("--points", type=int, default=1024, help="points per hotspot window")
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--threads", type=int, default=0)
    t.add_argument("--max-minutes", type=float, default=0.0)
    t.set_defaults(func=_cmd_train_verifier)

    s = sub.add_parser("hotspots", help="affordance map + point NMS: where to poke a scan")
    s.add_argument("scan", help="a scene scan: .npz from `houseditto scan`, or a .ply (metres)")
    s.add_argument("--out", required=True, help="hotspots.json (world frame, metres)")
    s.add_argument("--weights", default=str(_default_weights("affordance.pt")), help="affordance weights")
    s.add_argument("--up", choices=["z", "y"], default="z", help="the scan's up axis")
    s.add_argument("--verifier", default=str(_default_weights("verifier.pt")),
                   help="hotspot verifier weights ('' for the affordance map alone)")
    s.add_argument("--min-score", type=float, default=0.5)
    s.add_argument("--radius", type=float, default=0.15, help="NMS suppression radius in metres")
    s.add_argument("--html", default=None, help="viewer page (default: beside --out)")
    s.set_defaults(func=_cmd_hotspots)

    s = sub.add_parser("run", help="scan, poke and model a scene: articulation.json, scene.urdf, viewer.html")
    s.add_argument("--scene", default=None, help="scene.json (default: the built-in test apartment 0)")
    s.add_argument("--out", default="out", help="output folder (default out/)")
    s.add_argument("--scan", default=None, help="a real scan (.ply/.pcd/.npz, metres) instead of a simulated scene")
    s.add_argument("--interactions", default=None, help="folder with interactions.json (with --scan)")
    s.add_argument("--up", choices=["z", "y"], default="z", help="the scan's up axis (with --scan)")
    s.add_argument("--max-hotspots", type=int, default=None, help="stop after trying this many hotspots")
    s.add_argument("--refine-rounds", type=int, default=None, help="refinement rounds per part (default 3)")
    s.add_argument("--no-geometry", action="store_true", help="network estimate only (no geometric stage)")
    s.add_argument("--noise", action="store_true", help="simulate sensor noise")
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--affordance-weights", default=None)
    s.add_argument("--articulation-weights", default=None)
    s.add_argument("--verifier-weights", default=None, help="hotspot verifier weights ('' : none, pull where the "
                                                           "affordance map says)")
    s.set_defaults(func=_cmd_run)

    s = sub.add_parser("eval", help="benchmark: the paper's Tables I and II on held-out scenes (resumable)")
    s.add_argument("--split", choices=["val", "test"], default="test", help="generated held-out scenes")
    s.add_argument("--scenes", type=int, default=0, help="number of scenes (default: enough for --min-parts)")
    s.add_argument("--min-parts", type=int, default=300, help="movable parts to cover (default 300)")
    s.add_argument("--scenes-dir", default=None, help="a folder of scene.json folders instead of --split")
    s.add_argument("--workers", type=int, default=2, help="scenes evaluated at once, one process and one "
                   "thread each (default 2)")
    s.add_argument("--out", default="results", help="writes OUT/benchmark.md, OUT/benchmark.json and per-scene "
                   "results in OUT/benchmark_scenes/ (rerun to resume)")
    s.set_defaults(func=_cmd_eval)

    s = sub.add_parser("data", help="dataset tools")
    data_sub = s.add_subparsers(dest="data_verb", required=True, metavar="TOOL")
    d = data_sub.add_parser("stats", help="class balance, per-category counts, motion histograms")
    d.add_argument("dir", help="a dataset folder written by `houseditto collect`")
    d.set_defaults(func=_cmd_data_stats)

    s = sub.add_parser("view", help="write a self-contained HTML viewer of a cloud (.npz)")
    s.add_argument("cloud", help="a .npz written by `houseditto scan`")
    s.add_argument("--out", default=None, help="output .html (default: beside the cloud)")
    s.set_defaults(func=_cmd_view)
    return p


def main(argv: list[str] | None = None) -> int:
    from houseditto.errors import HousedittoError

    args = build_parser().parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)
    try:
        return int(args.func(args) or 0)
    except HousedittoError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
