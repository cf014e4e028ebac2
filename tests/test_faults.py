"""Simulator faults injected into real pulls: detected, recorded with their reason, undone, survived."""

from __future__ import annotations

import numpy as np
import pytest

from houseditto.assets.scene_spec import load_scene
from houseditto.sim.oracle import opening_grasps, part_front_normal
from houseditto.sim.robot import SimRobot
from houseditto.sim.sensing import TRAINING_SCAN, ObserveConfig, observe_object


def _explode_joint(world):
    h = world.handles[0]
    world.pb.resetJointState(h.body, h.joint, float("nan"), 0.0, physicsClientId=world.cid)


def _overshoot_joint(world):
    h = world.handles[0]
    world.pb.resetJointState(h.body, h.joint, 50.0, 0.0, physicsClientId=world.cid)


def _fling_base(world):
    body = world.bodies[-1]
    pos, orn = world.pb.getBasePositionAndOrientation(body, physicsClientId=world.cid)
    up = np.asarray(pos) + np.array([0.0, 0.0, 3.0])
    world.pb.resetBasePositionAndOrientation(body, up, orn, physicsClientId=world.cid)


@pytest.mark.parametrize(("inject", "reason"), [(_explode_joint, "not finite"),
                                               (_overshoot_joint, "outside its limits"), (_fling_base, "base moved")])
def test_a_faulty_pull_is_undone_recorded_and_the_next_pull_works(object_scene_factory, inject, reason):
    with SimRobot(load_scene(object_scene_factory("base_cabinet", 1)), TRAINING_SCAN, ObserveConfig()) as robot:
        world = robot.world
        joint = world.joints[0]
        look = observe_object(world, joint.part_centre, part_front_normal(world, joint))
        point, normal, direction = opening_grasps(look, 0, joint)[0]
        q_before = world.joint_positions()
        real_pull = robot.gripper.pull

        def faulty_pull(*a, **k):
            result = real_pull(*a, **k)
            inject(world)
            return result

        robot.gripper.pull = faulty_pull
        observed = robot.pull(point, normal, direction, 0.2)
        assert len(robot.faults) == 1 and reason in robot.faults[0]
        assert not observed.grasped and observed.path_length_m == 0.0  # reported as a pull that moved nothing
        assert np.allclose(world.joint_positions(), q_before)  # the world as it was before the pull
        robot.gripper.pull = real_pull
        robot.pull(point, normal, direction, 0.2)
        assert len(robot.faults) == 1 and world.joint_positions()[0] > q_before[0] + np.deg2rad(10)
