"""Ground truth of a generated object's movable joints in the world frame, from its model and pose."""

from __future__ import annotations

import numpy as np

from houseditto.assets.urdf_model import ArticulatedModel
from houseditto.conventions import closest_point_on_line, quat_to_matrix
from houseditto.types import JointSpec


def model_joints_world(model: ArticulatedModel, object_index: int, position, quat_xyzw,
                       scale: float = 1.0) -> list[JointSpec]:
    """One :class:`JointSpec` per movable joint, at the closed state.

    ``position`` (3,) m and ``quat_xyzw`` (4,) place the object frame in the world; ``link_index``
    is the PyBullet link index (URDF joints in file order, base excluded).
    """
    rot = quat_to_matrix(quat_xyzw)
    pos = np.asarray(position, dtype=np.float64)
    out = []
    for link_index, j in enumerate(model.joints):
        if not j.movable:
            continue
        origin = model.link_origin(j.child)
        lo, hi = model.link(j.child).bounds()
        centre_obj = origin + (lo + hi) / 2.0
        axis = rot @ np.asarray(j.axis, dtype=np.float64)
        pivot_obj = origin * scale
        centre = rot @ (centre_obj * scale) + pos
        pivot = rot @ pivot_obj + pos
        pivot = closest_point_on_line(centre, pivot, axis)
        out.append(JointSpec(
            name=f"{model.name}/{j.name}", object_index=object_index, object_name=model.name,
            category=model.category, joint_type=j.joint_type, axis=axis / np.linalg.norm(axis), pivot=pivot,
            lower=float(j.lower), upper=float(j.upper) * (scale if j.joint_type == "prismatic" else 1.0),
            child_link=j.child, link_index=link_index, part_centre=centre))
    return out
