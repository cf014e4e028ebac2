"""Hotspot precision: the fraction of hotspots whose pull moves a part (judged by simulator truth).

Each hotspot is pulled from the same start state in the paper's directions (backward, left, right
w.r.t. its normal); it counts as a success when any pull moves some part past the thresholds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from houseditto.conventions import MOVED_PRISMATIC_M, MOVED_REVOLUTE_RAD
from houseditto.sim.gripper import FloatingBallGripper, PullConfig, pull_directions


@dataclass(frozen=True)
class HotspotOutcome:
    """``moved_part``: index into the world's joints of the part that moved (−1: none)."""

    success: bool
    grasped: bool
    moved_part: int


def judge_hotspots(world, hotspots, pull_m: float = 0.3,
                   directions=("backward", "left", "right")) -> list[HotspotOutcome]:
    gripper = FloatingBallGripper(world, PullConfig(distance_m=pull_m))
    start = world.save_state()
    out = []
    for h in hotspots:
        dirs = pull_directions(h.normal)
        grasped, moved = False, -1
        for name in directions:
            world.restore_state(start)
            res = gripper.pull(h.point, h.normal, dirs[name], pull_m)
            grasped |= res.observed.grasped
            if not res.observed.grasped:
                break
            parts = res.truth.moved_joints(world.joints, MOVED_REVOLUTE_RAD, MOVED_PRISMATIC_M)
            if parts:
                moved = parts[0]
                break
        out.append(HotspotOutcome(moved >= 0, grasped, moved))
    world.restore_state(start)
    return out


def precision(outcomes: list[HotspotOutcome]) -> float:
    return float(np.mean([o.success for o in outcomes])) if outcomes else float("nan")
