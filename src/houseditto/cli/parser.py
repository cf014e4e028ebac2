"""The ``houseditto`` argument parser. Config flags are generated from the config dataclasses'
source (:mod:`houseditto.cli.config_fields`): their help is the field's docstring and default."""

from __future__ import annotations

import argparse

import houseditto.cli.commands as c
from houseditto.cli.config_fields import Flag, add_flag, constant, preset_names

SCAN = ("houseditto.sim.sensing", "ScanConfig")
COLLECT = ("houseditto.data.exploration", "CollectConfig")
MINE = ("houseditto.data.mining", "MineConfig")
VERIFIER_DATA = ("houseditto.data.verifier_data", "VerifierDataConfig")
TRAIN_AFFORDANCE = ("houseditto.train.affordance", "AffordanceTrainConfig")
TRAIN_ARTICULATION = ("houseditto.train.articulation", "ArticulationTrainConfig")
TRAIN_VERIFIER = ("houseditto.train.verifier", "VerifierTrainConfig")
ARTICULATION_NET = ("houseditto.models.articulation", "ArticulationNetConfig")
NMS = ("houseditto.pipeline.hotspots", "NMSConfig")
SYSTEM = ("houseditto.pipeline.system", "SystemConfig")
EXPLORE = ("houseditto.pipeline.loop.config", "ExploreConfig")
BENCHMARK = ("houseditto.eval.benchmark", "BenchmarkConfig")
EXECUTOR = ("houseditto.eval.executors", "ExecutorConfig")
SPLITS = ["train", "val", "dev-test"]
"""Splits development verbs may generate (collection, scene): never the sealed test split
(:mod:`houseditto.assets.splits`; ``houseditto eval --split test`` alone generates it)."""
EVAL_SPLITS = ["val", "dev-test", "test"]


def _threads(text: str) -> int:
    """A ``--threads`` count: an integer ≥ 1."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {n}")
    return n


def _categories() -> list[str]:
    from houseditto.assets.furniture import ARTICULATED

    return list(ARTICULATED)


def _scenes_and_workers(s, what: str) -> None:
    s.add_argument("--split", choices=SPLITS, required=True)
    s.add_argument("--scenes", type=c.parse_range, required=True, help="scene indices START:END within the split")
    s.add_argument("--out", required=True, help=f"{what} folder (rerun to resume)")
    s.add_argument("--workers", type=int, default=2, help="local worker processes (default 2)")


def _training_flags(t, cfg, points_help: str | None = None, out: Flag | None = None) -> None:
    for name in ("data", "val"):
        add_flag(t, Flag(cfg, name))
    add_flag(t, out or Flag(cfg, "out"))
    for name in ("epochs", "batch_size", "lr"):
        add_flag(t, Flag(cfg, name))
    add_flag(t, Flag(cfg, "n_points", ("--points",), points_help or ""))
    for name in ("seed", "threads", "max_minutes"):
        add_flag(t, Flag(cfg, name))


def _train(s, common) -> None:
    train_sub = s.add_subparsers(dest="model", required=True, metavar="MODEL")
    t = train_sub.add_parser("affordance", parents=[common],
                             help="the affordance network (self-supervised or annotation labels)")
    _training_flags(t, TRAIN_AFFORDANCE)
    labels = constant("houseditto.data.datasets", "AFFORDANCE_LABELS")
    add_flag(t, Flag(TRAIN_AFFORDANCE, "label"), choices=list(labels))
    add_flag(t, Flag(TRAIN_AFFORDANCE, "mined"))
    add_flag(t, Flag(TRAIN_AFFORDANCE, "init", extra="fine-tuning"))
    add_flag(t, Flag(TRAIN_AFFORDANCE, "blocks_per_scene"))
    add_flag(t, Flag(TRAIN_AFFORDANCE, "colour_free_p"))
    t.set_defaults(func=c.cmd_train_affordance)

    t = train_sub.add_parser("articulation", parents=[common],
                             help="the Ditto-style articulation network (or an ablation)")
    add_flag(t, Flag(ARTICULATION_NET, "variant"), choices=list(constant(*ARTICULATION_NET[:1], "VARIANTS")))
    out = Flag(TRAIN_ARTICULATION, "out", extra="default runs/articulation_VARIANT", show_default=False)
    _training_flags(t, TRAIN_ARTICULATION, out=out)
    t.set_defaults(func=c.cmd_train_articulation)

    t = train_sub.add_parser("verifier", parents=[common], help="the hotspot verifier (a second look at each hotspot)")
    _training_flags(t, TRAIN_VERIFIER)
    add_flag(t, Flag(TRAIN_VERIFIER, "init", extra="fine-tuning"))
    add_flag(t, Flag(TRAIN_VERIFIER, "colour_free_p"))
    t.set_defaults(func=c.cmd_train_verifier)


def _run(s, common) -> None:
    presets = preset_names("houseditto.pipeline.system", "PRESETS")
    s.add_argument("--preset", choices=presets, default="default",
                   help=f"named settings (houseditto.pipeline.system.PRESETS): {', '.join(presets)} (default: default)")
    s.add_argument("--scene", default=None, help="scene.json, a folder holding one, or a lone .urdf "
                   "(the object lifted onto a floor at z = 0; default: the built-in demo apartment, in no split)")
    s.add_argument("--out", default="out", help="output folder (default out/)")
    s.add_argument("--scan", default=None, help="a real scan (.ply/.pcd/.npz, metres) instead of a simulated scene")
    s.add_argument("--interactions", default=None, help="folder with interactions.json (with --scan)")
    s.add_argument("--up", choices=["z", "y"], default="z", help="the scan's up axis (with --scan)")
    s.add_argument("--threads", type=_threads, default=None,
                   help="threads for torch and for the geometric stage's candidate fits, and (above 1) as many "
                        "processes rendering views beside this one: each runs side by side with the same results "
                        "(default: the cores this process may use; 1 when other jobs share the machine)")
    s.add_argument("--level", action="store_true",
                   help="with --scan: fix millimetre units and level the floor to z = 0 first; input_frame.json "
                        "gives the transform and the joints back in the scan's own frame")
    add_flag(s, Flag(EXPLORE, "max_hotspots_tried", ("--max-hotspots",)))
    add_flag(s, Flag(EXPLORE, "refine_rounds", help="refinement rounds per part"))
    add_flag(s, Flag(SYSTEM, "geometry", ("--no-geometry",), help="network estimate only (no geometric stage)"),
             action="store_const", const=False)
    _noise_flag(s)
    add_flag(s, Flag(SYSTEM, "seed"))
    for name in ("affordance_weights", "articulation_weights", "verifier_weights"):
        add_flag(s, Flag(SYSTEM, name))


def _noise_flag(s) -> None:
    names = preset_names("houseditto.sim.camera", "NOISE_MODELS")
    add_flag(s, Flag(SYSTEM, "noise", help="simulate sensor noise in every render: the sensor model MODEL "
                     f"(houseditto.sim.camera.NOISE_MODELS: {', '.join(names)}; without MODEL: default)",
                     show_default=False),
             nargs="?", const="default", choices=names, metavar="MODEL")


def _eval(s, common) -> None:
    s.add_argument("--split", choices=EVAL_SPLITS, default="val",
                   help="generated scenes: val (tuning; default), dev-test (debugging only, never reported as "
                        "held-out) or test (sealed: once per release, "
                        "`houseditto eval --split test --out results/test`)")
    s.add_argument("--scenes", type=int, default=0, help="number of scenes (default: enough for --min-parts)")
    s.add_argument("--min-parts", type=int, default=300, help="movable parts to cover (default 300)")
    s.add_argument("--scenes-dir", default=None, help="a folder of scene.json folders instead of --split")
    s.add_argument("--out", default="results/val", help="writes OUT/benchmark.md, OUT/benchmark.json and per-scene "
                   "results in OUT/benchmark_scenes/ (rerun to resume; default results/val)")
    s.add_argument("--report-only", default=None, metavar="OUT",
                   help="evaluate nothing: rebuild OUT/benchmark.json and .md from OUT/benchmark_scenes/*.json")
    add_flag(s, Flag(BENCHMARK, "precision_top_n", ("--top-n",)))
    add_flag(s, Flag(BENCHMARK, "baselines", ("--no-baselines",),
                     help="ours alone: skip the annotation-style map's two loops (about a third of the time; "
                          "Table I then has ours' rows only)"), action="store_const", const=False)
    add_flag(s, Flag(EXPLORE, "max_hotspots_tried", ("--max-hotspots",),
                     help="stop each loop after this many tried hotspots (0: no limit; a quick check, not a result)"))
    _noise_flag(s)
    s.add_argument("--executor", choices=["local", "ray"], default="local",
                   help="where scenes run: local processes (default) or a Ray cluster (the 'ray' extra)")
    s.add_argument("--workers", type=int, default=2, help="local: scenes evaluated at once, one process and one "
                   "thread each (default 2); ray: most scenes in flight (0: no cap)")
    add_flag(s, Flag(EXECUTOR, "ray_address"))
    add_flag(s, Flag(EXECUTOR, "ray_cpus"))
    add_flag(s, Flag(EXECUTOR, "ray_memory_gb", ("--ray-memory",)))


def _scene(s, common) -> None:
    s.add_argument("--seed", type=int, default=0, help="scene index within the split (default 0)")
    s.add_argument("--split", choices=SPLITS, default="dev-test",
                   help="train, val or dev-test (default dev-test; the sealed test split is eval's alone)")
    s.add_argument("--rooms", type=int, default=None, choices=range(1, 7), metavar="{1..6}",
                   help="number of rooms (default: from the seed)")
    s.add_argument("--category", default=None, choices=_categories(), metavar="CATEGORY",
                   help="write a single object of this category instead: " + ", ".join(_categories()))
    s.add_argument("--out", required=True, help="output folder")


def _validation_set(s, common) -> None:
    s.add_argument("--out", required=True, help="output folder: DIR/scene_NN/scene.json (+ meshes), manifest.json")
    s.add_argument("--scenes", type=int, default=10, help="number of scenes (default 10: 94 movable joints)")
    s.add_argument("--seed", type=int, default=0, help="seed of the whole set (default 0)")


def _scan(s, common) -> None:
    s.add_argument("scene", help="scene.json, a folder holding one, or a lone .urdf "
                   "(the object lifted onto a floor at z = 0)")
    s.add_argument("--out", required=True, help="output .npz")
    scan_presets = preset_names("houseditto.sim.sensing", "SCAN_PRESETS")
    s.add_argument("--preset", choices=scan_presets, default="default",
                   help="named scan settings (houseditto.sim.sensing.SCAN_PRESETS; default: default); "
                        "the flags below override it")
    add_flag(s, Flag(SCAN, "stride_m", ("--stride",)))
    add_flag(s, Flag(SCAN, "width"))
    add_flag(s, Flag(SCAN, "height"))
    add_flag(s, Flag(SCAN, "voxel_m", ("--voxel",)))
    s.add_argument("--noise", action="store_true", help="apply the sensor-noise model")
    s.add_argument("--seed", type=int, default=0, help="noise seed")


def _collect(s, common) -> None:
    _scenes_and_workers(s, "dataset")
    s.add_argument("--executor", choices=["local", "ray"], default="local")
    for name in c.COLLECT_FLAGS:
        add_flag(s, Flag(COLLECT, name))


def _mine(s, common) -> None:
    add_flag(s, Flag(MINE, "data"))
    add_flag(s, Flag(MINE, "weights"))
    s.add_argument("--scenes", type=c.parse_range, default=None, help="positions START:END in the dataset (all)")
    s.add_argument("--out", required=True, help="hard-example folder (rerun to resume)")
    s.add_argument("--workers", type=int, default=2, help="local worker processes (default 2)")


def _collect_verifier(s, common) -> None:
    _scenes_and_workers(s, "verifier data")
    add_flag(s, Flag(VERIFIER_DATA, "world"))
    add_flag(s, Flag(VERIFIER_DATA, "weights"))
    add_flag(s, Flag(VERIFIER_DATA, "candidates"))
    add_flag(s, Flag(VERIFIER_DATA, "random_candidates"))
    add_flag(s, Flag(VERIFIER_DATA, "tile_candidates"))


def _hotspots(s, common) -> None:
    s.add_argument("scan", help="a scene scan: .npz from `houseditto scan`, or a .ply/.pcd (metres)")
    s.add_argument("--out", required=True, help="hotspots.json (world frame, metres)")
    add_flag(s, Flag(SYSTEM, "affordance_weights", ("--weights",)))
    add_flag(s, Flag(SYSTEM, "verifier_weights", ("--verifier",)))
    s.add_argument("--up", choices=["z", "y"], default="z", help="the scan's up axis")
    s.add_argument("--level", action="store_true",
                   help="fix millimetre units and level the floor to z = 0 first (hotspots in that frame)")
    add_flag(s, Flag(NMS, "min_score"))
    add_flag(s, Flag(NMS, "radius_m", ("--radius",)))
    s.add_argument("--html", default=None, help="viewer page (default: beside --out)")


def _data(s, common) -> None:
    data_sub = s.add_subparsers(dest="data_verb", required=True, metavar="TOOL")
    d = data_sub.add_parser("stats", parents=[common], help="class balance, per-category counts, motion histograms")
    d.add_argument("dir", help="a dataset folder written by `houseditto collect`")
    d.set_defaults(func=c.cmd_data_stats)


def _bench(s, common) -> None:
    s.add_argument("--scene", default=None, help="scene.json, a folder holding one, or a lone .urdf "
                   "(default: the built-in demo apartment)")
    s.add_argument("--out", default="results/speed", help="writes OUT/stages.md and OUT/stages.json "
                   "(default results/speed)")
    s.add_argument("--threads", type=_threads, default=1,
                   help="threads for torch and the geometric stage, and (above 1) render helper processes "
                        "(default 1, as benchmark workers run)")


def _view(s, common) -> None:
    s.add_argument("cloud", help="a cloud (.npz written by `houseditto scan`, .ply, .pcd) or an output folder "
                                 "of `houseditto run`")
    s.add_argument("--up", choices=["z", "y"], default="z",
                   help="up axis of a .ply / .pcd (default z)")
    s.add_argument("--out", default=None, help="output .html (default: beside the cloud; a folder's viewer.html)")
    s.add_argument("--png", default=None, help="an output folder only: also a still picture (two views, parts "
                                               "opened, axes, labels; needs matplotlib)")


VERBS = {
    "scene": ("generate an apartment (or one object) as DIR/scene.json + URDFs", _scene, c.cmd_scene),
    "validation-set": ("write the independent validation source: free-standing, untextured, mesh-built scenes "
                       "never trained on (eval --scenes-dir DIR measures generalisation)", _validation_set,
                       c.cmd_validation_set),
    "scan": ("scan a scene into a fused point cloud (.npz)", _scan, c.cmd_scan),
    "collect": ("exploration-driven data collection (resumable)", _collect, c.cmd_collect),
    "mine": ("hard examples: pull a model's own hotspots on training scans (resumable)", _mine, c.cmd_mine),
    "collect-verifier": ("the verifier's data: pull the affordance net's hotspots on fresh scenes, keep the scan "
                         "around each (resumable)", _collect_verifier, c.cmd_collect_verifier),
    "train": ("train a network (CPU; rerun with the same --out to resume)", _train, None),
    "hotspots": ("affordance map + point NMS: where to poke a scan", _hotspots, c.cmd_hotspots),
    "run": ("scan, poke and model a scene: articulation.json, scene.urdf, viewer.html", _run, c.cmd_run),
    "eval": ("benchmark: the paper's Tables I and II on a split's scenes (resumable)", _eval, c.cmd_eval),
    "bench": ("time every stage of `houseditto run` on a scene: a table of where the time goes", _bench,
              c.cmd_bench),
    "data": ("dataset tools", _data, None),
    "view": ("write a self-contained HTML viewer of a cloud (.npz, .ply, .pcd) or a run's output folder", _view,
             c.cmd_view),
}
"""verb → (help, the function that adds its arguments, its command)."""


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The parser; ``only``: add the arguments of this verb alone (the others keep just their help
    line, which is all ``houseditto --help`` shows), so a command line parses without reading every
    config's source. ``None``: every verb complete."""
    from houseditto import __version__

    p = argparse.ArgumentParser(
        prog="houseditto", description="Build the articulation model of an indoor scene by interacting with it.")
    p.add_argument("--quiet", action="store_true", help="no progress bars or messages")
    p.add_argument("--version", action="version", version=f"houseditto {__version__}")
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--quiet", action="store_true", default=argparse.SUPPRESS,
                        help="no progress bars or messages")
    sub = p.add_subparsers(dest="verb", required=True, metavar="VERB")
    for verb, (text, populate, command) in VERBS.items():
        s = sub.add_parser(verb, parents=[common], help=text, description=text)
        if only is None or only == verb:
            populate(s, common)
        if command is not None:
            s.set_defaults(func=command)
    return p
