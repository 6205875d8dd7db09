<?xml version="1.0"?>
<!-- A humanoid torso (fixed base) with a left arm of six revolute joints in UR5-like proportions
     (upper arm and forearm 0.4 m each, spherical wrist, paddle hand). Primitive boxes only, so the
     TinyRenderer frame stays cheap. Frame: x forward (towards the table), y to the robot's left, z up;
     the base frame sits on the floor. The head camera is not part of the URDF (see camera.py). -->
<robot name="selfdisc_humanoid">
  <material name="torso"><color rgba="0.55 0.57 0.62 1"/></material>
  <material name="head"><color rgba="0.85 0.85 0.88 1"/></material>
  <material name="arm"><color rgba="0.80 0.80 0.84 1"/></material>
  <material name="joint"><color rgba="0.25 0.27 0.32 1"/></material>
  <material name="hand"><color rgba="0.30 0.45 0.75 1"/></material>
  <link name="torso">
    <visual>
      <origin xyz="-0.10 0 0.35" rpy="0 0 0"/>
      <geometry><box size="0.24 0.30 0.70"/></geometry>
      <material name="joint"/>
    </visual>
    <collision>
      <origin xyz="-0.10 0 0.35" rpy="0 0 0"/>
      <geometry><box size="0.24 0.30 0.70"/></geometry>
    </collision>

    <visual>
      <origin xyz="-0.10 0 0.96" rpy="0 0 0"/>
      <geometry><box size="0.22 0.40 0.48"/></geometry>
      <material name="torso"/>
    </visual>
    <collision>
      <origin xyz="-0.10 0 0.96" rpy="0 0 0"/>
      <geometry><box size="0.22 0.40 0.48"/></geometry>
    </collision>

    <visual>
      <origin xyz="-0.06 0 1.33" rpy="0 0 0"/>
      <geometry><box size="0.16 0.15 0.18"/></geometry>
      <material name="head"/>
    </visual>
    <collision>
      <origin xyz="-0.06 0 1.33" rpy="0 0 0"/>
      <geometry><box size="0.16 0.15 0.18"/></geometry>
    </collision>

    <inertial>
      <origin xyz="-0.10 0 0.6" rpy="0 0 0"/>
      <mass value="30.0"/>
      <inertia ixx="1.0" ixy="0" ixz="0" iyy="1.0" iyz="0" izz="1.0"/>
    </inertial>

  </link>
  <link name="shoulder">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.10 0.10 0.10"/></geometry>
      <material name="joint"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.10 0.10 0.10"/></geometry>
    </collision>

    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.008" ixy="0" ixz="0" iyy="0.008" iyz="0" izz="0.008"/>
    </inertial>

  </link>
  <joint name="shoulder_pan" type="revolute">
    <parent link="torso"/>
    <child link="shoulder"/>
    <origin xyz="0.02 0.25 1.15" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.6" upper="1.2" effort="60" velocity="1.5"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="upper_arm">
    <visual>
      <origin xyz="0.20 0 0" rpy="0 0 0"/>
      <geometry><box size="0.40 0.09 0.09"/></geometry>
      <material name="arm"/>
    </visual>
    <collision>
      <origin xyz="0.20 0 0" rpy="0 0 0"/>
      <geometry><box size="0.40 0.09 0.09"/></geometry>
    </collision>

    <inertial>
      <origin xyz="0.20 0 0" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.012" ixy="0" ixz="0" iyy="0.012" iyz="0" izz="0.012"/>
    </inertial>

  </link>
  <joint name="shoulder_lift" type="revolute">
    <parent link="shoulder"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5" upper="2.0" effort="60" velocity="1.5"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="forearm">
    <visual>
      <origin xyz="0.20 0 0" rpy="0 0 0"/>
      <geometry><box size="0.40 0.08 0.08"/></geometry>
      <material name="arm"/>
    </visual>
    <collision>
      <origin xyz="0.20 0 0" rpy="0 0 0"/>
      <geometry><box size="0.40 0.08 0.08"/></geometry>
    </collision>

    <inertial>
      <origin xyz="0.20 0 0" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.008" ixy="0" ixz="0" iyy="0.008" iyz="0" izz="0.008"/>
    </inertial>

  </link>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0.40 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.7" upper="0.2" effort="40" velocity="2.0"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="wrist_1">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.07 0.07 0.07"/></geometry>
      <material name="joint"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.07 0.07 0.07"/></geometry>
    </collision>

    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/>
    </inertial>

  </link>
  <joint name="wrist_1" type="revolute">
    <parent link="forearm"/>
    <child link="wrist_1"/>
    <origin xyz="0.40 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5" upper="2.8" effort="10" velocity="2.5"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="wrist_2">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.06 0.06"/></geometry>
      <material name="joint"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.06 0.06"/></geometry>
    </collision>

    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0012" ixy="0" ixz="0" iyy="0.0012" iyz="0" izz="0.0012"/>
    </inertial>

  </link>
  <joint name="wrist_2" type="revolute">
    <parent link="wrist_1"/>
    <child link="wrist_2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.2" upper="1.2" effort="10" velocity="2.5"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="hand">
    <visual>
      <origin xyz="0.07 0 0" rpy="0 0 0"/>
      <geometry><box size="0.14 0.08 0.05"/></geometry>
      <material name="hand"/>
    </visual>
    <collision>
      <origin xyz="0.07 0 0" rpy="0 0 0"/>
      <geometry><box size="0.14 0.08 0.05"/></geometry>
    </collision>

    <inertial>
      <origin xyz="0.07 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/>
    </inertial>

  </link>
  <joint name="wrist_3" type="revolute">
    <parent link="wrist_2"/>
    <child link="hand"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.0" upper="2.0" effort="10" velocity="2.5"/>
    <dynamics damping="0.0" friction="0.0"/>
  </joint>
  <link name="ee">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/>
    </inertial>
  </link>
  <joint name="ee_fixed" type="fixed">
    <parent link="hand"/>
    <child link="ee"/>
    <origin xyz="0.14 0 0" rpy="0 0 0"/>
  </joint>
</robot>
