<?xml version="1.0"?>
<robot name="robot">
  <link name="world_anchor">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>
    </inertial>
  </link>
  <link name="slider_x">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <link name="slider_y">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <mass value="40"/>
      <inertia ixx="2.25833" ixy="0" ixz="0" iyy="2.25833" iyz="0" izz="1.25"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <geometry><cylinder radius="0.25" length="0.7"/></geometry>
      <material name="blue"><color rgba="0.2 0.4 0.9 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <geometry><cylinder radius="0.25" length="0.7"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.31 0 0.46" rpy="0 0 0"/>
      <geometry><box size="0.16 0.42 0.22"/></geometry>
      <material name="rgba_90_80_20_100"><color rgba="0.9 0.8 0.2 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.31 0 0.46" rpy="0 0 0"/>
      <geometry><box size="0.16 0.42 0.22"/></geometry>
    </collision>
  </link>
  <joint name="x" type="prismatic">
    <parent link="world_anchor"/>
    <child link="slider_x"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1000" upper="1000" effort="1000" velocity="5"/>
  </joint>
  <joint name="y" type="prismatic">
    <parent link="slider_x"/>
    <child link="slider_y"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1000" upper="1000" effort="1000" velocity="5"/>
  </joint>
  <joint name="yaw" type="continuous">
    <parent link="slider_y"/>
    <child link="base_link"/>
    <axis xyz="0 0 1"/>
  </joint>
</robot>
