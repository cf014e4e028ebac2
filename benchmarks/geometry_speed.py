"""The geometric stage's cost and accuracy, against settings that spend less and a plain ICP.

    python benchmarks/geometry_speed.py --scenes 12 --parts 6 --out results/speed/geometry.json
    python benchmarks/geometry_speed.py --scenes 12 --parts 6 --noise default \
        --cache data/geometry_speed_noisy.npz --out results/speed/geometry_noisy.json

The interactions are :func:`articulation_eval.interactions` (val apartments, full-resolution explore and
refinement pulls; cached in ``--cache`` so that every method sees the same clouds, and a rerun skips the
collection; ``--noise NAME``: every look of the interactions through that sensor model,
:data:`~houseditto.sim.camera.NOISE_MODELS`, a fresh seed per look). Each method estimates every
interaction, interleaved (interaction by interaction, so the machine's load falls on all alike); per
method: seconds per estimate (median and mean), the ratio to ``default``, mobile IoU and axis errors
(deg; mean, median, 90th percentile, max) per joint type (:mod:`houseditto.eval.metrics`), and the axis
errors on :data:`RECORDED`'s noisy scan (:func:`recorded_axis_errors`). Methods: the shipped estimator
(network + geometric stage) with its :class:`~houseditto.pipeline.geometric.GeometryConfig` and with
cheaper ones (:data:`CHEAPER`), and *plain ICP*: trimmed point-to-point ICP
(:func:`houseditto.geometry.icp`) of the before points within ``reach_m`` of the contact onto the after
cloud, started at the contact's displacement, read as a screw (no segmentation, no starts, no
acceptance); and the shipped estimator with every :func:`houseditto.geometry.nn_tree` a SciPy tree
instead of pykdtree's (:data:`SCIPY_TREES`: the sliding-midpoint layout of
:func:`houseditto.geometry.scipy_tree`, the tree before 2026-12-25, and SciPy's default layout): the
same answers, so the same estimates (checked, ``identical_to_default``).
"""

from __future__ import annotations

import argparse
import functools
import sys
import time
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

import houseditto.geometry as geometry
from houseditto.eval.provenance import git_commit
from houseditto.geometry import scipy_tree
from houseditto.io_utils import atomic_write_json
from houseditto.pipeline.geometric import GeometryConfig

sys.path.insert(0, str(Path(__file__).parent))
import articulation_eval

CHEAPER: dict[str, dict] = {
    "fewer samples": {"start_samples": 150, "refine_samples": 1200, "score_samples": 800},
    "shorter ICP": {"start_iterations": 10, "refine_iterations": (25, 10)},
    "both": {"start_samples": 150, "refine_samples": 1200, "score_samples": 800,
             "start_iterations": 10, "refine_iterations": (25, 10)},
}
"""GeometryConfig overrides tried against the default."""


@contextmanager
def _looks_through(noise_name: str):
    """Within the block, the interactions' looks (:func:`houseditto.data.exploration.interaction_sample`
    and its refinement) go through the sensor model ``noise_name`` ('' : exact), seeds 0, 1, 2, …"""
    import itertools

    import houseditto.data.exploration as exploration
    from houseditto.sim.camera import noise_model

    shipped, seeds, noise = exploration.observe_object, itertools.count(), noise_model(noise_name)
    exploration.observe_object = lambda world, centre, normal, cfg: shipped(world, centre, normal, cfg, noise,
                                                                            seed=next(seeds))
    try:
        yield
    finally:
        exploration.observe_object = shipped


def _load_or_collect(cache: Path, scenes: int, parts: int, noise_name: str = "") -> list[dict]:
    if cache.exists():
        with np.load(cache, allow_pickle=False) as z:
            seen_through = str(z["noise"]) if "noise" in z.files else ""
            if seen_through != noise_name:
                raise SystemExit(f"{cache}: its interactions were seen through {seen_through!r}, not {noise_name!r}")
            n = int(z["count"])
            return [{k.split("/", 1)[1]: (z[k].item() if z[k].ndim == 0 else z[k]) for k in z.files
                     if k.startswith(f"{i}/")} for i in range(n)]
    with _looks_through(noise_name):
        samples = list(articulation_eval.interactions(scenes, parts))
    arrays = {"count": np.array(len(samples)), "noise": np.array(noise_name)}
    for i, s in enumerate(samples):
        arrays |= {f"{i}/{k}": np.asarray(v) for k, v in s.items()}
    cache.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(cache, **arrays)
    return samples


def plain_icp(s: dict, cfg: GeometryConfig):
    """The plain point-to-point ICP estimate of one interaction (module docstring)."""
    from houseditto.geometry import icp, screw_from_motion
    from houseditto.types import JointEstimate

    b, a = s["before_xyz"].astype(np.float64), s["after_xyz"].astype(np.float64)
    c0, c1 = np.asarray(s["contact_before"], np.float64), np.asarray(s["contact_after"], np.float64)
    near = np.linalg.norm(b - c0, axis=1) < cfg.reach_m
    fit = icp(b[near], a, init_t=c1 - c0, inlier_m=cfg.inlier_m)
    screw = screw_from_motion(fit.rotation, fit.translation, b[near].mean(axis=0))
    moved = np.linalg.norm(b @ fit.rotation.T + fit.translation - b, axis=1) > cfg.inlier_m
    return JointEstimate(screw.joint_type, screw.axis, screw.pivot, screw.state, near & moved,
                         np.zeros(len(a), bool), "plain icp", 1.0, fit.rmse_m, fit.inlier_ratio)


SCIPY_TREES = {"SciPy's sliding-midpoint tree": scipy_tree, "SciPy's default tree": cKDTree}
"""The SciPy layouts tried in place of :func:`houseditto.geometry.nn_tree`: method name → builder."""


@contextmanager
def _nn_tree_from(builder):
    """Within the block, :func:`houseditto.geometry.nn_tree` is ``builder`` (a :data:`SCIPY_TREES`
    value; the modules import ``nn_tree`` when called, so they all see the swap)."""
    shipped, geometry.nn_tree = geometry.nn_tree, builder
    try:
        yield
    finally:
        geometry.nn_tree = shipped


def _summary(rows: list[dict], seconds: list[float]) -> dict:
    out = {"n": len(rows), "seconds_median": float(np.median(seconds)), "seconds_mean": float(np.mean(seconds)),
           "iou": float(np.mean([r["iou"] for r in rows]))}
    for jt in ("prismatic", "revolute"):
        errs = [r["axis_deg"] for r in rows if r["joint_type"] == jt]
        stats = {"mean": np.mean, "median": np.median, "p90": lambda e: np.percentile(e, 90), "max": np.max}
        out[jt] = {"n": len(errs)} | {f"axis_deg_{k}": float(f(errs)) if errs else float("nan")
                                      for k, f in stats.items()}
    return out


RECORDED = Path(__file__).resolve().parents[1] / "examples" / "recorded_cabinet"
"""A person's pulls on a noisy scan (``examples/recorded_cabinet``): a drawer, then two doors."""


@functools.cache
def _recorded() -> list[tuple]:
    """:data:`RECORDED`'s interactions, each with its true joint axis (3,) z up (``truth.json`` lists the
    joints in the interactions' order, y up as they are), read once."""
    import json

    from houseditto.pipeline.recorded import load_interactions
    from houseditto.scan_io import to_z_up

    truth = json.loads((RECORDED / "truth.json").read_text())["joints"]
    return [(rec, to_z_up(np.asarray(j["axis"], np.float64)[None], "y")[0])
            for rec, j in zip(load_interactions(RECORDED / "interactions"), truth)]


def recorded_axis_errors(estimator) -> list[float]:
    """Axis error (deg) of ``estimator`` on each of :data:`RECORDED`'s interactions."""
    from houseditto.conventions import axis_angle_error

    return [float(np.degrees(axis_angle_error(estimator.estimate(rec, rec.contact_before).axis, axis)))
            for rec, axis in _recorded()]


def main(argv=None) -> int:
    import torch

    from houseditto.models.articulation import ArticulationNet
    from houseditto.pipeline.articulation import ArticulationEstimator
    from houseditto.weights import packaged

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", type=int, default=6)
    ap.add_argument("--parts", type=int, default=4)
    ap.add_argument("--cache", default="data/geometry_speed_interactions.npz")
    ap.add_argument("--out", default="results/speed/geometry.json")
    ap.add_argument("--noise", default="", help="sensor model of the interactions' looks (default: exact renders)")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    samples = _load_or_collect(Path(args.cache), args.scenes, args.parts, args.noise)
    model = ArticulationNet.from_checkpoint(packaged("articulation_full.pt"))
    base = GeometryConfig()
    methods = {"default": ArticulationEstimator(model, 1024, base)}
    methods |= {name: ArticulationEstimator(model, 1024, replace(base, **o)) for name, o in CHEAPER.items()}
    methods["plain icp"] = "plain icp"
    methods |= dict.fromkeys(SCIPY_TREES, methods["default"])
    rows = {m: [] for m in methods}
    seconds = {m: [] for m in methods}
    same = {name: [] for name in SCIPY_TREES}
    for s in samples:  # interleaved: every method on this interaction, then the next
        ests = {}
        for name, method in methods.items():
            t = time.perf_counter()
            if method == "plain icp":
                ests[name] = plain_icp(s, base)
            elif name in SCIPY_TREES:
                with _nn_tree_from(SCIPY_TREES[name]):
                    ests[name] = articulation_eval.estimate(method, s)
            else:
                ests[name] = articulation_eval.estimate(method, s)
            seconds[name].append(time.perf_counter() - t)
            rows[name].append(articulation_eval.score(ests[name], s))
        a = ests["default"]
        for name in SCIPY_TREES:
            b = ests[name]
            same[name].append(bool(np.array_equal(a.axis, b.axis) and np.array_equal(a.pivot, b.pivot)
                                   and np.array_equal(a.mobile_before, b.mobile_before)))
    table = {m: _summary(rows[m], seconds[m]) for m in methods}
    for name in SCIPY_TREES:
        table[name]["identical_to_default"] = all(same[name])
    for m, method in methods.items():
        if m != "plain icp":
            table[m]["recorded_axis_deg"] = recorded_axis_errors(method)
    ref = table["default"]["seconds_median"]
    print(f"{len(samples)} interactions ({args.scenes} val apartments, looks {args.noise or 'exact'}); axis "
          "errors in degrees: mean / median / 90th percentile / max\n\n"
          "| method | s per estimate (median) | × default | IoU | prismatic axis | revolute axis "
          "| recorded cabinet: drawer, doors |\n|---|---|---|---|---|---|---|")

    def errors(t: dict) -> str:
        return " / ".join(f"{t[f'axis_deg_{k}']:.2f}" for k in ("mean", "median", "p90", "max"))

    for m, t in table.items():
        t["speedup"] = ref / t["seconds_median"]
        recorded = ", ".join(f"{e:.2f}" for e in t.get("recorded_axis_deg", [])) or "—"
        print(f"| {m} | {t['seconds_median']:.2f} | {t['speedup']:.2f} | {t['iou']:.3f} | {errors(t['prismatic'])} | "
              f"{errors(t['revolute'])} | {recorded} |")
    for name in SCIPY_TREES:
        print(f"\n{name}: every estimate identical to the shipped one: {all(same[name])}")
    atomic_write_json(args.out, {"commit": git_commit(), "interactions": len(samples), "noise": args.noise,
                                 "methods": table, "cheaper": CHEAPER})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
