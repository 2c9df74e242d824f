<?xml version="1.0"?>
<!--
  Compliant clasp gripper (end effector of robot B), handclasp's own design: a palm and
  two fingers on prismatic joints that close along the palm's y axis. Each finger face is
  a V-groove (two plates at +-45 deg): finger 1's groove runs along the approach axis z and
  centres the 30 mm probe ball in x, finger 2's runs along x and centres it in z, and the two
  equal finger springs centre it along the closing axis y. Four contact points hold the
  ball; how far it is pulled in depends on friction, grip force and the arm's compliance,
  and under load it slips along the grooves. The clasp centre, 100 mm out of
  the flange, is the TCP (leaf `clasp_tcp`). At finger position 0.025 m the grooves touch a
  centred ball; once both touch, the testbed pushes each finger with the grip force (a
  force-controlled drive) and a stiff servo holds the two at their mean position. Groove
  walls 36 mm long (26 mm on the mouth side of finger 2, where the probe's stem passes).
  Limits 0 .. 0.042 m, 40 N, 0.1 m/s.
  Masses: aluminium palm 0.35 kg, fingers 0.05 kg each (estimated).
-->
<robot name="clasp_gripper">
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
</robot>
