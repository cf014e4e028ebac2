"""The Python API: the few calls a researcher makes with their own scans, clouds, robot or scenes.

    from houseditto.api import estimate_joint, run_recorded, run_scene, scan_hotspots

    found = scan_hotspots("scan.ply", up="y")              # a scan → where pulling should move a part
    joint = estimate_joint(before_xyz, after_xyz,          # two clouds of one pull → its joint
                           contact_before, contact_after)
    summary = run_scene("scene.json", "out")               # a simulated scene → poked, modelled, twin
    summary = run_recorded("scan.ply", "interactions", "out", up="y")  # real recordings → twin

Units and frames: metres; world frame z up (a y-up input is turned z-up as it is read, ``up="y"``);
angles in radians. Every setting is a field of :class:`~houseditto.pipeline.system.SystemConfig`
(frozen dataclasses, each field documented; ``dataclasses.replace`` to change one). Messages go to the
``houseditto`` logger (:mod:`logging`); nothing is printed. A robot of your own plugs into the loop
through :class:`houseditto.robot.Robot` (``observe``, ``pull``, ``reset``) and
:func:`houseditto.pipeline.loop.explore_hotspots`.
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np

from houseditto.app import run_recorded, run_scene
from houseditto.pipeline.system import SystemConfig

__all__ = ["ScanHotspots", "estimate_joint", "run_recorded", "run_scene", "scan_hotspots"]

DEFAULT = SystemConfig()

GREY = 0.5
"""Colour (each channel, 0–1) given to clouds passed without one."""
EYE_HEIGHT_M = 1.2
"""A scan without camera positions is taken as seen from one eye this high (m) above its centre."""


class ScanHotspots(NamedTuple):
    """What :func:`scan_hotspots` found: the ``scan`` as the networks saw it (z up, metres; smoothed
    when it was rough, :mod:`houseditto.pipeline.smoothing`), the affordance map's ``scores`` (N,) in
    [0, 1] over its points, and the ``hotspots`` (:class:`~houseditto.pipeline.hotspots.Hotspot`, best first)."""

    scan: object
    scores: np.ndarray
    hotspots: list


def scan_hotspots(scan, up: str = "z", level: bool = False, cfg: SystemConfig = DEFAULT,
                  nms=None, progress: bool = False) -> ScanHotspots:
    """Where pulling a scanned scene should move a part. ``scan``: a cloud file (PLY, PCD or NPZ) or a
    :class:`~houseditto.types.ScenePointCloud`; ``up``: the file's up axis ("z" or "y"); ``level``:
    fix millimetre units and bring the floor to z = 0 first (:func:`houseditto.scan_io.load_levelled_scan`);
    ``nms``: a :class:`~houseditto.pipeline.hotspots.NMSConfig` (default ``cfg.explore.nms``). The
    camera positions are the scan's ``meta["viewpoints"]`` (a PCD's ``VIEWPOINT``), else one eye
    :data:`EYE_HEIGHT_M` above the scan's centre. Bad files raise
    :class:`~houseditto.errors.InputFileError`; the weights are read before the scan, so a bad weights
    file fails first."""
    from dataclasses import replace

    from houseditto.pipeline.affordance_map import predict_affordance
    from houseditto.pipeline.smoothing import smooth_scan
    from houseditto.pipeline.system import load_affordance, load_verifier, scene_hotspots

    affordance, verifier = load_affordance(cfg.affordance_weights), load_verifier(cfg)
    if isinstance(scan, (str, Path)):
        from houseditto.scan_io import load_levelled_scan, load_scan

        scan = load_levelled_scan(scan, up)[0] if level else load_scan(scan, up)
    scan = smooth_scan(scan, cfg.smooth, cfg.scan)
    if not scan.meta.get("viewpoints"):
        centre = scan.xyz.mean(axis=0) if len(scan) else np.zeros(3)
        scan = replace(scan, meta={**scan.meta, "viewpoints": [[float(centre[0]), float(centre[1]), EYE_HEIGHT_M]]})
    if nms is not None:
        cfg = replace(cfg, explore=replace(cfg.explore, nms=nms))
    scores = predict_affordance(affordance, scan, cfg.block, progress)
    return ScanHotspots(scan, scores, scene_hotspots(scan, scores, cfg, verifier))


def estimate_joint(before_xyz, after_xyz, contact_before, contact_after, before_rgb=None, after_rgb=None,
                   eyes_before=None, eyes_after=None, cfg: SystemConfig = DEFAULT, estimator=None,
                   contact_path=None):
    """The joint of one pull from two partial clouds of the part's surroundings, before and after it
    moved: ``before_xyz`` (N, 3), ``after_xyz`` (M, 3) m, world frame z up; ``contact_before`` /
    ``contact_after`` (3,): where the hand or gripper touched the part and where that point ended up;
    ``*_rgb`` colours in [0, 1] (default grey); ``eyes_*`` (V, 3): positions of the cameras each cloud
    was fused from (with them the geometric stage also reasons about free space); ``contact_path``
    (K, 3): the contact's positions along the way, the hand's trajectory (with it a hinge is held to
    the arc the hand swept). Returns a
    :class:`~houseditto.types.JointEstimate` (type, unit axis, pivot, observed state, mobile masks
    over each cloud; the axis turned so that the state is the opening the contact's motion shows).
    ``estimator``: one from :func:`~houseditto.pipeline.system.load_estimator`,
    to keep between calls (default: ``cfg``'s, loaded each call)."""
    from houseditto.pipeline.loop.rounds import orient_opening
    from houseditto.pipeline.system import load_estimator
    from houseditto.robot import Interaction

    def points(xyz, name):
        xyz = np.asarray(xyz, np.float64)
        if xyz.ndim != 2 or xyz.shape[1] != 3 or len(xyz) == 0 or not np.isfinite(xyz).all():
            raise ValueError(f"{name} must be a non-empty (N, 3) array of finite coordinates, got {xyz.shape}")
        return xyz

    def cloud(xyz, rgb, name):
        xyz = points(xyz, name)
        return xyz, np.full(xyz.shape, GREY) if rgb is None else np.asarray(rgb, np.float64)

    (bx, brgb), (ax, argb) = cloud(before_xyz, before_rgb, "before_xyz"), cloud(after_xyz, after_rgb, "after_xyz")
    c0, c1 = (np.asarray(c, np.float64).reshape(3) for c in (contact_before, contact_after))
    eyes = None if eyes_before is None or eyes_after is None else (eyes_before, eyes_after)
    path = None if contact_path is None else points(contact_path, "contact_path")
    estimator = estimator or load_estimator(cfg)
    interaction = Interaction.of_arrays(bx, brgb, ax, argb, c0, c1, eyes, path)
    return orient_opening(estimator.estimate(interaction, c0), c0, c1)
