"""Units, frames, joint parametrisation and tolerances: the one place they are defined.

* Units: metres and radians internally; reports print degrees.
* World frame: right-handed, z up, the floor at z = 0.
* Quaternions: ``(x, y, z, w)`` order everywhere (PyBullet's order); :func:`quat_to_matrix` and
  :func:`matrix_to_quat` are the only conversions.
* Object frame of a generated asset: origin at the centre of its footprint on the floor, the front
  (doors, drawer fronts) facing ``+x``, width along ``y``, height along ``z``.
* Prismatic joint: unit axis ``u`` (world frame), state ``s`` = signed translation in metres along ``u``.
* Revolute joint: unit axis ``u``, pivot ``q`` (any point on the axis; we store the point of the axis
  closest to the part's centre), state ``s`` = signed rotation in radians, right-hand rule about ``u``.
* Generated joints open with positive state: limits are ``[0, upper]``.
* Axis sign: ``u`` and ``-u`` are the same line; angle errors use ``min(θ, π − θ)``.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

REVOLUTE = "revolute"
PRISMATIC = "prismatic"
JOINT_TYPES = (REVOLUTE, PRISMATIC)

VOXEL_SIZE_M = 0.015
"""Default voxel edge for fused clouds (metres), as in the reference scans."""

MOVED_REVOLUTE_RAD = np.deg2rad(15.0)
"""A revolute part counts as moved when it turned more than this (radians)."""
MOVED_PRISMATIC_M = 0.05
"""A prismatic part counts as moved when it slid more than this (metres)."""
PULL_M = 0.3
"""How far a pull moves the grasped contact (m): the paper's pull, used by the loop, data and benchmarks."""


def quat_to_matrix(quat_xyzw) -> np.ndarray:
    """(4,) quaternion in (x, y, z, w) order → (3, 3) float64 rotation matrix."""
    return Rotation.from_quat(np.asarray(quat_xyzw, dtype=np.float64)).as_matrix()


def matrix_to_quat(matrix) -> np.ndarray:
    """(3, 3) rotation matrix → (4,) quaternion in (x, y, z, w) order."""
    return Rotation.from_matrix(np.asarray(matrix, dtype=np.float64)).as_quat()


def yaw_to_quat(yaw_rad: float) -> np.ndarray:
    """Rotation about world z by ``yaw_rad`` radians → (x, y, z, w) quaternion."""
    return np.array([0.0, 0.0, np.sin(yaw_rad / 2.0), np.cos(yaw_rad / 2.0)])


def unit(v) -> np.ndarray:
    """Return ``v / |v|`` as float64; raises ValueError on a zero or non-finite vector."""
    v = np.asarray(v, dtype=np.float64)
    n = float(np.linalg.norm(v))
    if not np.isfinite(n) or n < 1e-12:
        raise ValueError(f"cannot normalise vector {v.tolist()}")
    return v / n


def axis_angle_error(u_pred, u_true) -> float:
    """Sign-invariant angle between two axis directions, radians in [0, π/2]."""
    c = abs(float(np.dot(unit(u_pred), unit(u_true))))
    return float(np.arccos(np.clip(c, 0.0, 1.0)))


def point_line_distance(point, line_point, line_dir) -> float:
    """Distance (m) from ``point`` to the infinite line through ``line_point`` along ``line_dir``."""
    d = unit(line_dir)
    r = np.asarray(point, dtype=np.float64) - np.asarray(line_point, dtype=np.float64)
    return float(np.linalg.norm(r - np.dot(r, d) * d))


def closest_point_on_line(point, line_point, line_dir) -> np.ndarray:
    """(3,) point of the line through ``line_point`` along ``line_dir`` closest to ``point``."""
    d = unit(line_dir)
    q = np.asarray(line_point, dtype=np.float64)
    return q + np.dot(np.asarray(point, dtype=np.float64) - q, d) * d


def line_line_distance(p1, u1, p2, u2) -> float:
    """Closest-approach distance (m) between two infinite lines (Plücker form, parallel-safe)."""
    u1, u2 = unit(u1), unit(u2)
    p1, p2 = np.asarray(p1, dtype=np.float64), np.asarray(p2, dtype=np.float64)
    n = np.cross(u1, u2)
    nn = float(np.linalg.norm(n))
    if nn < 1e-9:
        return point_line_distance(p2, p1, u1)
    return float(abs(np.dot(p2 - p1, n)) / nn)


def axis_position_error_at_part(part_centre, true_pivot, true_axis, pred_pivot, pred_axis) -> float:
    """Revolute position error *at the part* (m).

    Distance from the point of the true axis nearest ``part_centre`` to the predicted axis line.
    Unlike :func:`line_line_distance`, nearly parallel axes that cross far from the part are not
    scored as perfect.
    """
    anchor = closest_point_on_line(part_centre, true_pivot, true_axis)
    return point_line_distance(anchor, pred_pivot, pred_axis)
