"""Ground truth read from other tools' URDF conventions: non-unit prismatic axes, rotated inertial frames."""

from __future__ import annotations

import json

import numpy as np
import pytest

from houseditto.assets.scene_spec import load_scene
from houseditto.conventions import axis_angle_error
from houseditto.sim.world import PyBulletWorld

URDF = """<?xml version="1.0"?>
<robot name="odd">
  <link name="base"><inertial><mass value="0"/><inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><box size="0.4 0.4 0.4"/></geometry></collision></link>
  <link name="slider"><inertial><origin xyz="0 0 0" rpy="0 1.2 0.4"/><mass value="0.2"/>
      <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="flap"><inertial><origin xyz="0.05 0 0" rpy="0.7 0 0.3"/><mass value="0.03"/>
      <inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><box size="0.1 0.3 0.02"/></geometry></collision></link>
  <joint name="slide" type="prismatic"><parent link="base"/><child link="slider"/>
    <origin xyz="0.3 0 0"/><axis xyz="2 0 0"/><limit lower="0" upper="0.15" effort="10" velocity="1"/></joint>
  <joint name="hinge" type="revolute"><parent link="base"/><child link="flap"/>
    <origin xyz="0 0 0.3" rpy="0 0 0.5"/><axis xyz="0 -3 0"/>
    <limit lower="-1.2" upper="0" effort="10" velocity="1"/></joint>
</robot>
"""


@pytest.fixture()
def odd_world(tmp_path):
    (tmp_path / "odd.urdf").write_text(URDF)
    (tmp_path / "scene.json").write_text(json.dumps({"format_version": 1, "objects": [
        {"urdf": "odd.urdf", "position": [0.0, 0.0, 0.5]}]}))
    with PyBulletWorld(load_scene(tmp_path / "scene.json")) as world:
        yield world


def test_axes_are_read_in_the_joint_frame_whatever_the_inertial_origin(odd_world):
    slide, hinge = odd_world.joints
    assert np.rad2deg(axis_angle_error(slide.axis, [1, 0, 0])) < 1e-6
    c, s = np.cos(0.5), np.sin(0.5)  # the hinge frame is turned 0.5 rad about z: its y axis in the world
    assert np.rad2deg(axis_angle_error(hinge.axis, [-s, c, 0])) < 1e-6


def test_a_non_unit_prismatic_axis_keeps_states_and_limits_in_metres(odd_world):
    slide, hinge = odd_world.joints
    assert slide.upper == pytest.approx(0.3)  # 0.15 units of an axis of length 2
    pb, cid = odd_world.pb, odd_world.cid
    h = odd_world.handles[0]
    before = np.asarray(pb.getLinkState(h.body, h.joint, physicsClientId=cid)[4])
    odd_world.set_joint_positions([0.1, -0.5])
    after = np.asarray(pb.getLinkState(h.body, h.joint, physicsClientId=cid)[4])
    assert np.linalg.norm(after - before) == pytest.approx(0.1, abs=1e-6)  # metres, as asked
    assert odd_world.joint_positions() == pytest.approx([0.1, -0.5])
    assert (hinge.lower, hinge.upper) == pytest.approx((-1.2, 0.0))
