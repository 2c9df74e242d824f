<?xml version="1.0"?>
<!--
  Clasp probe (end effector of robot A), handclasp's own design: a 31 mm mounting disc,
  a 6 mm steel stem and a 30 mm steel ball whose centre is the TCP, 120 mm out of the
  flange along the flange z axis. The loader attaches `probe_mount` to the arm's flange
  (tool0) with a fixed joint; the TCP is the tool's leaf `probe_tcp`.
  Masses: aluminium disc (2.7 g/cm3) 0.024 kg; steel stem (7.85 g/cm3) 0.021 kg and
  ball 0.111 kg; the stem and ball are one link (0.132 kg).
-->
<robot name="clasp_probe">
  <material name="grey"><color rgba="0.7 0.7 0.72 1"/></material>
  <material name="blue"><color rgba="0.2 0.45 0.8 1"/></material>
  <material name="orange"><color rgba="0.95 0.45 0.1 1"/></material>
  <material name="dark"><color rgba="0.15 0.15 0.15 1"/></material>
  <link name="probe_mount">
    <inertial>
      <origin xyz="0 0 0.006" rpy="0 0 0"/>
      <mass value="0.024"/>
      <inertia ixx="6.054e-06" ixy="0" ixz="0" iyy="6.054e-06" iyz="0" izz="1.1531999999999999e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.006" rpy="0 0 0"/>
      <geometry><cylinder radius="0.031" length="0.012"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.006" rpy="0 0 0"/>
      <geometry><cylinder radius="0.031" length="0.012"/></geometry>
    </collision>
  </link>
  <joint name="probe_mount-probe_tcp" type="fixed">
    <parent link="probe_mount"/>
    <child link="probe_tcp"/>
    <origin xyz="0 0 0.12" rpy="0 0 0"/>
  </joint>
  <link name="probe_tcp">
    <inertial>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <mass value="0.132"/>
      <inertia ixx="1.1880000000000001e-05" ixy="0" ixz="0" iyy="1.1880000000000001e-05" iyz="0" izz="1.1880000000000001e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.015"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.015"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 -0.0615" rpy="0 0 0"/>
      <geometry><cylinder radius="0.003" length="0.093"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0615" rpy="0 0 0"/>
      <geometry><cylinder radius="0.003" length="0.093"/></geometry>
    </collision>
  </link>
</robot>
