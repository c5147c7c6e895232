<?xml version="1.0"?>
<!-- Generated from robot/src/monte02.rs by the gen_monte02 example of asa-robot; do not edit by hand. -->
<robot name="monte02">
  <link name="link_base">
    <inertial>
      <origin xyz="0 0 0.17" rpy="0 0 0"/>
      <mass value="40"/>
      <inertia ixx="0.7253333333333334" ixy="0" ixz="0" iyy="1.2373333333333334" iyz="0" izz="1.5786666666666669"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.17" rpy="0 0 0"/>
      <geometry><box size="0.56 0.4 0.24"/></geometry>
      <material name="rgba 0.18 0.18 0.2 1"><color rgba="0.18 0.18 0.2 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.17" rpy="0 0 0"/>
      <geometry><box size="0.56 0.4 0.24"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.345" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1" length="0.11"/></geometry>
      <material name="rgba 0.55 0.57 0.6 1"><color rgba="0.55 0.57 0.6 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.345" rpy="0 0 0"/>
      <geometry><cylinder radius="0.1" length="0.11"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.22 0 0.03" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="rgba 0.05 0.05 0.06 1"><color rgba="0.05 0.05 0.06 1"/></material>
    </visual>
    <visual>
      <origin xyz="-0.22 0 0.03" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
      <material name="rgba 0.05 0.05 0.06 1"><color rgba="0.05 0.05 0.06 1"/></material>
    </visual>
  </link>
  <link name="link_chassis_left_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0026" ixy="0" ixz="0" iyy="0.0026" iyz="0" izz="0.0048"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.08" length="0.04"/></geometry>
      <material name="rgba 0.05 0.05 0.06 1"><color rgba="0.05 0.05 0.06 1"/></material>
    </visual>
  </link>
  <link name="link_chassis_right_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0026" ixy="0" ixz="0" iyy="0.0026" iyz="0" izz="0.0048"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.08" length="0.04"/></geometry>
      <material name="rgba 0.05 0.05 0.06 1"><color rgba="0.05 0.05 0.06 1"/></material>
    </visual>
  </link>
  <link name="link_w1_waist">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.00256" ixy="0" ixz="0" iyy="0.00256" iyz="0" izz="0.00256"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
      <material name="rgba 0.55 0.57 0.6 1"><color rgba="0.55 0.57 0.6 1"/></material>
    </visual>
  </link>
  <link name="link_w2_waist">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.00256" ixy="0" ixz="0" iyy="0.00256" iyz="0" izz="0.00256"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.08"/></geometry>
      <material name="rgba 0.55 0.57 0.6 1"><color rgba="0.55 0.57 0.6 1"/></material>
    </visual>
  </link>
  <link name="link_w3_torso">
    <inertial>
      <origin xyz="0 0 0.55" rpy="0 0 0"/>
      <mass value="15"/>
      <inertia ixx="0.7744999999999999" ixy="0" ixz="0" iyy="0.6845" iyz="0" izz="0.23399999999999999"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.55" rpy="0 0 0"/>
      <geometry><box size="0.24 0.36 0.7"/></geometry>
      <material name="rgba 0.92 0.92 0.94 1"><color rgba="0.92 0.92 0.94 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.55" rpy="0 0 0"/>
      <geometry><box size="0.24 0.36 0.7"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.2"/></geometry>
      <material name="rgba 0.55 0.57 0.6 1"><color rgba="0.55 0.57 0.6 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><cylinder radius="0.08" length="0.2"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.975" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.15"/></geometry>
      <material name="rgba 0.55 0.57 0.6 1"><color rgba="0.55 0.57 0.6 1"/></material>
    </visual>
    <visual>
      <origin xyz="0.121 0 0.75" rpy="0 0 0"/>
      <geometry><box size="0.01 0.2 0.08"/></geometry>
      <material name="rgba 0.1 0.45 0.85 1"><color rgba="0.1 0.45 0.85 1"/></material>
    </visual>
  </link>
  <link name="link_h1_neck">
    <inertial>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.0004933333333333334" ixy="0" ixz="0" iyy="0.0004933333333333334" iyz="0" izz="0.00032"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.1"/></geometry>
      <material name="rgba 0.55 0.57 0.6 1"><color rgba="0.55 0.57 0.6 1"/></material>
    </visual>
  </link>
  <link name="link_h2_head">
    <inertial>
      <origin xyz="0.02 0 0.02" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0101" ixy="0" ixz="0" iyy="0.0081" iyz="0" izz="0.0101"/>
    </inertial>
    <visual>
      <origin xyz="0.02 0 0.02" rpy="0 0 0"/>
      <geometry><box size="0.18 0.22 0.18"/></geometry>
      <material name="rgba 0.92 0.92 0.94 1"><color rgba="0.92 0.92 0.94 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.02 0 0.02" rpy="0 0 0"/>
      <geometry><box size="0.18 0.22 0.18"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.11 0 0.03" rpy="0 0 0"/>
      <geometry><box size="0.02 0.18 0.06"/></geometry>
      <material name="rgba 0.05 0.05 0.06 1"><color rgba="0.05 0.05 0.06 1"/></material>
    </visual>
  </link>
  <link name="link_head_camera">
  </link>
  <link name="link_l0_arm_base">
    <inertial>
      <origin xyz="0 0 0.1665" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.014995500000000002" ixy="0" ixz="0" iyy="0.014995500000000002" iyz="0" izz="0.00226875"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="rgba 0.18 0.18 0.2 1"><color rgba="0.18 0.18 0.2 1"/></material>
    </visual>
    <visual>
      <origin xyz="0 0 0.1665" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.333"/></geometry>
      <material name="rgba 0.92 0.92 0.94 1"><color rgba="0.92 0.92 0.94 1"/></material>
    </visual>
  </link>
  <link name="link_l1_shoulder">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.7"/>
      <inertia ixx="0.0038879999999999995" ixy="0" ixz="0" iyy="0.0038879999999999995" iyz="0" izz="0.0038879999999999995"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="rgba 0.18 0.18 0.2 1"><color rgba="0.18 0.18 0.2 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
  </link>
  <link name="link_l2_shoulder">
    <inertial>
      <origin xyz="0 -0.158 0" rpy="1.5707963267948963 0 0"/>
      <mass value="2.7"/>
      <inertia ixx="0.024509475000000003" ixy="0" ixz="0" iyy="0.024509475000000003" iyz="0" izz="0.004083750000000001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="rgba 0.18 0.18 0.2 1"><color rgba="0.18 0.18 0.2 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 -0.158 0" rpy="1.5707963267948963 0 0"/>
      <geometry><cylinder radius="0.055" length="0.316"/></geometry>
      <material name="rgba 0.92 0.92 0.94 1"><color rgba="0.92 0.92 0.94 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 -0.158 0" rpy="1.5707963267948963 0 0"/>
      <geometry><cylinder radius="0.055" length="0.316"/></geometry>
    </collision>
  </link>
  <link name="link_l3_upper_arm">
    <inertial>
      <origin xyz="0.04125 0 0" rpy="0 1.5707963267948966 0"/>
      <mass value="2"/>
      <inertia ixx="0.002646875" ixy="0" ixz="0" iyy="0.002646875" iyz="0" izz="0.003025"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="rgba 0.18 0.18 0.2 1"><color rgba="0.18 0.18 0.2 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.04125 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.055" length="0.0825"/></geometry>
      <material name="rgba 0.55 0.57 0.6 1"><color rgba="0.55 0.57 0.6 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.04125 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.055" length="0.0825"/></geometry>
    </collision>
  </link>
  <link name="link_l4_elbow">
    <inertial>
      <origin xyz="-0.04125 0.192 0" rpy="-1.5707963267948966 -0.2116268087656298 0.21162680876562978"/>
      <mass value="2"/>
      <inertia ixx="0.027222875000000004" ixy="0" ixz="0" iyy="0.027222875000000004" iyz="0" izz="0.003025"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="rgba 0.18 0.18 0.2 1"><color rgba="0.18 0.18 0.2 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.04125 0.192 0" rpy="-1.5707963267948966 -0.2116268087656298 0.21162680876562978"/>
      <geometry><cylinder radius="0.055" length="0.39276233271534583"/></geometry>
      <material name="rgba 0.92 0.92 0.94 1"><color rgba="0.92 0.92 0.94 1"/></material>
    </visual>
    <collision>
      <origin xyz="-0.04125 0.192 0" rpy="-1.5707963267948966 -0.2116268087656298 0.21162680876562978"/>
      <geometry><cylinder radius="0.055" length="0.39276233271534583"/></geometry>
    </collision>
  </link>
  <link name="link_l5_forearm">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.0028799999999999997" ixy="0" ixz="0" iyy="0.0028799999999999997" iyz="0" izz="0.0028799999999999997"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="rgba 0.18 0.18 0.2 1"><color rgba="0.18 0.18 0.2 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
  </link>
  <link name="link_l6_wrist">
    <inertial>
      <origin xyz="0.044 0 0" rpy="0 1.5707963267948966 0"/>
      <mass value="1"/>
      <inertia ixx="0.0014015833333333335" ixy="0" ixz="0" iyy="0.0014015833333333335" iyz="0" izz="0.0015125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="rgba 0.18 0.18 0.2 1"><color rgba="0.18 0.18 0.2 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.044 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.055" length="0.088"/></geometry>
      <material name="rgba 0.92 0.92 0.94 1"><color rgba="0.92 0.92 0.94 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.044 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.055" length="0.088"/></geometry>
    </collision>
  </link>
  <link name="link_l7_flange">
    <inertial>
      <origin xyz="0 0 0.0535" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0008551666666666667" ixy="0" ixz="0" iyy="0.0008551666666666667" iyz="0" izz="0.00075625"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="rgba 0.18 0.18 0.2 1"><color rgba="0.18 0.18 0.2 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.0535" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.107"/></geometry>
      <material name="rgba 0.55 0.57 0.6 1"><color rgba="0.55 0.57 0.6 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.0535" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.107"/></geometry>
    </collision>
  </link>
  <link name="link_l_hand">
    <inertial>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.0017999999999999997" ixy="0" ixz="0" iyy="0.00036" iyz="0" izz="0.0017999999999999997"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><box size="0.06 0.18 0.06"/></geometry>
      <material name="rgba 0.92 0.92 0.94 1"><color rgba="0.92 0.92 0.94 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><box size="0.06 0.18 0.06"/></geometry>
    </collision>
  </link>
  <link name="link_l_finger_b">
    <inertial>
      <origin xyz="0 -0.01 0.08" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.000012083333333333335" ixy="0" ixz="0" iyy="0.000012083333333333335" iyz="0" izz="0.0000033333333333333337"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.01 0.08" rpy="0 0 0"/>
      <geometry><box size="0.02 0.02 0.05"/></geometry>
      <material name="rgba 0.18 0.18 0.2 1"><color rgba="0.18 0.18 0.2 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 -0.01 0.08" rpy="0 0 0"/>
      <geometry><box size="0.02 0.02 0.05"/></geometry>
    </collision>
  </link>
  <link name="link_l_finger_a">
    <inertial>
      <origin xyz="0 0.01 0.08" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.000012083333333333335" ixy="0" ixz="0" iyy="0.000012083333333333335" iyz="0" izz="0.0000033333333333333337"/>
    </inertial>
    <visual>
      <origin xyz="0 0.01 0.08" rpy="0 0 0"/>
      <geometry><box size="0.02 0.02 0.05"/></geometry>
      <material name="rgba 0.18 0.18 0.2 1"><color rgba="0.18 0.18 0.2 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0.01 0.08" rpy="0 0 0"/>
      <geometry><box size="0.02 0.02 0.05"/></geometry>
    </collision>
  </link>
  <link name="link_l_tcp">
  </link>
  <link name="link_l_wrist_camera">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.02 0.06 0.024"/></geometry>
      <material name="rgba 0.05 0.05 0.06 1"><color rgba="0.05 0.05 0.06 1"/></material>
    </visual>
  </link>
  <link name="link_r0_arm_base">
    <inertial>
      <origin xyz="0 0 0.1665" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.014995500000000002" ixy="0" ixz="0" iyy="0.014995500000000002" iyz="0" izz="0.00226875"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="rgba 0.18 0.18 0.2 1"><color rgba="0.18 0.18 0.2 1"/></material>
    </visual>
    <visual>
      <origin xyz="0 0 0.1665" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.333"/></geometry>
      <material name="rgba 0.92 0.92 0.94 1"><color rgba="0.92 0.92 0.94 1"/></material>
    </visual>
  </link>
  <link name="link_r1_shoulder">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.7"/>
      <inertia ixx="0.0038879999999999995" ixy="0" ixz="0" iyy="0.0038879999999999995" iyz="0" izz="0.0038879999999999995"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="rgba 0.18 0.18 0.2 1"><color rgba="0.18 0.18 0.2 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
  </link>
  <link name="link_r2_shoulder">
    <inertial>
      <origin xyz="0 -0.158 0" rpy="1.5707963267948963 0 0"/>
      <mass value="2.7"/>
      <inertia ixx="0.024509475000000003" ixy="0" ixz="0" iyy="0.024509475000000003" iyz="0" izz="0.004083750000000001"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="rgba 0.18 0.18 0.2 1"><color rgba="0.18 0.18 0.2 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 -0.158 0" rpy="1.5707963267948963 0 0"/>
      <geometry><cylinder radius="0.055" length="0.316"/></geometry>
      <material name="rgba 0.92 0.92 0.94 1"><color rgba="0.92 0.92 0.94 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 -0.158 0" rpy="1.5707963267948963 0 0"/>
      <geometry><cylinder radius="0.055" length="0.316"/></geometry>
    </collision>
  </link>
  <link name="link_r3_upper_arm">
    <inertial>
      <origin xyz="0.04125 0 0" rpy="0 1.5707963267948966 0"/>
      <mass value="2"/>
      <inertia ixx="0.002646875" ixy="0" ixz="0" iyy="0.002646875" iyz="0" izz="0.003025"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="rgba 0.18 0.18 0.2 1"><color rgba="0.18 0.18 0.2 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.04125 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.055" length="0.0825"/></geometry>
      <material name="rgba 0.55 0.57 0.6 1"><color rgba="0.55 0.57 0.6 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.04125 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.055" length="0.0825"/></geometry>
    </collision>
  </link>
  <link name="link_r4_elbow">
    <inertial>
      <origin xyz="-0.04125 0.192 0" rpy="-1.5707963267948966 -0.2116268087656298 0.21162680876562978"/>
      <mass value="2"/>
      <inertia ixx="0.027222875000000004" ixy="0" ixz="0" iyy="0.027222875000000004" iyz="0" izz="0.003025"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="rgba 0.18 0.18 0.2 1"><color rgba="0.18 0.18 0.2 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.04125 0.192 0" rpy="-1.5707963267948966 -0.2116268087656298 0.21162680876562978"/>
      <geometry><cylinder radius="0.055" length="0.39276233271534583"/></geometry>
      <material name="rgba 0.92 0.92 0.94 1"><color rgba="0.92 0.92 0.94 1"/></material>
    </visual>
    <collision>
      <origin xyz="-0.04125 0.192 0" rpy="-1.5707963267948966 -0.2116268087656298 0.21162680876562978"/>
      <geometry><cylinder radius="0.055" length="0.39276233271534583"/></geometry>
    </collision>
  </link>
  <link name="link_r5_forearm">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2"/>
      <inertia ixx="0.0028799999999999997" ixy="0" ixz="0" iyy="0.0028799999999999997" iyz="0" izz="0.0028799999999999997"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="rgba 0.18 0.18 0.2 1"><color rgba="0.18 0.18 0.2 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
  </link>
  <link name="link_r6_wrist">
    <inertial>
      <origin xyz="0.044 0 0" rpy="0 1.5707963267948966 0"/>
      <mass value="1"/>
      <inertia ixx="0.0014015833333333335" ixy="0" ixz="0" iyy="0.0014015833333333335" iyz="0" izz="0.0015125"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="rgba 0.18 0.18 0.2 1"><color rgba="0.18 0.18 0.2 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.044 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.055" length="0.088"/></geometry>
      <material name="rgba 0.92 0.92 0.94 1"><color rgba="0.92 0.92 0.94 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.044 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.055" length="0.088"/></geometry>
    </collision>
  </link>
  <link name="link_r7_flange">
    <inertial>
      <origin xyz="0 0 0.0535" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0008551666666666667" ixy="0" ixz="0" iyy="0.0008551666666666667" iyz="0" izz="0.00075625"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="rgba 0.18 0.18 0.2 1"><color rgba="0.18 0.18 0.2 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.0535" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.107"/></geometry>
      <material name="rgba 0.55 0.57 0.6 1"><color rgba="0.55 0.57 0.6 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.0535" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.107"/></geometry>
    </collision>
  </link>
  <link name="link_r_hand">
    <inertial>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.0017999999999999997" ixy="0" ixz="0" iyy="0.00036" iyz="0" izz="0.0017999999999999997"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><box size="0.06 0.18 0.06"/></geometry>
      <material name="rgba 0.92 0.92 0.94 1"><color rgba="0.92 0.92 0.94 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><box size="0.06 0.18 0.06"/></geometry>
    </collision>
  </link>
  <link name="link_r_finger_b">
    <inertial>
      <origin xyz="0 -0.01 0.08" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.000012083333333333335" ixy="0" ixz="0" iyy="0.000012083333333333335" iyz="0" izz="0.0000033333333333333337"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.01 0.08" rpy="0 0 0"/>
      <geometry><box size="0.02 0.02 0.05"/></geometry>
      <material name="rgba 0.18 0.18 0.2 1"><color rgba="0.18 0.18 0.2 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 -0.01 0.08" rpy="0 0 0"/>
      <geometry><box size="0.02 0.02 0.05"/></geometry>
    </collision>
  </link>
  <link name="link_r_finger_a">
    <inertial>
      <origin xyz="0 0.01 0.08" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.000012083333333333335" ixy="0" ixz="0" iyy="0.000012083333333333335" iyz="0" izz="0.0000033333333333333337"/>
    </inertial>
    <visual>
      <origin xyz="0 0.01 0.08" rpy="0 0 0"/>
      <geometry><box size="0.02 0.02 0.05"/></geometry>
      <material name="rgba 0.18 0.18 0.2 1"><color rgba="0.18 0.18 0.2 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0.01 0.08" rpy="0 0 0"/>
      <geometry><box size="0.02 0.02 0.05"/></geometry>
    </collision>
  </link>
  <link name="link_r_tcp">
  </link>
  <link name="link_r_wrist_camera">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.02 0.06 0.024"/></geometry>
      <material name="rgba 0.05 0.05 0.06 1"><color rgba="0.05 0.05 0.06 1"/></material>
    </visual>
  </link>
  <joint name="joint_chassis_left_wheel" type="continuous">
    <parent link="link_base"/>
    <child link="link_chassis_left_wheel"/>
    <origin xyz="0 0.225 0.08" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0" velocity="20" effort="50"/>
    <dynamics damping="0.5"/>
  </joint>
  <joint name="joint_chassis_right_wheel" type="continuous">
    <parent link="link_base"/>
    <child link="link_chassis_right_wheel"/>
    <origin xyz="0 -0.225 0.08" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0" velocity="20" effort="50"/>
    <dynamics damping="0.5"/>
  </joint>
  <joint name="joint_w1_waist_yaw" type="revolute">
    <parent link="link_base"/>
    <child link="link_w1_waist"/>
    <origin xyz="0 0 0.4" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="0.5" effort="300"/>
    <dynamics damping="50"/>
  </joint>
  <joint name="joint_w2_waist_pitch" type="revolute">
    <parent link="link_w1_waist"/>
    <child link="link_w2_waist"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.3" upper="0.8" velocity="0.5" effort="300"/>
    <dynamics damping="50"/>
  </joint>
  <joint name="joint_w3_waist_roll" type="revolute">
    <parent link="link_w2_waist"/>
    <child link="link_w3_torso"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.3" upper="0.3" velocity="0.5" effort="300"/>
    <dynamics damping="50"/>
  </joint>
  <joint name="joint_h1_head_yaw" type="revolute">
    <parent link="link_w3_torso"/>
    <child link="link_h1_neck"/>
    <origin xyz="0 0 1.05" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.3" upper="1.3" velocity="2" effort="20"/>
    <dynamics damping="1"/>
  </joint>
  <joint name="joint_h2_head_pitch" type="revolute">
    <parent link="link_h1_neck"/>
    <child link="link_h2_head"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1" upper="0.8" velocity="2" effort="20"/>
    <dynamics damping="1"/>
  </joint>
  <joint name="joint_head_camera" type="fixed">
    <parent link="link_h2_head"/>
    <child link="link_head_camera"/>
    <origin xyz="0.12 0 0.03" rpy="0 0 0"/>
  </joint>
  <joint name="joint_l0_arm_base" type="fixed">
    <parent link="link_w3_torso"/>
    <child link="link_l0_arm_base"/>
    <origin xyz="0 0.05 0.8" rpy="-1.5707963267948966 0 0"/>
  </joint>
  <joint name="joint_l1_shoulder_pitch" type="revolute">
    <parent link="link_l0_arm_base"/>
    <child link="link_l1_shoulder"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87"/>
    <dynamics damping="30"/>
  </joint>
  <joint name="joint_l2_shoulder_roll" type="revolute">
    <parent link="link_l1_shoulder"/>
    <child link="link_l2_shoulder"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" velocity="2.175" effort="87"/>
    <dynamics damping="30"/>
  </joint>
  <joint name="joint_l3_shoulder_yaw" type="revolute">
    <parent link="link_l2_shoulder"/>
    <child link="link_l3_upper_arm"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87"/>
    <dynamics damping="15"/>
  </joint>
  <joint name="joint_l4_elbow_pitch" type="revolute">
    <parent link="link_l3_upper_arm"/>
    <child link="link_l4_elbow"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" velocity="2.175" effort="87"/>
    <dynamics damping="15"/>
  </joint>
  <joint name="joint_l5_forearm_roll" type="revolute">
    <parent link="link_l4_elbow"/>
    <child link="link_l5_forearm"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12"/>
    <dynamics damping="3"/>
  </joint>
  <joint name="joint_l6_wrist_pitch" type="revolute">
    <parent link="link_l5_forearm"/>
    <child link="link_l6_wrist"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" velocity="2.61" effort="12"/>
    <dynamics damping="3"/>
  </joint>
  <joint name="joint_l7_wrist_roll" type="revolute">
    <parent link="link_l6_wrist"/>
    <child link="link_l7_flange"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12"/>
    <dynamics damping="1.5"/>
  </joint>
  <joint name="joint_l_hand" type="fixed">
    <parent link="link_l7_flange"/>
    <child link="link_l_hand"/>
    <origin xyz="0 0 0.107" rpy="0 0 -0.7853981633974483"/>
  </joint>
  <joint name="joint_l_gripper_centre" type="prismatic">
    <parent link="link_l_hand"/>
    <child link="link_l_finger_b"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.05" velocity="0.1" effort="100"/>
    <dynamics damping="2"/>
    <mimic joint="joint_l_gripper" multiplier="0.5" offset="0"/>
  </joint>
  <joint name="joint_l_gripper" type="prismatic">
    <parent link="link_l_finger_b"/>
    <child link="link_l_finger_a"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.1" velocity="0.2" effort="70"/>
    <dynamics damping="2"/>
  </joint>
  <joint name="joint_l_tcp" type="fixed">
    <parent link="link_l_hand"/>
    <child link="link_l_tcp"/>
    <origin xyz="0 0 0.1034" rpy="0 0 0"/>
  </joint>
  <joint name="joint_l_wrist_camera" type="fixed">
    <parent link="link_l_hand"/>
    <child link="link_l_wrist_camera"/>
    <origin xyz="0.05 0 0.03" rpy="0 -1.5707963267948966 0"/>
  </joint>
  <joint name="joint_r0_arm_base" type="fixed">
    <parent link="link_w3_torso"/>
    <child link="link_r0_arm_base"/>
    <origin xyz="0 -0.05 0.8" rpy="1.5707963267948966 0 0"/>
  </joint>
  <joint name="joint_r1_shoulder_pitch" type="revolute">
    <parent link="link_r0_arm_base"/>
    <child link="link_r1_shoulder"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87"/>
    <dynamics damping="30"/>
  </joint>
  <joint name="joint_r2_shoulder_roll" type="revolute">
    <parent link="link_r1_shoulder"/>
    <child link="link_r2_shoulder"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" velocity="2.175" effort="87"/>
    <dynamics damping="30"/>
  </joint>
  <joint name="joint_r3_shoulder_yaw" type="revolute">
    <parent link="link_r2_shoulder"/>
    <child link="link_r3_upper_arm"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.175" effort="87"/>
    <dynamics damping="15"/>
  </joint>
  <joint name="joint_r4_elbow_pitch" type="revolute">
    <parent link="link_r3_upper_arm"/>
    <child link="link_r4_elbow"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" velocity="2.175" effort="87"/>
    <dynamics damping="15"/>
  </joint>
  <joint name="joint_r5_forearm_roll" type="revolute">
    <parent link="link_r4_elbow"/>
    <child link="link_r5_forearm"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12"/>
    <dynamics damping="3"/>
  </joint>
  <joint name="joint_r6_wrist_pitch" type="revolute">
    <parent link="link_r5_forearm"/>
    <child link="link_r6_wrist"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" velocity="2.61" effort="12"/>
    <dynamics damping="3"/>
  </joint>
  <joint name="joint_r7_wrist_roll" type="revolute">
    <parent link="link_r6_wrist"/>
    <child link="link_r7_flange"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.61" effort="12"/>
    <dynamics damping="1.5"/>
  </joint>
  <joint name="joint_r_hand" type="fixed">
    <parent link="link_r7_flange"/>
    <child link="link_r_hand"/>
    <origin xyz="0 0 0.107" rpy="0 0 -0.7853981633974483"/>
  </joint>
  <joint name="joint_r_gripper_centre" type="prismatic">
    <parent link="link_r_hand"/>
    <child link="link_r_finger_b"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.05" velocity="0.1" effort="100"/>
    <dynamics damping="2"/>
    <mimic joint="joint_r_gripper" multiplier="0.5" offset="0"/>
  </joint>
  <joint name="joint_r_gripper" type="prismatic">
    <parent link="link_r_finger_b"/>
    <child link="link_r_finger_a"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.1" velocity="0.2" effort="70"/>
    <dynamics damping="2"/>
  </joint>
  <joint name="joint_r_tcp" type="fixed">
    <parent link="link_r_hand"/>
    <child link="link_r_tcp"/>
    <origin xyz="0 0 0.1034" rpy="0 0 0"/>
  </joint>
  <joint name="joint_r_wrist_camera" type="fixed">
    <parent link="link_r_hand"/>
    <child link="link_r_wrist_camera"/>
    <origin xyz="0.05 0 0.03" rpy="0 -1.5707963267948966 0"/>
  </joint>
</robot>
