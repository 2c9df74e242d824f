<?xml version="1.0"?>
<!--
  Dual calibration tool, handclasp's own design: the compliant clasp gripper of
  robots/gripper.urdf (TCP `clasp_tcp`, 100 mm out along the flange z axis) with the clasp
  probe of robots/probe.urdf on a side mount (TCP `probe_tcp`, the ball 120 mm out of a mount
  45 mm off the flange axis, pointing along the flange -x axis). A robot carrying it can grip
  one robot's probe and offer its own probe to another: three robots then form a loop. A cell
  names the two TCPs (`probe_tip = "probe_tcp"`, `gripper_tip = "clasp_tcp"`): the tool has
  two leaves. Masses as the two tools'.
-->
<robot name="dual_clasp_tool">
  <material name="grey"><color rgba="0.7 0.7 0.72 1"/></material>
  <material name="blue"><color rgba="0.2 0.45 0.8 1"/></material>
  <material name="orange"><color rgba="0.95 0.45 0.1 1"/></material>
  <material name="dark"><color rgba="0.15 0.15 0.15 1"/></material>
  <link name="gripper_mount">
    <inertial>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <mass value="0.35"/>
      <inertia ixx="0.0005191666666666668" ixy="0" ixz="0" iyy="9.916666666666667e-05" iyz="0" izz="0.0005658333333333333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <geometry><box size="0.05 0.13 0.03"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <geometry><box size="0.05 0.13 0.03"/></geometry>
    </collision>
  </link>
  <joint name="gripper_mount-clasp_tcp" type="fixed">
    <parent link="gripper_mount"/>
    <child link="clasp_tcp"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
  </joint>
  <link name="clasp_tcp">
  </link>
  <joint name="finger_1_joint" type="prismatic">
    <parent link="gripper_mount"/>
    <child link="finger_1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.042" effort="40" velocity="0.1"/>
  </joint>
  <link name="finger_1">
    <inertial>
      <origin xyz="0 0.045 -0.01" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1.2083333333333335e-05" ixy="0" ixz="0" iyy="1.4166666666666668e-05" iyz="0" izz="5.416666666666666e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.012727922061357855 0.037727922061357846 0" rpy="0 0 -0.7853981633974483"/>
      <geometry><box size="0.036 0.006 0.04"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.012727922061357855 0.037727922061357846 0" rpy="0 0 -0.7853981633974483"/>
      <geometry><box size="0.036 0.006 0.04"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.012727922061357855 0.037727922061357846 0" rpy="0 0 0.7853981633974483"/>
      <geometry><box size="0.036 0.006 0.04"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="-0.012727922061357855 0.037727922061357846 0" rpy="0 0 0.7853981633974483"/>
      <geometry><box size="0.036 0.006 0.04"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0.04972792206135786 -0.04" rpy="0 0 0"/>
      <geometry><box size="0.03 0.006 0.06"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0.04972792206135786 -0.04" rpy="0 0 0"/>
      <geometry><box size="0.03 0.006 0.06"/></geometry>
    </collision>
  </link>
  <joint name="finger_2_joint" type="prismatic">
    <parent link="gripper_mount"/>
    <child link="finger_2"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.042" effort="40" velocity="0.1"/>
  </joint>
  <link name="finger_2">
    <inertial>
      <origin xyz="0 -0.045 -0.01" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="1.2083333333333335e-05" ixy="0" ixz="0" iyy="1.4166666666666668e-05" iyz="0" izz="5.416666666666666e-06"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.04126345596729058 0.009192388155425118" rpy="-0.7853981633974483 0 0"/>
      <geometry><box size="0.04 0.006 0.026"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 -0.04126345596729058 0.009192388155425118" rpy="-0.7853981633974483 0 0"/>
      <geometry><box size="0.04 0.006 0.026"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 -0.037727922061357846 -0.012727922061357855" rpy="0.7853981633974483 0 0"/>
      <geometry><box size="0.04 0.006 0.036"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 -0.037727922061357846 -0.012727922061357855" rpy="0.7853981633974483 0 0"/>
      <geometry><box size="0.04 0.006 0.036"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 -0.04972792206135786 -0.04" rpy="0 0 0"/>
      <geometry><box size="0.03 0.006 0.06"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 -0.04972792206135786 -0.04" rpy="0 0 0"/>
      <geometry><box size="0.03 0.006 0.06"/></geometry>
    </collision>
  </link>
  <joint name="gripper_mount-probe_mount" type="fixed">
    <parent link="gripper_mount"/>
    <child link="probe_mount"/>
    <origin xyz="-0.045 0 0.015" rpy="0 -1.5707963267948966 0"/>
  </joint>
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
