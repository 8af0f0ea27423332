<?xml version="1.0"?>
<robot name="chair">
  <link name="chair">
    <inertial>
      <origin xyz="-0.0365217 0 0.317826" rpy="0 0 0"/>
      <mass value="11.5"/>
      <inertia ixx="0.816222" ixy="0" ixz="0" iyy="0.896738" iyz="0" izz="0.360669"/>
    </inertial>
    <visual>
      <origin xyz="0.15 0 0.095" rpy="0 0 0"/>
      <geometry><box size="0.3 0.05 0.03"/></geometry>
      <material name="rgba_15_15_15_100"><color rgba="0.15 0.15 0.15 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.15 0 0.095" rpy="0 0 0"/>
      <geometry><box size="0.3 0.05 0.03"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.0464 0.1427 0.095" rpy="0 0 1.25664"/>
      <geometry><box size="0.3 0.05 0.03"/></geometry>
      <material name="rgba_15_15_15_100"><color rgba="0.15 0.15 0.15 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.0464 0.1427 0.095" rpy="0 0 1.25664"/>
      <geometry><box size="0.3 0.05 0.03"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.1214 0.0882 0.095" rpy="0 0 2.51327"/>
      <geometry><box size="0.3 0.05 0.03"/></geometry>
      <material name="rgba_15_15_15_100"><color rgba="0.15 0.15 0.15 1"/></material>
    </visual>
    <collision>
      <origin xyz="-0.1214 0.0882 0.095" rpy="0 0 2.51327"/>
      <geometry><box size="0.3 0.05 0.03"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.1214 -0.0882 0.095" rpy="0 0 3.76991"/>
      <geometry><box size="0.3 0.05 0.03"/></geometry>
      <material name="rgba_15_15_15_100"><color rgba="0.15 0.15 0.15 1"/></material>
    </visual>
    <collision>
      <origin xyz="-0.1214 -0.0882 0.095" rpy="0 0 3.76991"/>
      <geometry><box size="0.3 0.05 0.03"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.0464 -0.1427 0.095" rpy="0 0 5.02655"/>
      <geometry><box size="0.3 0.05 0.03"/></geometry>
      <material name="rgba_15_15_15_100"><color rgba="0.15 0.15 0.15 1"/></material>
    </visual>
    <collision>
      <origin xyz="0.0464 -0.1427 0.095" rpy="0 0 5.02655"/>
      <geometry><box size="0.3 0.05 0.03"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.26" rpy="0 0 0"/>
      <geometry><box size="0.06 0.06 0.3"/></geometry>
      <material name="rgba_30_30_30_100"><color rgba="0.3 0.3 0.3 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.26" rpy="0 0 0"/>
      <geometry><box size="0.06 0.06 0.3"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.45" rpy="0 0 0"/>
      <geometry><box size="0.46 0.46 0.08"/></geometry>
      <material name="rgba_70_10_10_100"><color rgba="0.7 0.1 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.45" rpy="0 0 0"/>
      <geometry><box size="0.46 0.46 0.08"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.21 0 0.72" rpy="0 0 0"/>
      <geometry><box size="0.06 0.42 0.45"/></geometry>
      <material name="rgba_70_10_10_100"><color rgba="0.7 0.1 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="-0.21 0 0.72" rpy="0 0 0"/>
      <geometry><box size="0.06 0.42 0.45"/></geometry>
    </collision>
  </link>
  <link name="fork_0">
    <inertial>
      <origin xyz="-0.0175 0 -0.02" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/>
    </inertial>
    <visual>
      <origin xyz="-0.0175 0 -0.0275" rpy="0 0 0"/>
      <geometry><box size="0.055 0.02 0.055"/></geometry>
    </visual>
  </link>
  <link name="wheel_0">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="5e-05" ixy="0" ixz="0" iyy="5e-05" iyz="0" izz="5e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5708 0 0"/>
      <geometry><cylinder radius="0.025" length="0.02"/></geometry>
      <material name="rubber"><color rgba="0.05 0.05 0.05 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
  </link>
  <joint name="swivel_0" type="continuous">
    <parent link="chair"/>
    <child link="fork_0"/>
    <origin xyz="0.3 0 0.08" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="wheel_0" type="continuous">
    <parent link="fork_0"/>
    <child link="wheel_0"/>
    <origin xyz="-0.035 0 -0.055" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="fork_1">
    <inertial>
      <origin xyz="-0.0175 0 -0.02" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/>
    </inertial>
    <visual>
      <origin xyz="-0.0175 0 -0.0275" rpy="0 0 0"/>
      <geometry><box size="0.055 0.02 0.055"/></geometry>
    </visual>
  </link>
  <link name="wheel_1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="5e-05" ixy="0" ixz="0" iyy="5e-05" iyz="0" izz="5e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5708 0 0"/>
      <geometry><cylinder radius="0.025" length="0.02"/></geometry>
      <material name="rubber"><color rgba="0.05 0.05 0.05 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
  </link>
  <joint name="swivel_1" type="continuous">
    <parent link="chair"/>
    <child link="fork_1"/>
    <origin xyz="0.0927 0.2853 0.08" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="wheel_1" type="continuous">
    <parent link="fork_1"/>
    <child link="wheel_1"/>
    <origin xyz="-0.035 0 -0.055" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="fork_2">
    <inertial>
      <origin xyz="-0.0175 0 -0.02" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/>
    </inertial>
    <visual>
      <origin xyz="-0.0175 0 -0.0275" rpy="0 0 0"/>
      <geometry><box size="0.055 0.02 0.055"/></geometry>
    </visual>
  </link>
  <link name="wheel_2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="5e-05" ixy="0" ixz="0" iyy="5e-05" iyz="0" izz="5e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5708 0 0"/>
      <geometry><cylinder radius="0.025" length="0.02"/></geometry>
      <material name="rubber"><color rgba="0.05 0.05 0.05 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
  </link>
  <joint name="swivel_2" type="continuous">
    <parent link="chair"/>
    <child link="fork_2"/>
    <origin xyz="-0.2427 0.1763 0.08" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="wheel_2" type="continuous">
    <parent link="fork_2"/>
    <child link="wheel_2"/>
    <origin xyz="-0.035 0 -0.055" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="fork_3">
    <inertial>
      <origin xyz="-0.0175 0 -0.02" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/>
    </inertial>
    <visual>
      <origin xyz="-0.0175 0 -0.0275" rpy="0 0 0"/>
      <geometry><box size="0.055 0.02 0.055"/></geometry>
    </visual>
  </link>
  <link name="wheel_3">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="5e-05" ixy="0" ixz="0" iyy="5e-05" iyz="0" izz="5e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5708 0 0"/>
      <geometry><cylinder radius="0.025" length="0.02"/></geometry>
      <material name="rubber"><color rgba="0.05 0.05 0.05 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
  </link>
  <joint name="swivel_3" type="continuous">
    <parent link="chair"/>
    <child link="fork_3"/>
    <origin xyz="-0.2427 -0.1763 0.08" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="wheel_3" type="continuous">
    <parent link="fork_3"/>
    <child link="wheel_3"/>
    <origin xyz="-0.035 0 -0.055" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="fork_4">
    <inertial>
      <origin xyz="-0.0175 0 -0.02" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/>
    </inertial>
    <visual>
      <origin xyz="-0.0175 0 -0.0275" rpy="0 0 0"/>
      <geometry><box size="0.055 0.02 0.055"/></geometry>
    </visual>
  </link>
  <link name="wheel_4">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="5e-05" ixy="0" ixz="0" iyy="5e-05" iyz="0" izz="5e-05"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5708 0 0"/>
      <geometry><cylinder radius="0.025" length="0.02"/></geometry>
      <material name="rubber"><color rgba="0.05 0.05 0.05 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.025"/></geometry>
    </collision>
  </link>
  <joint name="swivel_4" type="continuous">
    <parent link="chair"/>
    <child link="fork_4"/>
    <origin xyz="0.0927 -0.2853 0.08" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="wheel_4" type="continuous">
    <parent link="fork_4"/>
    <child link="wheel_4"/>
    <origin xyz="-0.035 0 -0.055" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
</robot>
