"""The verbs of ``houseditto``: thin functions over library calls, one per verb.

Imports of numpy/pybullet/torch happen inside the verbs, so building the parser stays fast. Config
flags arrive as ``None`` when not given; :func:`~houseditto.cli.config_fields.apply` overrides only
the given ones, so every default is the config dataclass's own.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from houseditto.cli.config_fields import apply

SCAN_FLAGS = ("stride_m", "width", "height", "voxel_m")
COLLECT_FLAGS = ("world", "tries", "max_parts", "movable_fraction", "structure_fraction", "revolute_deg", "prismatic_m")
RUN_FLAGS = ("data", "val", "out", "epochs", "batch_size", "lr", "n_points", "seed", "threads", "max_minutes")
AFFORDANCE_FLAGS = (*RUN_FLAGS, "label", "mined", "init", "blocks_per_scene", "colour_free_p")
VERIFIER_FLAGS = (*RUN_FLAGS, "init", "colour_free_p")
SYSTEM_FLAGS = ("noise", "seed", "geometry", "affordance_weights", "articulation_weights", "verifier_weights")


def say(args, msg: str) -> None:
    if not getattr(args, "quiet", False):
        print(msg)


def parse_range(text: str) -> range:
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


def cmd_scene(args) -> int:
    from houseditto.assets.apartment import split_seed, write_apartment, write_object_scene
    from houseditto.assets.scene_spec import load_scene

    if args.category:
        path = write_object_scene(args.category, args.seed, args.out)
    else:
        path = write_apartment(split_seed(args.split, args.seed), args.out, args.rooms)
    say(args, f"wrote {path} ({len(load_scene(path).objects)} objects)")
    return 0


def cmd_validation_set(args) -> int:
    from houseditto.errors import InputFileError
    from houseditto.validation_source import build_validation_set
    from houseditto.validation_source.__main__ import format_table

    if args.scenes < 1:
        raise InputFileError(args.out, f"--scenes must be at least 1, got {args.scenes}")
    manifest = build_validation_set(args.out, scenes=args.scenes, seed=args.seed)
    say(args, format_table(manifest))
    return 0


def cmd_scan(args) -> int:
    from houseditto.assets.scene_spec import load_scene
    from houseditto.sim.camera import SensorNoise
    from houseditto.sim.sensing import SCAN_PRESETS, scan_scene
    from houseditto.sim.world import PyBulletWorld

    cfg = apply(SCAN_PRESETS[args.preset], args, SCAN_FLAGS)
    with PyBulletWorld(load_scene(args.scene)) as world:
        cloud = scan_scene(world, cfg, SensorNoise() if args.noise else None, args.seed, progress=not args.quiet)
    cloud.save(args.out)
    say(args, f"wrote {args.out}: {len(cloud):,} points from {cloud.meta['renders']} views")
    return 0


def cmd_view(args) -> int:
    from houseditto.errors import InputFileError
    from houseditto.pipeline.scene_model import SceneModel
    from houseditto.scan_io import read_cloud_file
    from houseditto.types import PointCloud
    from houseditto.viz.scene_views import write_cloud_viewer, write_twin_viewer

    src = Path(args.cloud)
    if args.png and not src.is_dir():
        raise InputFileError(src, "--png needs an output folder of `houseditto run`")
    if src.is_dir():  # an output folder of `houseditto run`
        from houseditto.outputs import check_output_file
        from houseditto.viz.snapshot import write_snapshot

        out = Path(args.out) if args.out else src / "viewer.html"
        if args.png:
            check_output_file(args.png)
        model = SceneModel.load(src)
        write_twin_viewer(model, out, f"{src.name}: discovered articulation")
        if args.png:
            write_snapshot(model, args.png, f"{src.name}: {len(model.parts)} parts")
            say(args, f"wrote {args.png}")
    else:
        if src.suffix.lower() == ".npz":
            cloud = PointCloud.load(src)
        elif src.suffix.lower() in (".ply", ".pcd"):
            cloud = read_cloud_file(src, args.up)
        else:
            raise InputFileError(src, "not a cloud (.npz, .ply, .pcd) or an output folder of `houseditto run`")
        out = Path(args.out) if args.out else src.with_suffix(".html")
        write_cloud_viewer(cloud, out, src.name)
    say(args, f"wrote {out}")
    return 0


def cmd_collect(args) -> int:
    from houseditto.assets.apartment import split_seed
    from houseditto.data.collect import collect
    from houseditto.data.exploration import CollectConfig

    cfg = apply(CollectConfig(), args, COLLECT_FLAGS)
    seeds = [split_seed(args.split, i) for i in args.scenes]
    m = collect(args.out, args.split, seeds, cfg, args.executor, args.workers, progress=not args.quiet)
    c = m["counts"]
    say(args, f"{args.out}: {c['scenes']} scenes, {c['tries']} tries ({c['positive_tries']} positive), "
              f"{c['articulation_samples']} articulation samples, {len(m['scene_seeds']['failed'])} failed")
    return 0


def cmd_mine(args) -> int:
    from houseditto.data.mining import MineConfig, mine

    t = mine(args.out, apply(MineConfig(), args, ("data", "weights")), args.scenes, args.workers,
             progress=not args.quiet)
    say(args, f"{args.out}: {t['scenes']} scenes, {t['hotspots']} hotspots tried ({t['positives']} moved a part), "
              f"{t['failed']} failed")
    return 0


def cmd_collect_verifier(args) -> int:
    from houseditto.assets.apartment import split_seed
    from houseditto.data.verifier_data import VerifierDataConfig, collect_verifier_data

    seeds = [split_seed(args.split, i) for i in args.scenes]
    cfg = apply(VerifierDataConfig(), args, ("world", "weights", "candidates", "random_candidates", "tile_candidates"))
    t = collect_verifier_data(args.out, args.split, seeds, cfg, args.workers, progress=not args.quiet)
    say(args, f"{args.out}: {t['scenes']} scenes, {t['hotspots']} hotspots tried ({t['positives']} moved a part), "
              f"{t['failed']} failed")
    return 0


def cmd_data_stats(args) -> int:
    from houseditto.data.stats import dataset_stats, format_stats

    print(format_stats(dataset_stats(args.dir)))
    return 0


def cmd_train_affordance(args) -> int:
    from houseditto.train.affordance import AffordanceTrainConfig, train_affordance

    cfg = apply(AffordanceTrainConfig(), args, AFFORDANCE_FLAGS)
    history = train_affordance(cfg, progress=not args.quiet)
    if history:
        last = history[-1]
        say(args, f"{cfg.out}: epoch {last['epoch']}, val AP {last['val_ap']:.3f}, F1 {last['val_f1']:.3f}, "
                  f"hotspot precision (proxy) {last['hotspot_precision_proxy']:.3f}")
    return 0


def cmd_train_articulation(args) -> int:
    from dataclasses import replace

    from houseditto.train.articulation import ArticulationTrainConfig, train_articulation

    cfg = apply(ArticulationTrainConfig(), args, RUN_FLAGS)
    net = apply(cfg.net, args, ("variant",))
    cfg = replace(cfg, net=net, out=args.out or f"runs/articulation_{net.variant}")
    history = train_articulation(cfg, progress=not args.quiet)
    if history:
        say(args, f"{cfg.out}: epoch {history[-1]['epoch']}, val IoU {history[-1].get('net_iou', float('nan')):.3f}")
    return 0


def cmd_train_verifier(args) -> int:
    from houseditto.train.verifier import VerifierTrainConfig, train_verifier

    cfg = apply(VerifierTrainConfig(), args, VERIFIER_FLAGS)
    history = train_verifier(cfg, progress=not args.quiet)
    if history:
        last = history[-1]
        say(args, f"{cfg.out}: epoch {last['epoch']}, val AP {last['val_ap']:.3f}, kept hotspots' precision "
                  f"{last['verified_precision']:.3f} ({last['verified_hotspots']}) vs affordance alone "
                  f"{last['affordance_precision']:.3f} ({last['affordance_hotspots']})")
    return 0


def cmd_hotspots(args) -> int:
    from houseditto.api import scan_hotspots
    from houseditto.outputs import check_output_file
    from houseditto.pipeline.hotspots import NMSConfig, save_hotspots
    from houseditto.pipeline.system import SystemConfig
    from houseditto.viz.scene_views import write_affordance_viewer

    html = Path(args.html) if args.html else Path(args.out).with_suffix(".html")
    check_output_file(args.out), check_output_file(html)  # before any compute
    system = apply(SystemConfig(), args, ("affordance_weights", "verifier_weights"))
    cfg = apply(NMSConfig(), args, ("min_score", "radius_m"))
    scan, scores, hotspots = scan_hotspots(args.scan, args.up, args.level, system, cfg, progress=not args.quiet)
    write_affordance_viewer(scan, scores, hotspots, html, f"hotspots: {Path(args.scan).name}")
    save_hotspots(args.out, hotspots, str(args.scan), cfg, verifier=system.verifier_weights or None)  # last
    say(args, f"wrote {args.out} ({len(hotspots)} hotspots, score ≥ {cfg.min_score}) and {html}")
    return 0


def cmd_run(args) -> int:
    from dataclasses import replace

    from houseditto.app import run_recorded, run_scene
    from houseditto.errors import InputFileError
    from houseditto.outputs import check_output_dir, staged_dir
    from houseditto.pipeline.system import PRESETS, default_scene
    from houseditto.threads import available_cores, limit_threads

    limit_threads(args.threads or available_cores())
    cfg = apply(PRESETS[args.preset], args, SYSTEM_FLAGS)
    cfg = replace(cfg, explore=apply(cfg.explore, args, ("max_hotspots_tried", "refine_rounds")))
    if (args.scan or args.interactions) and not (args.scan and args.interactions):
        raise InputFileError(args.scan or args.interactions, "--scan and --interactions go together")
    check_output_dir(args.out)
    scene = args.scene
    if not args.scan and scene is None:  # the generated default scene is an input: it goes to OUT/scene directly
        scene = default_scene(Path(args.out) / "scene")
    with staged_dir(args.out) as stage:  # filled into --out only when the whole run succeeded
        if args.scan:
            run_recorded(args.scan, args.interactions, stage, args.up, cfg, progress=not args.quiet, level=args.level)
        else:
            run_scene(scene, stage, cfg, progress=not args.quiet)
    if not args.quiet:
        print(Path(args.out, "report.md").read_text())
        print(f"outputs in {args.out}/: articulation.json, scene.urdf, viewer.html, report.md")
    return 0


def cmd_bench(args) -> int:
    from houseditto.speed import stage_report

    say(args, stage_report(args.scene, args.out, args.threads))
    return 0


def cmd_eval(args) -> int:
    import shlex
    import tempfile
    from dataclasses import replace

    from houseditto.assets.apartment import generate_apartment, split_seed, write_apartment
    from houseditto.assets.scene_spec import load_scene, resolve_scene_path
    from houseditto.errors import InputFileError
    from houseditto.eval.benchmark import BenchmarkConfig, run_benchmark
    from houseditto.eval.executors import ExecutorConfig
    from houseditto.eval.report import write_report

    if args.report_only:
        write_report(args.report_only)
        say(args, (Path(args.report_only) / "benchmark.md").read_text())
        return 0
    out = Path(args.out)
    command = "houseditto " + " ".join(shlex.quote(a) for a in args.argv)
    cfg = apply(BenchmarkConfig(), args, ("precision_top_n", "baselines"))
    system = cfg.system
    cfg = replace(cfg, system=replace(apply(system, args, ("noise",)),
                                      explore=apply(system.explore, args, ("max_hotspots_tried",))))
    executor = replace(apply(ExecutorConfig(), args, ("ray_address", "ray_cpus", "ray_memory_gb")),
                       name=args.executor, workers=args.workers)
    with tempfile.TemporaryDirectory(prefix="hd_eval_") as tmp:
        if args.scenes_dir:
            root = Path(args.scenes_dir)
            paths = sorted(root.glob("*/scene.json"))
            if (root / "scene.json").is_file():
                paths.insert(0, root / "scene.json")
            if not paths:
                raise InputFileError(root, "no scene.json in the folder or its subfolders")
            paths = [resolve_scene_path(p) for p in paths]
            for p in paths:  # someone else's scenes: every URDF and mesh must lie inside its scene folder
                load_scene(p, confine=True)
            source = f"scenes-dir {root.name}"
        else:
            paths, parts, i = [], 0, 0
            while (args.scenes and len(paths) < args.scenes) or (not args.scenes and parts < args.min_parts):
                seed = split_seed(args.split, i)
                paths.append(write_apartment(seed, Path(tmp) / f"{args.split}_{i:03d}"))
                parts += sum(len([j for j in p.model.joints if j.movable]) for p in generate_apartment(seed)[1])
                i += 1
            source = f"split {args.split}, scenes 0-{len(paths) - 1}"
            if args.split == "test":
                say(args, "the sealed test split: run once per release, with the committed code and weights "
                          "(README, Evaluation protocol)")
        run_benchmark(paths, out, cfg, command=command, progress=not args.quiet, executor=executor, source=source)
    say(args, (out / "benchmark.md").read_text())
    return 0
