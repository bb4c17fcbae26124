<?xml version="1.0"?>
<!-- Fuzz seed: the smallest robot the urdf_load target's RobotConfig accepts (joints j1, j2,
     gripper drive f1, f2 mimics it, pads l3, l4, TCP on l2), so mutations reach the model, not the names. -->
<robot name="fuzz_chain">
  <link name="base"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision>
    <inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l1"><collision><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.03" length="0.2"/></geometry></collision>
    <inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l2"><collision><geometry><sphere radius="0.04"/></geometry></collision>
    <inertial><mass value="0.5"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l3"><collision><geometry><box size="0.01 0.02 0.04"/></geometry></collision>
    <inertial><mass value="0.05"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l4"><collision><geometry><box size="0.01 0.02 0.04"/></geometry></collision>
    <inertial><mass value="0.05"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-2.9" upper="2.9" effort="80" velocity="2"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-1.7" upper="1.7" effort="80" velocity="2"/></joint>
  <joint name="f1" type="prismatic"><parent link="l2"/><child link="l3"/><origin xyz="0 0.02 0.05"/>
    <axis xyz="0 1 0"/><limit lower="0" upper="0.02" effort="20" velocity="0.1"/></joint>
  <joint name="f2" type="prismatic"><parent link="l2"/><child link="l4"/><origin xyz="0 -0.02 0.05"/>
    <axis xyz="0 -1 0"/><limit lower="0" upper="0.02" effort="20" velocity="0.1"/>
    <mimic joint="f1"/></joint>
</robot>
