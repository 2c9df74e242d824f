<?xml version="1.0"?>
<!--
  Universal Robots UR5e, authored for handclasp from public numbers.

  Kinematics: the ROS description (Universal_Robots_ROS2_Description, ur5e
  config/ur5e/default_kinematics.yaml and physical_parameters.yaml), which is built from the
  DH table Universal Robots publishes ("DH parameters for calculations of kinematics and
  dynamics", universal-robots.com): d1 0.1625, a2 -0.425, a3 -0.3922, d4 0.1333,
  d5 0.0997, d6 0.0996 m, alpha [90, 0, 0, 90, -90, 0] deg. Joint zeros and signs are
  UR's own, so pendant joint readings can be used as they are. As in the ROS description,
  `base_link` is Rz(180 deg) of DH frame 0 and the frame `base` is the controller's base
  frame (DH frame 0): use base link `base` to match poses shown on the pendant. `tool0` is
  the flange frame (z out of the flange), DH frame 6.
  Masses (kg): UR's published link masses 3.761, 8.058, 2.846, 1.37, 1.3, 0.365 and base
  4.0 (ROS physical_parameters.yaml). Centres of mass and inertias are NOT the published
  ones: they are those of the primitive collision shapes below carrying the link mass
  (solid cylinders), an estimate good enough for gravity sag in the testbed.
  Limits: +-360 deg on all joints except the elbow (+-180 deg, as the ROS description);
  velocity 180 deg/s (UR5e data sheet); effort 150/150/150/28/28/28 N m (ROS
  physical_parameters.yaml, from UR's joint sizes 3/3/3/1/1/1).
  Geometry: cylinders sized like the real links (base 0.149 m diameter, tube radii from the
  data sheet drawing, rounded); the upper arm tube sits 0.138 m along the shoulder axis and
  the forearm 0.007 m, as in UR's drawing (shoulder offset 0.138, elbow offset -0.131).
-->
<robot name="ur5e">
  <material name="grey"><color rgba="0.7 0.7 0.72 1"/></material>
  <material name="blue"><color rgba="0.2 0.45 0.8 1"/></material>
  <material name="orange"><color rgba="0.95 0.45 0.1 1"/></material>
  <material name="dark"><color rgba="0.15 0.15 0.15 1"/></material>

  <link name="base_link">
  </link>
  <joint name="base_link-base_link_inertia" type="fixed">
    <parent link="base_link"/>
    <child link="base_link_inertia"/>
    <origin xyz="0 0 0" rpy="0 0 3.141592653589793"/>
  </joint>
  <link name="base_link_inertia">
    <inertial>
      <origin xyz="0 0 0.045" rpy="0 0 0"/>
      <mass value="4"/>
      <inertia ixx="0.008250249999999999" ixy="0" ixz="0" iyy="0.008250249999999999" iyz="0" izz="0.0111005"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.045" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0745" length="0.09"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.045" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0745" length="0.09"/></geometry>
    </collision>
  </link>
  <joint name="base_link-base_fixed_joint" type="fixed">
    <parent link="base_link"/>
    <child link="base"/>
    <origin xyz="0 0 0" rpy="0 0 3.141592653589793"/>
  </joint>
  <link name="base">
  </link>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link_inertia"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0.1625" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.141592653589793"/>
  </joint>
  <link name="shoulder_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="3.761"/>
      <inertia ixx="0.008681641666666668" ixy="0" ixz="0" iyy="0.008681641666666668" iyz="0" izz="0.006769799999999999"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.13"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.13"/></geometry>
    </collision>
  </link>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.141592653589793"/>
  </joint>
  <link name="upper_arm_link">
    <inertial>
      <origin xyz="-0.2125 0 0.138" rpy="0 1.5707963267948966 0"/>
      <mass value="8.058"/>
      <inertia ixx="0.1271639695" ixy="0" ixz="0" iyy="0.1271639695" iyz="0" izz="0.011748564"/>
    </inertial>
    <visual>
      <origin xyz="-0.2125 0 0.138" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.054" length="0.425"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="-0.2125 0 0.138" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.054" length="0.425"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.11" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.11" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.12"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.425 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.11"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="-0.425 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.11"/></geometry>
    </collision>
  </link>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="150" velocity="3.141592653589793"/>
  </joint>
  <link name="forearm_link">
    <inertial>
      <origin xyz="-0.1961 0 0.007" rpy="0 1.5707963267948966 0"/>
      <mass value="2.846"/>
      <inertia ixx="0.037619575886666666" ixy="0" ixz="0" iyy="0.037619575886666666" iyz="0" izz="0.0022768000000000003"/>
    </inertial>
    <visual>
      <origin xyz="-0.1961 0 0.007" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.3922"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="-0.1961 0 0.007" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.3922"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.3922 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.1"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="-0.3922 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.1"/></geometry>
    </collision>
  </link>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="-0.3922 0 0.1333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.141592653589793"/>
  </joint>
  <link name="wrist_1_link">
    <inertial>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <mass value="1.37"/>
      <inertia ixx="0.001835229166666667" ixy="0" ixz="0" iyy="0.001835229166666667" iyz="0" izz="0.0013871250000000001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.1"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.1"/></geometry>
    </collision>
  </link>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 -0.0997 -2.044e-11" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.141592653589793"/>
  </joint>
  <link name="wrist_2_link">
    <inertial>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <mass value="1.3"/>
      <inertia ixx="0.0017414583333333336" ixy="0" ixz="0" iyy="0.0017414583333333336" iyz="0" izz="0.00131625"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.1"/></geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.1"/></geometry>
    </collision>
  </link>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0.0996 -2.044e-11" rpy="1.5707963267948966 3.141592653589793 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.141592653589793"/>
  </joint>
  <link name="wrist_3_link">
    <inertial>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <mass value="0.365"/>
      <inertia ixx="0.00017698697916666666" ixy="0" ixz="0" iyy="0.00017698697916666666" iyz="0" izz="0.000256640625"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0375" length="0.04"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0375" length="0.04"/></geometry>
    </collision>
  </link>
  <joint name="wrist_3-flange" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="flange"/>
    <origin xyz="0 0 0" rpy="0 -1.5707963267948966 -1.5707963267948966"/>
  </joint>
  <link name="flange">
  </link>
  <joint name="flange-tool0" type="fixed">
    <parent link="flange"/>
    <child link="tool0"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/>
  </joint>
  <link name="tool0">
  </link>
</robot>
