<?xml version="1.0"?>
<robot name="trolley">
  <link name="trolley">
    <inertial>
      <origin xyz="0 0 0.435" rpy="0 0 0"/>
      <mass value="8"/>
      <inertia ixx="0.89755" ixy="0" ixz="0" iyy="1.27855" iyz="0" izz="0.8522"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.12" rpy="0 0 0"/>
      <geometry><box size="0.8 0.5 0.03"/></geometry>
      <material name="rgba_50_35_20_100"><color rgba="0.5 0.35 0.2 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.12" rpy="0 0 0"/>
      <geometry><box size="0.8 0.5 0.03"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.75" rpy="0 0 0"/>
      <geometry><box size="0.8 0.5 0.03"/></geometry>
      <material name="rgba_50_35_20_100"><color rgba="0.5 0.35 0.2 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.75" rpy="0 0 0"/>
      <geometry><box size="0.8 0.5 0.03"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.385 0.235 0.435" rpy="0 0 0"/>
      <geometry><box size="0.03 0.03 0.63"/></geometry>
      <material name="rgba_60_60_60_100"><color rgba="0.6 0.6 0.6 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.385 0.235 0.435" rpy="0 0 0"/>
      <geometry><box size="0.03 0.03 0.63"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.385 0.235 0.435" rpy="0 0 0"/>
      <geometry><box size="0.03 0.03 0.63"/></geometry>
      <material name="rgba_60_60_60_100"><color rgba="0.6 0.6 0.6 1"/></material>
    </visual>
    <collision>
      <origin xyz="-0.385 0.235 0.435" rpy="0 0 0"/>
      <geometry><box size="0.03 0.03 0.63"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.385 -0.235 0.435" rpy="0 0 0"/>
      <geometry><box size="0.03 0.03 0.63"/></geometry>
      <material name="rgba_60_60_60_100"><color rgba="0.6 0.6 0.6 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.385 -0.235 0.435" rpy="0 0 0"/>
      <geometry><box size="0.03 0.03 0.63"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.385 -0.235 0.435" rpy="0 0 0"/>
      <geometry><box size="0.03 0.03 0.63"/></geometry>
      <material name="rgba_60_60_60_100"><color rgba="0.6 0.6 0.6 1"/></material>
    </visual>
    <collision>
      <origin xyz="-0.385 -0.235 0.435" rpy="0 0 0"/>
      <geometry><box size="0.03 0.03 0.63"/></geometry>
    </collision>
  </link>
  <link name="fork_0">
    <inertial>
      <origin xyz="-0.015 0 -0.02" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/>
    </inertial>
    <visual>
      <origin xyz="-0.015 0 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.05 0.02 0.06"/></geometry>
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
    <parent link="trolley"/>
    <child link="fork_0"/>
    <origin xyz="0.35 0.2 0.09" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="wheel_0" type="continuous">
    <parent link="fork_0"/>
    <child link="wheel_0"/>
    <origin xyz="-0.03 0 -0.06" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="fork_1">
    <inertial>
      <origin xyz="-0.015 0 -0.02" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/>
    </inertial>
    <visual>
      <origin xyz="-0.015 0 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.05 0.02 0.06"/></geometry>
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
    <parent link="trolley"/>
    <child link="fork_1"/>
    <origin xyz="0.35 -0.2 0.09" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="wheel_1" type="continuous">
    <parent link="fork_1"/>
    <child link="wheel_1"/>
    <origin xyz="-0.03 0 -0.06" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="fork_2">
    <inertial>
      <origin xyz="-0.015 0 -0.02" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/>
    </inertial>
    <visual>
      <origin xyz="-0.015 0 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.05 0.02 0.06"/></geometry>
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
    <parent link="trolley"/>
    <child link="fork_2"/>
    <origin xyz="-0.35 0.2 0.09" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="wheel_2" type="continuous">
    <parent link="fork_2"/>
    <child link="wheel_2"/>
    <origin xyz="-0.03 0 -0.06" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="fork_3">
    <inertial>
      <origin xyz="-0.015 0 -0.02" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/>
    </inertial>
    <visual>
      <origin xyz="-0.015 0 -0.03" rpy="0 0 0"/>
      <geometry><box size="0.05 0.02 0.06"/></geometry>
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
    <parent link="trolley"/>
    <child link="fork_3"/>
    <origin xyz="-0.35 -0.2 0.09" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="wheel_3" type="continuous">
    <parent link="fork_3"/>
    <child link="wheel_3"/>
    <origin xyz="-0.03 0 -0.06" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
</robot>
