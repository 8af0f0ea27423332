<?xml version="1.0"?>
<robot name="cart">
  <link name="cart">
    <inertial>
      <origin xyz="0 0 0.457143" rpy="0 0 0"/>
      <mass value="14"/>
      <inertia ixx="1.57649" ixy="0" ixz="0" iyy="1.68149" iyz="0" izz="0.478333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><box size="0.5 0.4 0.04"/></geometry>
      <material name="rgba_60_60_65_100"><color rgba="0.6 0.6 0.65 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><box size="0.5 0.4 0.04"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.6" rpy="0 0 0"/>
      <geometry><box size="0.5 0.4 0.9"/></geometry>
      <material name="rgba_75_75_80_100"><color rgba="0.75 0.75 0.8 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.6" rpy="0 0 0"/>
      <geometry><box size="0.5 0.4 0.9"/></geometry>
    </collision>
  </link>
  <link name="fork_0">
    <inertial>
      <origin xyz="-0.015 0 -0.02" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/>
    </inertial>
    <visual>
      <origin xyz="-0.015 0 -0.025" rpy="0 0 0"/>
      <geometry><box size="0.05 0.02 0.05"/></geometry>
    </visual>
  </link>
  <link name="wheel_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="7.2e-05" ixy="0" ixz="0" iyy="7.2e-05" iyz="0" izz="7.2e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5708 0 0"/>
      <geometry><cylinder radius="0.03" length="0.02"/></geometry>
      <material name="rubber"><color rgba="0.05 0.05 0.05 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
    </collision>
  </link>
  <joint name="swivel_0" type="continuous">
    <parent link="cart"/>
    <child link="fork_0"/>
    <origin xyz="0.2 0.15 0.08" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="wheel_0" type="continuous">
    <parent link="fork_0"/>
    <child link="wheel_0"/>
    <origin xyz="-0.03 0 -0.05" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="fork_1">
    <inertial>
      <origin xyz="-0.015 0 -0.02" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/>
    </inertial>
    <visual>
      <origin xyz="-0.015 0 -0.025" rpy="0 0 0"/>
      <geometry><box size="0.05 0.02 0.05"/></geometry>
    </visual>
  </link>
  <link name="wheel_1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="7.2e-05" ixy="0" ixz="0" iyy="7.2e-05" iyz="0" izz="7.2e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5708 0 0"/>
      <geometry><cylinder radius="0.03" length="0.02"/></geometry>
      <material name="rubber"><color rgba="0.05 0.05 0.05 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
    </collision>
  </link>
  <joint name="swivel_1" type="continuous">
    <parent link="cart"/>
    <child link="fork_1"/>
    <origin xyz="0.2 -0.15 0.08" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="wheel_1" type="continuous">
    <parent link="fork_1"/>
    <child link="wheel_1"/>
    <origin xyz="-0.03 0 -0.05" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="fork_2">
    <inertial>
      <origin xyz="-0.015 0 -0.02" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/>
    </inertial>
    <visual>
      <origin xyz="-0.015 0 -0.025" rpy="0 0 0"/>
      <geometry><box size="0.05 0.02 0.05"/></geometry>
    </visual>
  </link>
  <link name="wheel_2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="7.2e-05" ixy="0" ixz="0" iyy="7.2e-05" iyz="0" izz="7.2e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5708 0 0"/>
      <geometry><cylinder radius="0.03" length="0.02"/></geometry>
      <material name="rubber"><color rgba="0.05 0.05 0.05 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
    </collision>
  </link>
  <joint name="swivel_2" type="continuous">
    <parent link="cart"/>
    <child link="fork_2"/>
    <origin xyz="-0.2 0.15 0.08" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="wheel_2" type="continuous">
    <parent link="fork_2"/>
    <child link="wheel_2"/>
    <origin xyz="-0.03 0 -0.05" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="fork_3">
    <inertial>
      <origin xyz="-0.015 0 -0.02" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/>
    </inertial>
    <visual>
      <origin xyz="-0.015 0 -0.025" rpy="0 0 0"/>
      <geometry><box size="0.05 0.02 0.05"/></geometry>
    </visual>
  </link>
  <link name="wheel_3">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="7.2e-05" ixy="0" ixz="0" iyy="7.2e-05" iyz="0" izz="7.2e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5708 0 0"/>
      <geometry><cylinder radius="0.03" length="0.02"/></geometry>
      <material name="rubber"><color rgba="0.05 0.05 0.05 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.03"/></geometry>
    </collision>
  </link>
  <joint name="swivel_3" type="continuous">
    <parent link="cart"/>
    <child link="fork_3"/>
    <origin xyz="-0.2 -0.15 0.08" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="wheel_3" type="continuous">
    <parent link="fork_3"/>
    <child link="wheel_3"/>
    <origin xyz="-0.03 0 -0.05" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
</robot>
