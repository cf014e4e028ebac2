"""A scripted robot for the loop's tests: no simulator, a door that turns exactly as pulled.

The scripted scene: a wall (plane x = 0, y in [-0.6, 1.4], z in [0, 1.2]) with a door in front of it
(plane x = 0.02, y in [0, 0.4], z in [0.2, 0.8]) hinged about the vertical line x = 0.02, y = 0,
opening outwards (−z turn) up to 90°. Pulling a point of the door moves it along its arc by the pulled distance; pulling
the wall moves nothing; below z = 0.1 there is no room for the gripper. Observations are every point
within 0.75 m of the centre (the cloud a perfect sensor would fuse); the estimator is the geometric
stage alone, so the joints come from the clouds the robot produced.
"""

from __future__ import annotations

import numpy as np

from houseditto.pipeline.hotspots import Hotspot
from houseditto.robot import Observation
from houseditto.types import PointCloud, PullObservation

HINGE = np.array([0.02, 0.0, 0.0])
LIMIT_RAD = np.pi / 2
FACING = np.array([1.0, 0.0, 0.0])


def _grid(a, b, fixed, axes):
    """Points of a grid over ``a`` × ``b`` on the plane where coordinate ``axes[2]`` is ``fixed``."""
    u, v = np.meshgrid(a, b)
    out = np.zeros((u.size, 3))
    out[:, axes[0]], out[:, axes[1]], out[:, axes[2]] = u.ravel(), v.ravel(), fixed
    return out


STEP = 0.02
WALL = _grid(np.arange(-0.6, 1.4, STEP), np.arange(0.0, 1.2, STEP), 0.0, (1, 2, 0))
WALL = WALL[~((WALL[:, 1] > -0.01) & (WALL[:, 1] < 0.41) & (WALL[:, 2] > 0.19) & (WALL[:, 2] < 0.81))]
_ys, _zs, _xs = np.arange(0.01, 0.4, STEP), np.arange(0.21, 0.8, STEP), np.array([0.005, 0.015])
DOOR = np.concatenate([_grid(_ys, _zs, 0.02, (1, 2, 0)),  # the front
                       _grid(_xs, _zs, 0.4, (0, 2, 1)),  # the free edge
                       _grid(_xs, _ys, 0.2, (0, 1, 2)), _grid(_xs, _ys, 0.8, (0, 1, 2))])  # bottom and top edges


def _turn(points, angle):
    c, s = np.cos(angle), np.sin(angle)
    r = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return (points - HINGE) @ r.T + HINGE


class ScriptedRobot:
    """Satisfies :class:`houseditto.types.Robot` for the scripted scene (module docstring)."""

    def __init__(self):
        self.angle, self.pulls, self.observations = 0.0, 0, 0

    def door(self):
        return _turn(DOOR, -self.angle)

    def observe(self, centre, normal):
        self.observations += 1
        pts = np.concatenate([WALL, self.door()])
        pts = pts[np.linalg.norm(pts - centre, axis=1) < 0.75]
        return Observation(PointCloud(pts, np.full_like(pts, 0.5)), np.asarray(centre, float)[None] + 0.75 * FACING)

    def pull(self, point, normal, direction, distance_m):
        self.pulls += 1
        point = np.asarray(point, float)
        if point[2] < 0.1:
            return PullObservation(False, point, point, 0.0, 0.0, False, 0)
        on_door = np.min(np.linalg.norm(self.door() - point, axis=1)) < STEP
        radius = np.linalg.norm((point - HINGE)[:2])
        opening = -np.cross([0.0, 0.0, 1.0], point - HINGE)
        if not on_door or radius < 0.02 or np.dot(direction, opening) <= 0:
            return PullObservation(True, point, point, 0.0, 0.0, True, 1)
        turn = min(distance_m / radius, LIMIT_RAD - self.angle)
        self.angle += turn
        after = _turn(point[None], -turn)[0]
        return PullObservation(True, point, after, float(np.linalg.norm(after - point)), radius * turn,
                               turn < distance_m / radius, 1)

    def reset(self):
        self.angle = 0.0


class GeometricEstimator:
    """The geometric stage alone on an interaction (no network)."""

    def estimate(self, interaction, centre):
        from houseditto.pipeline.geometric import GeometryConfig, geometric_only

        return geometric_only(interaction.before.cloud.xyz, interaction.after.cloud.xyz, interaction.contact_before,
                              interaction.contact_after, GeometryConfig(), eyes=interaction.eyes)


def scripted_hotspot(y, z, score=0.9, x=0.02):
    """A hotspot facing +x at (x, y, z)."""
    return Hotspot(np.array([x, y, z]), FACING.copy(), score, 0)

