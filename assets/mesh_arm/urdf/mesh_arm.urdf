<?xml version="1.0"?>
<!-- rprkin's mesh arm: a four-joint arm drawn with STL, OBJ and URDF primitives,
     to show and test mesh loading. Meshes are made by ../make_meshes.py.
     Licence: CC0-1.0 (public domain), see ../LICENSE. -->
<robot name="mesh_arm">
  <material name="steel"><color rgba="0.62 0.64 0.68 1"/></material>
  <material name="orange"><color rgba="0.95 0.55 0.15 1"/></material>

  <link name="base_link">
    <visual>
      <origin xyz="0 0 0.03"/>
      <geometry><cylinder radius="0.14" length="0.06"/></geometry>
      <material name="steel"/>
    </visual>
  </link>
  <link name="shoulder">
    <visual>
      <geometry><mesh filename="package://mesh_arm/meshes/shoulder.stl"/></geometry>
      <material name="orange"/>
    </visual>
  </link>
  <link name="upper_arm">
    <visual>
      <geometry><mesh filename="package://mesh_arm/meshes/upper_arm.obj"/></geometry>
      <material name="upper"><color rgba="0.20 0.45 0.80 1"/></material>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.07" length="0.14"/></geometry>
      <material name="steel"/>
    </visual>
  </link>
  <link name="forearm">
    <visual>
      <geometry><mesh filename="package://mesh_arm/meshes/forearm.stl" scale="1 1 1"/></geometry>
      <material name="fore"><color rgba="0.25 0.70 0.35 1"/></material>
    </visual>
    <visual>
      <geometry><sphere radius="0.06"/></geometry>
      <material name="steel"/>
    </visual>
  </link>
  <!-- No visual: drawn as a bar to the tool frame. -->
  <link name="wrist"/>
  <link name="tool">
    <visual>
      <origin xyz="0.02 0 0"/>
      <geometry><box size="0.04 0.10 0.03"/></geometry>
      <material name="orange"/>
    </visual>
  </link>

  <joint name="base_yaw" type="revolute">
    <parent link="base_link"/><child link="shoulder"/>
    <origin xyz="0 0 0.06"/><axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="10" velocity="2"/>
  </joint>
  <joint name="shoulder_pitch" type="revolute">
    <parent link="shoulder"/><child link="upper_arm"/>
    <origin xyz="0 0 0.30" rpy="0 -1.5707963267948966 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1.2" upper="1.6" effort="10" velocity="2"/>
  </joint>
  <joint name="elbow_pitch" type="revolute">
    <parent link="upper_arm"/><child link="forearm"/>
    <origin xyz="0.50 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-2.4" upper="2.4" effort="10" velocity="2"/>
  </joint>
  <joint name="wrist_pitch" type="revolute">
    <parent link="forearm"/><child link="wrist"/>
    <origin xyz="0.40 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-1.8" upper="1.8" effort="10" velocity="2"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="wrist"/><child link="tool"/>
    <origin xyz="0.12 0 0"/>
  </joint>
</robot>
