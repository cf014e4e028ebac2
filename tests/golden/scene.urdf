<?xml version="1.0"?>
<robot name="houseditto_scene">
  <!-- world frame, z up, metres, radians, kilograms; joint state 0 = the scanned state -->
  <mujoco><compiler discardvisual="false" strippath="false"/></mujoco>
  <link name="scene_static">
    <inertial><mass value="0"/><inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><mesh filename="static.obj"/></geometry><material name="static"><color rgba="0.7 0.7 0.7 1"/></material></visual>
    <collision name="static_0"><origin xyz="-0.375 -1.0523 1.2936"/><geometry><box size="0.05 0.8888 2.5019"/></geometry></collision>
    <collision name="static_1"><origin xyz="-0.375 -0.575 1.2773"/><geometry><box size="0.05 0.05 2.4693"/></geometry></collision>
    <collision name="static_2"><origin xyz="-0.375 -0.4504 1.2634"/><geometry><box size="0.05 0.1974 2.4562"/></geometry></collision>
    <collision name="static_3"><origin xyz="-0.375 -0.325 1.2887"/><geometry><box size="0.05 0.05 2.4287"/></geometry></collision>
    <collision name="static_4"><origin xyz="-0.375 -0.0048 1.6403"/><geometry><box size="0.05 0.585 1.7488"/></geometry></collision>
    <collision name="static_5"><origin xyz="-0.375 0.325 1.2927"/><geometry><box size="0.05 0.05 2.4207"/></geometry></collision>
    <collision name="static_6"><origin xyz="-0.375 0.4503 1.2707"/><geometry><box size="0.05 0.1975 2.4562"/></geometry></collision>
    <collision name="static_7"><origin xyz="-0.375 0.575 1.2775"/><geometry><box size="0.05 0.05 2.4699"/></geometry></collision>
    <collision name="static_8"><origin xyz="-0.375 1.0482 1.292"/><geometry><box size="0.05 0.8876 2.5126"/></geometry></collision>
    <collision name="static_9"><origin xyz="1.15 -0.925 -0.025"/><geometry><box size="3 1.15 0.05"/></geometry></collision>
    <collision name="static_10"><origin xyz="1.15 0.925 -0.025"/><geometry><box size="3 1.15 0.05"/></geometry></collision>
    <collision name="static_11"><origin xyz="-0.275 -0.375 0.4833"/><geometry><box size="0.05 0.05 0.7017"/></geometry></collision>
    <collision name="static_12"><origin xyz="-0.275 0.375 0.4821"/><geometry><box size="0.05 0.05 0.704"/></geometry></collision>
    <collision name="static_13"><origin xyz="-0.225 -0.375 0.496"/><geometry><box size="0.05 0.05 0.6761"/></geometry></collision>
    <collision name="static_14"><origin xyz="0.0082 0 0.8091"/><geometry><box size="0.5164 0.7 0.05"/></geometry></collision>
    <collision name="static_15"><origin xyz="-0.225 0.375 0.4985"/><geometry><box size="0.05 0.05 0.6712"/></geometry></collision>
    <collision name="static_16"><origin xyz="-0.1541 -0.375 0.4808"/><geometry><box size="0.09 0.05 0.7067"/></geometry></collision>
    <collision name="static_17"><origin xyz="-0.1524 0.375 0.4815"/><geometry><box size="0.0941 0.05 0.7053"/></geometry></collision>
    <collision name="static_18"><origin xyz="-0.075 -0.375 0.4945"/><geometry><box size="0.05 0.05 0.6792"/></geometry></collision>
    <collision name="static_19"><origin xyz="-0.075 0.375 0.4945"/><geometry><box size="0.05 0.05 0.6792"/></geometry></collision>
    <collision name="static_20"><origin xyz="0.0981 -0.375 0.4715"/><geometry><box size="0.2941 0.05 0.7253"/></geometry></collision>
    <collision name="static_21"><origin xyz="0.0941 0.375 0.4717"/><geometry><box size="0.2874 0.05 0.7248"/></geometry></collision>
    <collision name="static_22"><origin xyz="1.425 0 -0.025"/><geometry><box size="2.45 0.7 0.05"/></geometry></collision>
    <collision name="static_23"><origin xyz="0.2582 -0.375 0.7675"/><geometry><box size="0.0164 0.05 0.1331"/></geometry></collision>
    <collision name="static_24"><origin xyz="0.2582 0.375 0.8091"/><geometry><box size="0.0164 0.05 0.05"/></geometry></collision>
  </link>
  <!-- part 0: door (revolute, range 0 to 89.7 deg) -->
  <link name="part_00_door">
    <inertial><origin xyz="0.0092 -0.1979 -0.0008" rpy="1.581 1.5437 1.5863"/><mass value="1.0"/><inertia ixx="0.0116" iyy="0.0231" izz="0.0347" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.0092 -0.1979 -0.0008" rpy="1.581 1.5437 1.5863"/><geometry><box size="0.5267 0.3728 0.01"/></geometry><material name="part0"><color rgba="0.9 0.45 0.1 1"/></material></visual>
    <collision><origin xyz="0.0092 -0.1979 -0.0008" rpy="1.581 1.5437 1.5863"/><geometry><box size="0.5267 0.3728 0.01"/></geometry></collision>
  </link>
  <joint name="joint_0" type="revolute"><parent link="scene_static"/><child link="part_00_door"/><origin xyz="0.2743 0.3895 0.3779"/><axis xyz="-0.0012 -0.0007 1.0"/><limit lower="0" upper="1.5659" effort="100" velocity="3"/><dynamics damping="0.5" friction="0"/></joint>
  <!-- part 1: door (revolute, range 0 to 85.2 deg) -->
  <link name="part_01_door">
    <inertial><origin xyz="0.0049 0.1965 -0.0033" rpy="0.5852 1.5665 0.5824"/><mass value="1.0"/><inertia ixx="0.0113" iyy="0.0233" izz="0.0346" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.0049 0.1965 -0.0033" rpy="0.5852 1.5665 0.5824"/><geometry><box size="0.529 0.3677 0.0118"/></geometry><material name="part1"><color rgba="0.9 0.45 0.1 1"/></material></visual>
    <collision><origin xyz="0.0049 0.1965 -0.0033" rpy="0.5852 1.5665 0.5824"/><geometry><box size="0.529 0.3677 0.0118"/></geometry></collision>
  </link>
  <joint name="joint_1" type="revolute"><parent link="scene_static"/><child link="part_01_door"/><origin xyz="0.274 -0.3895 0.3858"/><axis xyz="0.0016 -0.001 -1.0"/><limit lower="0" upper="1.4879" effort="100" velocity="3"/><dynamics damping="0.5" friction="0"/></joint>
  <!-- part 2: drawer (prismatic, range 0 to 0.344 m) -->
  <link name="part_02_drawer">
    <inertial><origin xyz="0.0056 -0.0108 -0.073" rpy="-1.5748 -0.0516 -1.5694"/><mass value="1.0"/><inertia ixx="0.0101" iyy="0.0495" izz="0.0595" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.0056 -0.0108 -0.073" rpy="-1.5748 -0.0516 -1.5694"/><geometry><box size="0.7705 0.347 0.0232"/></geometry><material name="part2"><color rgba="0.9 0.45 0.1 1"/></material></visual>
    <collision><origin xyz="0.0122 -0.2039 -0.063" rpy="-1.5748 -0.0516 -1.5694"/><geometry><box size="0.3838 0.347 0.0105"/></geometry></collision>
  </link>
  <joint name="joint_2" type="prismatic"><parent link="scene_static"/><child link="part_02_drawer"/><origin xyz="0.2837 0.0081 0.705"/><axis xyz="1.0 -0.001 0.0036"/><limit lower="0" upper="0.3443" effort="100" velocity="3"/><dynamics damping="0.5" friction="0"/></joint>
</robot>
