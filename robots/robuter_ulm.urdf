<?xml version="1.0"?>
<!--
  RobuTER/ULM mobile manipulator (CDTA, Algiers), as used by Messous, Hentout and
  Bouzouia (ICINCO 2014). SI units (m, rad), as URDF requires.

  The arm's kinematic lengths are fitted to the paper's Table 2; the rest is
  assumed. robots/README.md gives every dimension and its source.

  Frames: base_link has x forward, z up, its origin on the floor under the base
  centre. At q = 0 the upper arm hangs straight down and the forearm and tool
  point forward (+x).
-->
<robot name="robuter_ulm">
  <material name="base_grey"><color rgba="0.55 0.57 0.60 1"/></material>
  <material name="tyre_black"><color rgba="0.08 0.08 0.08 1"/></material>
  <material name="arm_orange"><color rgba="0.95 0.50 0.10 1"/></material>
  <material name="arm_white"><color rgba="0.92 0.92 0.90 1"/></material>
  <material name="tool_blue"><color rgba="0.15 0.35 0.85 1"/></material>

  <link name="world"/>

  <!-- The RobuTER base on the floor: x, y [m] and heading theta [rad]. -->
  <joint name="base_planar" type="planar">
    <parent link="world"/>
    <child link="base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <link name="base_link">
    <visual>
      <!-- body 1.02 x 0.68 m, from 0.10 m ground clearance up to the 0.44 m deck -->
      <origin xyz="0 0 0.27" rpy="0 0 0"/>
      <geometry><box size="1.02 0.68 0.34"/></geometry>
      <material name="base_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.27" rpy="0 0 0"/>
      <geometry><box size="1.02 0.68 0.34"/></geometry>
    </collision>
  </link>

  <link name="wheel_left">
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.13" length="0.08"/></geometry>
      <material name="tyre_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.13" length="0.08"/></geometry>
    </collision>
  </link>
  <joint name="wheel_left_mount" type="fixed">
    <parent link="base_link"/>
    <child link="wheel_left"/>
    <origin xyz="0 0.38 0.13" rpy="0 0 0"/>
  </joint>

  <link name="wheel_right">
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.13" length="0.08"/></geometry>
      <material name="tyre_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.13" length="0.08"/></geometry>
    </collision>
  </link>
  <joint name="wheel_right_mount" type="fixed">
    <parent link="base_link"/>
    <child link="wheel_right"/>
    <origin xyz="0 -0.38 0.13" rpy="0 0 0"/>
  </joint>

  <!-- ULM arm. Joint 1 stands on the deck, through the shoulder, 122.0345 mm ahead of
       the base centre (fitted). -->
  <joint name="ulm_joint1" type="revolute">
    <parent link="base_link"/>
    <child link="ulm_link1"/>
    <origin xyz="0.1220345 0 0.44" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="40" velocity="1.0"/>
  </joint>
  <link name="ulm_link1">
    <visual>
      <origin xyz="0 0 0.2523133" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.5046266"/></geometry>
      <material name="arm_white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.2523133" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.5046266"/></geometry>
    </collision>
  </link>

  <!-- Shoulder at 944.6266 mm above the floor (fitted); +q2 swings the arm forward and up. -->
  <joint name="ulm_joint2" type="revolute">
    <parent link="ulm_link1"/>
    <child link="ulm_link2"/>
    <origin xyz="0 0 0.5046266" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="40" velocity="1.0"/>
  </joint>
  <link name="ulm_link2">
    <visual>
      <origin xyz="0 0 -0.19879315" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.3975863"/></geometry>
      <material name="arm_orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.19879315" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.3975863"/></geometry>
    </collision>
  </link>

  <!-- Elbow, 397.5863 mm below the shoulder at q = 0 (fitted). -->
  <joint name="ulm_joint3" type="revolute">
    <parent link="ulm_link2"/>
    <child link="ulm_link3"/>
    <origin xyz="0 0 -0.3975863" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.6179938779914944" upper="2.6179938779914944" effort="25" velocity="1.0"/>
  </joint>
  <link name="ulm_link3">
    <visual>
      <origin xyz="0.05 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.1"/></geometry>
      <material name="arm_white"/>
    </visual>
    <collision>
      <origin xyz="0.05 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.04" length="0.1"/></geometry>
    </collision>
  </link>

  <!-- Forearm roll; the joint-3 to joint-5 length 207.9416 mm is fitted, the split at
       joint 4 (100 mm) assumed. -->
  <joint name="ulm_joint4" type="revolute">
    <parent link="ulm_link3"/>
    <child link="ulm_link4"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="10" velocity="1.5"/>
  </joint>
  <link name="ulm_link4">
    <visual>
      <origin xyz="0.0539708 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.035" length="0.1079416"/></geometry>
      <material name="arm_orange"/>
    </visual>
    <collision>
      <origin xyz="0.0539708 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.035" length="0.1079416"/></geometry>
    </collision>
  </link>

  <!-- Wrist pitch; +q5 pitches opposite to +q2. -->
  <joint name="ulm_joint5" type="revolute">
    <parent link="ulm_link4"/>
    <child link="ulm_link5"/>
    <origin xyz="0.1079416 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="10" velocity="1.5"/>
  </joint>
  <link name="ulm_link5">
    <visual>
      <origin xyz="0.03 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.06"/></geometry>
      <material name="arm_white"/>
    </visual>
    <collision>
      <origin xyz="0.03 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.06"/></geometry>
    </collision>
  </link>

  <!-- Tool roll, 60 mm beyond joint 5 (assumed split of the fitted 107.4786 mm). -->
  <joint name="ulm_joint6" type="revolute">
    <parent link="ulm_link5"/>
    <child link="ulm_link6"/>
    <origin xyz="0.06 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="5" velocity="2.0"/>
  </joint>
  <link name="ulm_link6">
    <visual>
      <!-- two-finger gripper body -->
      <origin xyz="0.02 0 0" rpy="0 0 0"/>
      <geometry><box size="0.04 0.08 0.05"/></geometry>
      <material name="tool_blue"/>
    </visual>
    <collision>
      <origin xyz="0.02 0 0" rpy="0 0 0"/>
      <geometry><box size="0.04 0.08 0.05"/></geometry>
    </collision>
  </link>

  <!-- Tool point between the fingers, 107.4786 mm beyond joint 5 (fitted). -->
  <joint name="ulm_tool_joint" type="fixed">
    <parent link="ulm_link6"/>
    <child link="ulm_tool"/>
    <origin xyz="0.0474786 0 0" rpy="0 0 0"/>
  </joint>
  <link name="ulm_tool"/>
</robot>
