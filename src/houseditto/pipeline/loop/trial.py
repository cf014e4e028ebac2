"""One try at a hotspot: observe, pull in the paper's directions until one moves, observe again.

A pull *succeeds* when the robot sees it — the gripper contact travelled ≥ ``moved_m`` **and** the
observed cloud changed (≥ ``changed_points`` points without a counterpart within ``changed_m``).
Simulator truth is never read. A pull that could not grasp (no room for the gripper) ends the try:
the other directions start from the same place.
"""

from __future__ import annotations

from dataclasses import dataclass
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
    contacts), the unit pull ``direction`` (3,) world frame and the successful ``pull``."""

    status: TrialStatus
    pulls: int
    interaction: Interaction | None = None
    direction: np.ndarray | None = None
    pull: PullObservation | None = None


def cloud_changed(before_xyz: np.ndarray, after_xyz: np.ndarray, cfg: ExploreConfig) -> bool:
    """Whether ≥ ``changed_points`` points of either cloud have no counterpart within ``changed_m``."""
    from houseditto.geometry import nn_tree

    gone = nn_tree(after_xyz).query(before_xyz, distance_upper_bound=cfg.changed_m)[0] > cfg.changed_m
    new = nn_tree(before_xyz).query(after_xyz, distance_upper_bound=cfg.changed_m)[0] > cfg.changed_m
    return int(gone.sum()) + int(new.sum()) >= cfg.changed_points


def try_hotspot(robot: Robot, h: Hotspot, cfg: ExploreConfig) -> TrialOutcome:
    """Pull ``h`` in ``cfg.directions`` (module docstring); the scene is left as the last pull left it."""
    before = robot.observe(h.point, h.normal)
    dirs = pull_directions(h.normal)
    for k, name in enumerate(cfg.directions):
        obs = robot.pull(h.point, h.normal, dirs[name], cfg.pull_m)
        if not obs.grasped:
            return TrialOutcome(TrialStatus.NO_ROOM, k + 1)
        if obs.gripper_displacement_m >= cfg.moved_m:
            after = robot.observe(h.point, h.normal)
            if not cloud_changed(before.cloud.xyz, after.cloud.xyz, cfg):
                return TrialOutcome(TrialStatus.NOTHING_MOVED, k + 1)
            interaction = Interaction(before, after, obs.contact_before, obs.contact_after)
            return TrialOutcome(TrialStatus.MOVED, k + 1, interaction, dirs[name], obs)
    return TrialOutcome(TrialStatus.NOTHING_MOVED, len(cfg.directions))
