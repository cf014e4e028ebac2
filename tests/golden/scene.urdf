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
    <collision name="static_20"><origin xyz="0.0923 -0.375 0.4715"/><geometry><box size="0.2827 0.05 0.7253"/></geometry></collision>
    <collision name="static_21"><origin xyz="0.0723 0.375 0.4717"/><geometry><box size="0.244 0.05 0.7248"/></geometry></collision>
    <collision name="static_22"><origin xyz="1.425 0 -0.025"/><geometry><box size="2.45 0.7 0.05"/></geometry></collision>
    <collision name="static_23"><origin xyz="0.2236 0.375 0.4907"/><geometry><box size="0.0472 0.05 0.6868"/></geometry></collision>
    <collision name="static_24"><origin xyz="0.2582 -0.375 0.7675"/><geometry><box size="0.0164 0.05 0.1331"/></geometry></collision>
    <collision name="static_25"><origin xyz="0.2582 0.375 0.8091"/><geometry><box size="0.0164 0.05 0.05"/></geometry></collision>
  </link>
  <!-- part 0: door (revolute, range 0 to 83.4 deg) -->
  <link name="part_00_door">
    <inertial><origin xyz="0.0003 -0.1922 0.001" rpy="1.4698 1.5566 1.4859"/><mass value="1.0"/><inertia ixx="0.0123" iyy="0.0234" izz="0.0356" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.0003 -0.1922 0.001" rpy="1.4698 1.5566 1.4859"/><geometry><box size="0.5298 0.3833 0.0235"/></geometry><material name="part0"><color rgba="0.9 0.45 0.1 1"/></material></visual>
    <collision><origin xyz="0.0003 -0.1922 0.001" rpy="1.4698 1.5566 1.4859"/><geometry><box size="0.5298 0.3833 0.0235"/></geometry></collision>
  </link>
  <joint name="joint_0" type="revolute"><parent link="scene_static"/><child link="part_00_door"/><origin xyz="0.2745 0.3904 0.3805"/><axis xyz="-0.0023 -0.0022 1.0"/><limit lower="0" upper="1.4557" effort="100" velocity="3"/><dynamics damping="0.5" friction="0"/></joint>
  <!-- part 1: door (revolute, range 0 to 89.3 deg) -->
  <link name="part_01_door">
    <inertial><origin xyz="0.0044 0.1958 -0.0029" rpy="-0.7723 1.5686 -0.7774"/><mass value="1.0"/><inertia ixx="0.0115" iyy="0.0237" izz="0.0351" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.0044 0.1958 -0.0029" rpy="-0.7723 1.5686 -0.7774"/><geometry><box size="0.5326 0.3709 0.0121"/></geometry><material name="part1"><color rgba="0.9 0.45 0.1 1"/></material></visual>
    <collision><origin xyz="0.0044 0.1958 -0.0029" rpy="-0.7723 1.5686 -0.7774"/><geometry><box size="0.5326 0.3709 0.0121"/></geometry></collision>
  </link>
  <joint name="joint_1" type="revolute"><parent link="scene_static"/><child link="part_01_door"/><origin xyz="0.2742 -0.3898 0.3824"/><axis xyz="0.0022 -0.0022 -1.0"/><limit lower="0" upper="1.5594" effort="100" velocity="3"/><dynamics damping="0.5" friction="0"/></joint>
  <!-- part 2: drawer (prismatic, range 0 to 0.344 m) -->
  <link name="part_02_drawer">
    <inertial><origin xyz="0.0056 -0.0108 -0.073" rpy="-1.5748 -0.0516 -1.5694"/><mass value="1.0"/><inertia ixx="0.0101" iyy="0.0495" izz="0.0595" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.0056 -0.0108 -0.073" rpy="-1.5748 -0.0516 -1.5694"/><geometry><box size="0.7705 0.347 0.0232"/></geometry><material name="part2"><color rgba="0.9 0.45 0.1 1"/></material></visual>
    <collision><origin xyz="0.0121 -0.2019 -0.0631" rpy="-1.5748 -0.0516 -1.5694"/><geometry><box size="0.3879 0.347 0.0107"/></geometry></collision>
  </link>
  <joint name="joint_2" type="prismatic"><parent link="scene_static"/><child link="part_02_drawer"/><origin xyz="0.2837 0.0081 0.705"/><axis xyz="1.0 -0.001 0.0036"/><limit lower="0" upper="0.3443" effort="100" velocity="3"/><dynamics damping="0.5" friction="0"/></joint>
</robot>
