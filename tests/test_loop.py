"""The interaction loop's parts on a scripted robot: no simulator, a door that turns exactly as pulled.

The scripted scene: a wall (plane x = 0, y in [-0.6, 1.4], z in [0, 1.2]) with a door in front of it
(plane x = 0.02, y in [0, 0.4], z in [0.2, 0.8]) hinged about the vertical line x = 0.02, y = 0,
opening outwards (−z turn) up to 90°. Pulling a point of the door moves it along its arc by the pulled distance; pulling
the wall moves nothing; below z = 0.1 there is no room for the gripper. Observations are every point
within 0.75 m of the centre (the cloud a perfect sensor would fuse); the estimator is the geometric
stage alone, so the joints come from the clouds the robot produced.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from houseditto.conventions import axis_angle_error
from houseditto.pipeline.hotspots import Hotspot
from houseditto.pipeline.loop import ExploreConfig, PartBook, StopReason, TrialStatus, explore_hotspots, try_hotspot
from houseditto.pipeline.loop.queue import HotspotQueue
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


def _hotspot(y, z, score=0.9, x=0.02):
    return Hotspot(np.array([x, y, z]), FACING.copy(), score, 0)


CFG = ExploreConfig(refine_rounds=2)


def test_a_pull_on_the_door_moves_it_and_one_on_the_wall_does_not():
    robot = ScriptedRobot()
    moved = try_hotspot(robot, _hotspot(0.3, 0.5), CFG)
    assert moved.status == TrialStatus.MOVED and moved.interaction is not None
    assert moved.pulls == 1 and np.allclose(moved.direction, FACING) and robot.angle > np.deg2rad(30)
    robot.reset()
    wall = try_hotspot(robot, _hotspot(1.0, 0.5, x=0.0), CFG)
    assert wall.status == TrialStatus.NOTHING_MOVED and wall.pulls == len(CFG.directions) and robot.angle == 0
    low = try_hotspot(robot, _hotspot(0.3, 0.05, x=0.0), CFG)
    assert low.status == TrialStatus.NO_ROOM and low.pulls == 1


def test_the_loop_finds_the_door_refines_its_axis_and_skips_the_rest_of_it():
    robot = ScriptedRobot()
    hotspots = [_hotspot(0.3, 0.5), _hotspot(0.2, 0.3, 0.8), _hotspot(1.0, 0.6, 0.7, x=0.0),
                _hotspot(1.1, 0.6, 0.6, x=0.0)]
    parts, log = explore_hotspots(robot, hotspots, GeometricEstimator(), replace(CFG, spread_cell_m=0.0))
    assert len(parts) == 1 and log.new_part_at == [1]
    door = parts[0]
    assert door.joint_type == "revolute" and door.rounds >= 2
    assert np.rad2deg(axis_angle_error(door.axis, [0, 0, 1])) < 0.5
    assert np.linalg.norm(np.cross(door.pivot - HINGE, [0, 0, 1])) < 0.01  # the hinge line, within 1 cm
    assert door.range[1] > np.deg2rad(45)  # the rounds' openings add up along the final axis
    # the second door hotspot lies on the found part; of the two wall hotspots the second is deferred
    # next to the first's failure and then tried last
    assert log.skipped_on_part == 1 and log.deferred == 1 and log.tried == 3
    assert log.succeeded == 1 and log.stop_reason == StopReason.EXHAUSTED
    assert robot.angle == 0.0  # reset after every hotspot


def test_patience_and_budget_stop_the_loop_and_say_why():
    wall = [_hotspot(-0.5 + 0.3 * k, 1.0, 1.0 - 0.01 * k, x=0.0) for k in range(6)]
    _, log = explore_hotspots(ScriptedRobot(), wall, GeometricEstimator(),
                              replace(CFG, patience=3, defer_near_failure_m=0.0, spread_cell_m=0.0))
    assert log.tried == 3 and log.stop_reason == StopReason.PATIENCE
    _, log = explore_hotspots(ScriptedRobot(), wall, GeometricEstimator(),
                              replace(CFG, max_hotspots_tried=2, patience=0, defer_near_failure_m=0.0))
    assert log.tried == 2 and log.stop_reason == StopReason.BUDGET


def test_the_queue_defers_hotspots_facing_the_same_way_near_a_failure():
    near, far, turned = _hotspot(1.1, 0.6, 0.8), _hotspot(-0.5, 0.6, 0.7), _hotspot(1.15, 0.6, 0.6)
    turned = replace(turned, normal=np.array([0.0, 1.0, 0.0]))
    queue = HotspotQueue([_hotspot(1.0, 0.6), near, far, turned], replace(CFG, spread_cell_m=0.0))
    first = queue.pop()
    queue.failed(first)
    assert [queue.pop() for _ in range(3)] == [far, turned, near]
    assert queue.pop() is None and queue.deferred == 1


def test_a_second_look_at_a_found_part_merges_into_it():
    robot = ScriptedRobot()
    cfg = replace(CFG, refine_rounds=0)
    book, rounds = PartBook(cfg), 0
    for y in (0.3, 0.2):
        parts, _ = explore_hotspots(robot, [_hotspot(y, 0.5)], GeometricEstimator(), cfg)
        assert len(parts) == 1
        rounds += parts[0].rounds
        assert book.add(parts[0]) == (y == 0.3)
    assert len(book.parts) == 1 and len(book.parts[0].interactions) == rounds
    assert book.covers(np.array([0.02, 0.2, 0.4])) and not book.covers(np.array([0.0, 1.0, 0.4]))


def test_sideways_pulls_do_not_open_a_closed_door_and_the_next_direction_is_tried():
    sideways = try_hotspot(ScriptedRobot(), _hotspot(0.3, 0.5), replace(CFG, directions=("left", "right")))
    assert sideways.status == TrialStatus.NOTHING_MOVED and sideways.pulls == 2
    then_back = try_hotspot(ScriptedRobot(), _hotspot(0.3, 0.5), replace(CFG, directions=("left", "backward")))
    assert then_back.status == TrialStatus.MOVED and then_back.pulls == 2
