"""One try at a hotspot: observe, pull in the paper's directions until one moves, observe again.

A pull *succeeds* when the robot sees it — the gripper contact travelled ≥ ``moved_m`` **and** the
observed cloud changed (≥ ``changed_points`` points without a counterpart within ``changed_m``).
Simulator truth is never read. A pull that could not grasp (no room for the gripper) ends the try:
the other directions start from the same place.

Before the pulls the hotspot is *settled* on the close look (:func:`settle_on_surface`): a scan
seen from metres away can place it centimetres off the surface under depth noise, where the gripper
finds nothing to grasp; the close look (0.75 m, depth frames averaged) sees the surface itself. A
hotspot already on a seen surface is pulled where it is.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from enum import StrEnum

import numpy as np

from houseditto.pipeline.hotspots import Hotspot
from houseditto.pipeline.loop.config import ExploreConfig
from houseditto.robot import Interaction, Robot
from houseditto.sim.gripper import pull_directions
from houseditto.types import PullObservation


class TrialStatus(StrEnum):
    MOVED = "moved"
    """A pull moved the contact and the cloud changed: a part moved."""
    NO_ROOM = "no room"
    """The gripper could not be placed at the hotspot."""
    NOTHING_MOVED = "nothing moved"
    """Every direction was pulled (or one moved the contact without changing the cloud)."""


@dataclass(frozen=True)
class TrialOutcome:
    """What a try at a hotspot gave: ``pulls`` made; on success, the ``interaction`` (observations and
    contacts), the unit pull ``direction`` (3,) world frame and the successful ``pull``;
    ``hotspot``: where it pulled (the hotspot settled on the close look, :func:`settle_on_surface`)."""

    status: TrialStatus
    pulls: int
    interaction: Interaction | None = None
    direction: np.ndarray | None = None
    pull: PullObservation | None = None
    hotspot: Hotspot | None = None


def cloud_changed(before_xyz: np.ndarray, after_xyz: np.ndarray, cfg: ExploreConfig) -> bool:
    """Whether ≥ ``changed_points`` points of either cloud have no counterpart within ``changed_m``."""
    from houseditto.geometry import nn_tree

    gone = nn_tree(after_xyz).query(before_xyz, distance_upper_bound=cfg.changed_m)[0] > cfg.changed_m
    new = nn_tree(before_xyz).query(after_xyz, distance_upper_bound=cfg.changed_m)[0] > cfg.changed_m
    return int(gone.sum()) + int(new.sum()) >= cfg.changed_points


def settle_on_surface(h: Hotspot, seen: np.ndarray, cfg: ExploreConfig) -> Hotspot:
    """``h`` on the surface of ``seen`` (M, 3), the close look before the pull: unchanged when the
    nearest seen point lies within ``cfg.settle_on_m`` (on the surface) or farther than
    ``settle_reach_m`` (nothing there to settle on); else moved along its normal line to the median
    position of the seen points near that line (within ±``settle_reach_m``; unchanged when fewer than
    ``settle_min_points`` lie there), its normal then the surface's there (PCA within
    ``settle_normal_m``, turned the scan normal's way). On the validation source at depth σ 5 mm it
    rescued the grasps the scan had put 2–4 cm off a front (scene 08: 4 → 6 of 8 parts found; scene
    03: 2 → 3 of 7); without noise no hotspot is more than 1.5 cm from the close look (scene 08: the
    same 44 tries)."""
    from houseditto.geometry import nn_tree

    seen = np.asarray(seen, np.float64)
    if len(seen) < cfg.settle_min_points:
        return h
    tree = nn_tree(seen)
    p, n = np.asarray(h.point, np.float64), np.asarray(h.normal, np.float64)
    gap = tree.query(p)[0]
    if gap <= cfg.settle_on_m or gap > cfg.settle_reach_m:
        return h
    rel = seen[tree.query_ball_point(p, np.hypot(cfg.settle_reach_m, cfg.settle_line_m))] - p
    along = rel @ n
    on_line = (np.abs(along) <= cfg.settle_reach_m) & (np.linalg.norm(rel - along[:, None] * n, axis=1)
                                                       <= cfg.settle_line_m)
    if on_line.sum() < cfg.settle_min_points:
        return h
    point = p + float(np.median(along[on_line])) * n
    near = seen[tree.query_ball_point(point, cfg.settle_normal_m)]
    if len(near) < cfg.settle_min_points:
        return replace(h, point=point)
    normal = np.linalg.svd(near - near.mean(axis=0), full_matrices=False)[2][2]
    return replace(h, point=point, normal=normal if normal @ n >= 0 else -normal)


def try_hotspot(robot: Robot, h: Hotspot, cfg: ExploreConfig) -> TrialOutcome:
    """Pull ``h`` in ``cfg.directions`` (module docstring), settled on the close look first; the scene
    is left as the last pull left it. Both looks are taken from the cameras placed for ``h``."""
    before = robot.observe(h.point, h.normal)
    at = settle_on_surface(h, before.cloud.xyz, cfg)
    dirs = pull_directions(at.normal)
    for k, name in enumerate(cfg.directions):
        obs = robot.pull(at.point, at.normal, dirs[name], cfg.pull_m)
        if not obs.grasped:
            return TrialOutcome(TrialStatus.NO_ROOM, k + 1, hotspot=at)
        if obs.gripper_displacement_m >= cfg.moved_m:
            after = robot.observe(h.point, h.normal)
            if not cloud_changed(before.cloud.xyz, after.cloud.xyz, cfg):
                return TrialOutcome(TrialStatus.NOTHING_MOVED, k + 1, hotspot=at)
            interaction = Interaction(before, after, obs.contact_before, obs.contact_after, obs.contact_path)
            return TrialOutcome(TrialStatus.MOVED, k + 1, interaction, dirs[name], obs, at)
    return TrialOutcome(TrialStatus.NOTHING_MOVED, len(cfg.directions), hotspot=at)
