"""Ground-truth grasps: where and which way to pull a known part so that it opens.

Uses simulator truth (the part's points and joint); for data collection, tests and evaluation only,
never for the pipeline.
"""

from __future__ import annotations

import numpy as np

from houseditto.conventions import PULL_M, closest_point_on_line, quat_to_matrix, unit
from houseditto.geometry import estimate_normals
from houseditto.types import JointSpec, ObjectObservation


def opening_grasps(obs: ObjectObservation, part: int, joint: JointSpec, limit: int = 8):
    """Up to ``limit`` (point (3,), outward normal (3,), pull direction (3,)) candidates, best first.

    Revolute: a front-facing point of the part ~85% of the way out from the hinge, mid-height along
    the axis, pulled along ``u × r`` (the direction positive rotation moves it). Prismatic: the
    front-facing point nearest the part's centre, pulled along the axis.
    """
    cloud = obs.cloud
    mask = cloud.truth.part_index == part
    if mask.sum() < 10:
        return []
    normals = estimate_normals(cloud.xyz, obs.camera_eyes, at=np.flatnonzero(mask))
    pts = cloud.xyz[mask].astype(np.float64)
    centre = pts.mean(axis=0)
    to_cam = unit(np.mean(obs.camera_eyes, axis=0) - centre)
    facing = normals @ to_cam > 0.6
    if joint.is_prismatic:
        score = np.linalg.norm(pts - centre, axis=1)
        directions = np.repeat(joint.axis[None], len(pts), axis=0)
    else:
        foot = np.array([closest_point_on_line(p, joint.pivot, joint.axis) for p in pts])
        radius = np.linalg.norm(pts - foot, axis=1)
        along = np.abs((pts - centre) @ joint.axis)
        score = np.abs(radius - 0.85 * radius.max()) + 0.5 * along
        directions = np.cross(joint.axis, pts - foot)
        directions /= np.maximum(np.linalg.norm(directions, axis=1, keepdims=True), 1e-9)
    order = [i for i in np.argsort(score) if facing[i]]
    picked, out = [], []
    for i in order:
        if any(np.linalg.norm(pts[i] - pts[j]) < 0.04 for j in picked):
            continue
        picked.append(i)
        out.append((pts[i], normals[i], directions[i]))
        if len(out) == limit:
            break
    return out


def pull_open(gripper, obs: ObjectObservation, part: int, joint: JointSpec, distance_m: float = PULL_M):
    """Try the :func:`opening_grasps` candidates in order until one grasps; the first grasped
    :class:`~houseditto.types.PullResult`, or None when no candidate had room."""
    for point, normal, direction in opening_grasps(obs, part, joint):
        res = gripper.pull(point, normal, direction, distance_m)
        if res.observed.grasped:
            return res
    return None


def part_front_normal(world, joint: JointSpec) -> np.ndarray:
    """(3,) outward direction of a generated part's front: the object's +x, or up for lids."""
    if joint.child_link.startswith("lid"):
        return np.array([0.0, 0.0, 1.0])
    obj = world.scene.objects[joint.object_index]
    return quat_to_matrix(obj.orientation_xyzw) @ np.array([1.0, 0.0, 0.0])
