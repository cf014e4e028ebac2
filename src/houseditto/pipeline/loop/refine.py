"""Refinement rounds, as in the paper: re-grasp the part where the estimate says it moves most, pull
it along the estimated motion, observe, re-estimate — until the joint settles or the part stops.

From the current estimate: a door is grasped at the predicted-mobile point ``grasp_reach_fraction``
of the part's reach from the estimated hinge, near mid-height, and pulled along ``u × r``; a drawer
at the mobile point nearest the last contact, along ``u``. Rounds stop when the axis changed by <
``converge_deg`` and the pivot by < ``converge_m``, after ``refine_rounds``, or when a pull cannot
move the contact ``limit_m`` (or stalls early): the part is at its limit. The front's normal is
carried along by each estimated motion (the grasp of the next round lies on the same front), which
is steadier than a normal fitted at a point near the front's edge.
"""

from __future__ import annotations

import numpy as np

from houseditto.conventions import PRISMATIC, axis_angle_error, closest_point_on_line, unit
from houseditto.pipeline.geometric import motion_of
from houseditto.pipeline.loop.config import ExploreConfig
from houseditto.pipeline.loop.rounds import Round, estimate_round, mobile_segment
from houseditto.robot import Interaction, Robot
from houseditto.types import JointEstimate


def refinement_grasp(est: JointEstimate, before_xyz: np.ndarray, after_xyz: np.ndarray, contact,
                     cfg: ExploreConfig) -> tuple[int, np.ndarray] | None:
    """(index into ``after_xyz``, unit pull direction) for the next round, or None without enough
    mobile points (module docstring). Mobile points that the estimated motion maps back onto a mobile
    point of the before cloud (within ``consistent_m``) are preferred: interior surfaces revealed by
    the opening are not the part. When too few qualify (a poor first estimate), any mobile point
    does — a new round is how it gets better."""
    from houseditto.geometry import nn_tree

    if est.mobile_before.sum() < cfg.min_mobile_points:
        return None
    r, t = motion_of(est)
    mobile = np.flatnonzero(est.mobile_after)
    back = (after_xyz[mobile].astype(np.float64) - t) @ r
    consistent = mobile[nn_tree(before_xyz[est.mobile_before]).query(back)[0] < cfg.consistent_m]
    mobile = consistent if len(consistent) >= cfg.min_mobile_points else mobile
    if len(mobile) < cfg.min_mobile_points:
        return None
    pts = after_xyz[mobile].astype(np.float64)
    if est.joint_type == PRISMATIC:
        i = int(np.argmin(np.linalg.norm(pts - contact, axis=1)))
        return int(mobile[i]), est.axis
    foot = est.pivot + np.outer((pts - est.pivot) @ est.axis, est.axis)
    radius = np.linalg.norm(pts - foot, axis=1)
    along = (pts - pts.mean(axis=0)) @ est.axis
    reach = cfg.grasp_reach_fraction * np.percentile(radius, cfg.grasp_reach_percentile)
    i = int(np.argmin(np.abs(radius - reach) + cfg.grasp_height_weight * np.abs(along)))
    return int(mobile[i]), unit(np.cross(est.axis, pts[i] - foot[i]))


def joint_changed(a: JointEstimate, b: JointEstimate, centre, cfg: ExploreConfig) -> bool:
    """Whether two rounds' joints differ by more than the convergence thresholds (at ``centre``)."""
    if a.joint_type != b.joint_type or np.rad2deg(axis_angle_error(a.axis, b.axis)) >= cfg.converge_deg:
        return True
    if a.joint_type == PRISMATIC:
        return False
    pa = closest_point_on_line(centre, a.pivot, a.axis)
    pb = closest_point_on_line(centre, b.pivot, b.axis)
    return float(np.linalg.norm(pa - pb)) >= cfg.converge_m


def refine(robot: Robot, estimator, first: Round, normal, cfg: ExploreConfig) -> tuple[list[Round], bool]:
    """The rounds of one part, ``first`` first (module docstring), and whether the part was found at
    its limit. ``normal``: the unit normal (3,) of the surface first grasped."""
    from houseditto.geometry import estimate_normals

    rounds = [first]
    segment = mobile_segment(first.estimate, first.interaction.before.cloud.xyz, first.interaction.contact_before,
                             cfg)
    centre = segment.mean(axis=0) if len(segment) else np.asarray(first.interaction.contact_before, np.float64)
    n = unit(normal)
    for _ in range(cfg.refine_rounds):
        last = rounds[-1]
        est, seen = last.estimate, last.interaction
        grasp = refinement_grasp(est, seen.before.cloud.xyz, seen.after.cloud.xyz, seen.contact_after, cfg)
        if grasp is None:
            return rounds, False
        idx, pull_dir = grasp
        p = seen.after.cloud.xyz[idx].astype(np.float64)
        n = unit(motion_of(est)[0] @ n)
        before = robot.observe(p, n)
        pull = robot.pull(p, n, pull_dir, cfg.refine_pull_m)
        if not pull.grasped and seen.after.eyes is not None:
            # a poor estimate carries the normal off the front: fit one to the cloud there and retry
            n = estimate_normals(seen.after.cloud.xyz, seen.after.eyes, at=np.array([idx]))[0]
            before = robot.observe(p, n)
            pull = robot.pull(p, n, pull_dir, cfg.refine_pull_m)
        if not pull.grasped:
            return rounds, False
        if pull.gripper_displacement_m < cfg.limit_m:
            return rounds, True
        after = robot.observe(p, n)
        rounds.append(estimate_round(estimator, Interaction(before, after, pull.contact_before, pull.contact_after,
                                                                 pull.contact_path),
                                     p, n, pull_dir))
        if pull.stalled and pull.path_length_m < cfg.stall_fraction * cfg.refine_pull_m:
            return rounds, True
        if not joint_changed(est, rounds[-1].estimate, centre, cfg):
            return rounds, False
    return rounds, False
