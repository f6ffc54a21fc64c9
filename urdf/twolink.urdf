<?xml version="1.0" encoding="utf-8"?>
<robot name="twolink">
  <link name="base_link">
    <visual name="base_block">
      <geometry>
        <box size="0.2 0.2 0.1" />
      </geometry>
      <origin xyz="0.0 0.0 -0.05" rpy="0.0 0.0 0.0" />
      <material name="base_colour">
        <color rgba="0.5 0.5 0.5 1.0" />
      </material>
    </visual>
  </link>
  <link name="shoulder" />
  <link name="link1">
    <inertial>
      <origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0" />
      <mass value="1.0" />
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="1.0" iyz="0.0" izz="1.0" />
    </inertial>
    <visual name="link1_bar">
      <geometry>
        <box size="1.0 0.05 0.05" />
      </geometry>
      <origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0" />
      <material name="link1_colour">
        <color rgba="0.15 0.39 0.78 1.0" />
      </material>
    </visual>
    <visual name="link1_joint_marker">
      <geometry>
        <cylinder radius="0.06" length="0.08" />
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0" />
      <material name="joint_marker">
        <color rgba="0.2 0.2 0.2 1.0" />
      </material>
    </visual>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0" />
      <mass value="1.0" />
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="1.0" iyz="0.0" izz="1.0" />
    </inertial>
    <visual name="link2_bar">
      <geometry>
        <box size="1.0 0.05 0.05" />
      </geometry>
      <origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0" />
      <material name="link2_colour">
        <color rgba="0.9 0.45 0.1 1.0" />
      </material>
    </visual>
    <visual name="link2_joint_marker">
      <geometry>
        <cylinder radius="0.06" length="0.08" />
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0" />
      <material name="joint_marker">
        <color rgba="0.2 0.2 0.2 1.0" />
      </material>
    </visual>
  </link>
  <link name="tip">
    <visual name="tip_marker">
      <geometry>
        <sphere radius="0.04" />
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0" />
      <material name="tip_colour">
        <color rgba="0.8 0.1 0.1 1.0" />
      </material>
    </visual>
  </link>
  <joint name="mount" type="fixed">
    <parent link="base_link" />
    <child link="shoulder" />
    <origin xyz="0.0 0.0 0.0" rpy="1.5707963267948966 0.0 0.0" />
  </joint>
  <joint name="joint1" type="continuous">
    <parent link="shoulder" />
    <child link="link1" />
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0" />
    <axis xyz="0.0 0.0 1.0" />
  </joint>
  <joint name="joint2" type="continuous">
    <parent link="link1" />
    <child link="link2" />
    <origin xyz="1.0 0.0 0.0" rpy="0.0 0.0 0.0" />
    <axis xyz="0.0 0.0 1.0" />
  </joint>
  <joint name="tip_joint" type="fixed">
    <parent link="link2" />
    <child link="tip" />
    <origin xyz="1.0 0.0 0.0" rpy="0.0 0.0 0.0" />
  </joint>
</robot>
