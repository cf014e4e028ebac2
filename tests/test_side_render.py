"""Views rendered side by side in helper processes: the same pixels, and the same clouds, as alone."""

from __future__ import annotations

import logging

import numpy as np

from houseditto.assets.scene_spec import load_scene
from houseditto.sim.camera import NOISE_MODELS, capture, render
from houseditto.sim.robot import SimRobot
from houseditto.sim.sensing import ObserveConfig, ScanConfig, observation_cameras
from houseditto.sim.side_render import SideRenderer
from houseditto.sim.world import PyBulletWorld

SMALL = ObserveConfig(width=160, height=120)


def _swing(world, values) -> None:
    """Move every joint towards ``values`` (PyBullet units) by physics, as a pull would, and let go."""
    pb, cid = world.pb, world.cid
    for h, v in zip(world.handles, values):
        pb.setJointMotorControl2(h.body, h.joint, pb.POSITION_CONTROL, targetPosition=v, force=50,
                                 physicsClientId=cid)
    world.step(120)
    for h in world.handles:
        pb.setJointMotorControl2(h.body, h.joint, pb.VELOCITY_CONTROL, targetVelocity=0, force=1,
                                 physicsClientId=cid)
    world.step(7)


def _same(a, b) -> bool:
    return all(np.array_equal(x, y) for x, y in zip(a, b, strict=True))


def test_helpers_render_every_pixel_as_this_process_does_after_pulls(object_scene_factory):
    scene = load_scene(object_scene_factory("base_cabinet", 2))
    with PyBulletWorld(scene) as world, SideRenderer(scene, 2) as side:
        assert side.side_by_side == 3
        centre = world.joints[0].part_centre
        cams = observation_cameras(centre, [1.0, 0.0, 0.0], SMALL) + observation_cameras(centre, [0, 1, 0], SMALL)
        for values in ([0.0] * len(world.handles), [0.3, 0.6][:len(world.handles)], [0.7, 0.1][:len(world.handles)]):
            _swing(world, values)
            assert np.abs(np.array([world.pb.getJointState(h.body, h.joint, physicsClientId=world.cid)[0]
                                    for h in world.handles]) - values).max() < 0.05  # the parts did move
            alone = [render(world, cam) for cam in cams]
            together = side.render(world, cams)
            assert len(together) == len(cams)
            assert all(_same(a, b) for a, b in zip(alone, together))
            assert any(not _same(a, b) for a, b in zip(alone[:3], alone[3:]))  # the views differ


def test_a_robot_with_helpers_scans_and_observes_the_same_clouds_through_noise(object_scene_factory):
    scene = load_scene(object_scene_factory("drawer_chest", 1))
    scan = ScanConfig(width=160, height=120, voxel_m=0.03)
    clouds = {}
    for helpers in (0, 1):
        with SimRobot(scene, scan, SMALL, noise=NOISE_MODELS["default"], seed=4, render_helpers=helpers) as robot:
            assert (robot.world.side_renderer is None) == (helpers == 0)
            looks = [robot.scan()]
            j = robot.world.joints[0]
            before = robot.observe(j.part_centre, [1.0, 0.0, 0.0]).cloud
            front = before.xyz[before.truth.part_index == 0]
            grasp = front[np.argmax(front[:, 0])]  # on the drawer's front face, which looks along +x
            assert robot.pull(grasp, [1.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.1).gripper_displacement_m > 0.05
            looks += [before, robot.observe(j.part_centre, [1.0, 0.0, 0.0]).cloud]
            clouds[helpers] = looks
    for alone, together in zip(clouds[0], clouds[1]):
        assert len(alone) > 100
        np.testing.assert_array_equal(alone.xyz, together.xyz)
        np.testing.assert_array_equal(alone.rgb, together.rgb)
        np.testing.assert_array_equal(alone.truth.part_index, together.truth.part_index)


def test_a_dead_helper_leaves_its_views_to_this_process_with_one_warning(object_scene_factory, caplog):
    scene = load_scene(object_scene_factory("base_cabinet", 2))
    with PyBulletWorld(scene) as world, SideRenderer(scene, 1) as side:
        cams = observation_cameras(world.joints[0].part_centre, [1.0, 0.0, 0.0], SMALL)
        alone = [render(world, cam) for cam in cams]
        assert all(_same(a, b) for a, b in zip(alone, side.render(world, cams)))
        side._procs[0].kill()
        side._procs[0].join()
        with caplog.at_level(logging.WARNING, logger="houseditto"):
            again = side.render(world, cams)
            later = side.render(world, cams)
        assert all(_same(a, b) for a, b in zip(alone, again)) and all(_same(a, b) for a, b in zip(alone, later))
        assert side.side_by_side == 1
        assert len([r for r in caplog.records if "render helper" in r.message]) == 1
        cloud = capture(world, cams[0], image=again[0])
        np.testing.assert_array_equal(cloud.xyz, capture(world, cams[0]).xyz)
