<?xml version="1.0"?>
<!--
  KUKA KR 6 R900 sixx (KR AGILUS), authored for handclasp from public numbers.

  Kinematics: joint origins and axes of the ROS-Industrial description
  (kuka_experimental/kuka_kr6_support, kr6r900sixx_macro.xacro), which follows KUKA's own
  axis zeros and signs (A1..A6 as shown on the KUKA smartPAD), so controller readings
  (converted to radians) can be used as they are:
    A1 (0, 0, 0.400) axis -z; A2 (0.025, 0, 0) +y; A3 (0.455, 0, 0) +y;
    A4 (0, 0, 0.035) -x; A5 (0.420, 0, 0) +y; A6 (0.080, 0, 0) -x; tool0 rpy (0, 90 deg, 0).
  Reach 0.9015 m. Limits (KUKA data sheet KR AGILUS sixx): A1 +-170, A2 -190/+45,
  A3 -120/+156, A4 +-185, A5 +-120, A6 +-350 deg; speeds 360/300/360/381/388/615 deg/s.
  Masses: KUKA publishes only the total (about 52 kg). The split per link below is
  ESTIMATED (base 12, A1 carousel 14, upper arm 11, A3 housing 8, forearm 4.5, wrist 2,
  flange 0.5 kg = 52 kg), with inertias of the primitive shapes carrying those masses.
  Efforts: KUKA does not publish joint torques; the values below (A1..A6 370, 370, 170,
  40, 40, 25 N m) are ESTIMATED from a 6 kg payload at full reach plus the arm's own
  weight, with margin.
  Geometry: cylinders sized like the real links (data sheet drawing, rounded).
-->
<robot name="kr6r900sixx">
  <material name="grey"><color rgba="0.7 0.7 0.72 1"/></material>
  <material name="blue"><color rgba="0.2 0.45 0.8 1"/></material>
  <material name="orange"><color rgba="0.95 0.45 0.1 1"/></material>
  <material name="dark"><color rgba="0.15 0.15 0.15 1"/></material>

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="12"/>
      <inertia ixx="0.0832" ixy="0" ixz="0" iyy="0.0832" iyz="0" izz="0.0864"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.12" length="0.2"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.12" length="0.2"/></geometry>
    </collision>
  </link>
  <joint name="joint_a1" type="revolute">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="370" velocity="6.283185307179586"/>
  </joint>
  <link name="link_1">
    <inertial>
      <origin xyz="0 0 -0.095" rpy="0 0 0"/>
      <mass value="14"/>
      <inertia ixx="0.08446666666666665" ixy="0" ixz="0" iyy="0.08446666666666665" iyz="0" izz="0.0847"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.095" rpy="0 0 0"/>
      <geometry><cylinder radius="0.11" length="0.19"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.095" rpy="0 0 0"/>
      <geometry><cylinder radius="0.11" length="0.19"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.025 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.08" length="0.18"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.025 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.08" length="0.18"/></geometry>
    </collision>
  </link>
  <joint name="joint_a2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0.025 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.3161255787892263" upper="0.7853981633974483" effort="370" velocity="5.235987755982989"/>
  </joint>
  <link name="link_2">
    <inertial>
      <origin xyz="0.2275 0 0" rpy="0 1.5707963267948966 0"/>
      <mass value="11"/>
      <inertia ixx="0.19967291666666667" ixy="0" ixz="0" iyy="0.19967291666666667" iyz="0" izz="0.0198"/>
    </inertial>
    <visual>
      <origin xyz="0.2275 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.06" length="0.455"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.2275 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.06" length="0.455"/></geometry>
    </collision>
  </link>
  <joint name="joint_a3" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0.455 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0943951023931953" upper="2.722713633111154" effort="170" velocity="6.283185307179586"/>
  </joint>
  <link name="link_3">
    <inertial>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <mass value="8"/>
      <inertia ixx="0.0248" ixy="0" ixz="0" iyy="0.0248" iyz="0" izz="0.0196"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.07" length="0.15"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.07" length="0.15"/></geometry>
    </collision>
  </link>
  <joint name="joint_a4" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="0 0 0.035" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-3.2288591161895095" upper="3.2288591161895095" effort="40" velocity="6.649704450098396"/>
  </joint>
  <link name="link_4">
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 1.5707963267948966 0"/>
      <mass value="4.5"/>
      <inertia ixx="0.04365" ixy="0" ixz="0" iyy="0.04365" iyz="0" izz="0.005625"/>
    </inertial>
    <visual>
      <origin xyz="0.2 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.33"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.2 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.05" length="0.33"/></geometry>
    </collision>
  </link>
  <joint name="joint_a5" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="0.42 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="40" velocity="6.771877497737998"/>
  </joint>
  <link name="link_5">
    <inertial>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.0023625" ixy="0" ixz="0" iyy="0.0023625" iyz="0" izz="0.002025"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.045" length="0.09"/></geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.045" length="0.09"/></geometry>
    </collision>
  </link>
  <joint name="joint_a6" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-6.1086523819801535" upper="6.1086523819801535" effort="25" velocity="10.733774899765127"/>
  </joint>
  <link name="link_6">
    <inertial>
      <origin xyz="-0.01 0 0" rpy="0 1.5707963267948966 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.00014466666666666667" ixy="0" ixz="0" iyy="0.00014466666666666667" iyz="0" izz="0.000256"/>
    </inertial>
    <visual>
      <origin xyz="-0.01 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.032" length="0.02"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="-0.01 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.032" length="0.02"/></geometry>
    </collision>
  </link>
  <joint name="joint_a6-tool0" type="fixed">
    <parent link="link_6"/>
    <child link="tool0"/>
    <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
  </joint>
  <link name="tool0">
  </link>
</robot>
