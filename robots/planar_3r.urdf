<?xml version="1.0"?>
<!--
  3R planar arm: link lengths 1.0, 0.8, 0.5 m, all joints revolute about z, motion in the x-y plane.
  Masses at the link midpoints: 2.0, 1.5, 1.0 kg (inertia 1e-4 kg m^2 diagonal). Tip frame: tip.
-->
<robot name="planar_3r">
  <link name="base_link"/>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="100.0" velocity="2.0"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="2.0"/>
      <inertia ixx="0.0001" ixy="0.0" ixz="0.0" iyy="0.0001" iyz="0.0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="100.0" velocity="2.0"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.4 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0001" ixy="0.0" ixz="0.0" iyy="0.0001" iyz="0.0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.8 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="100.0" velocity="2.0"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.25 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="1.0"/>
      <inertia ixx="0.0001" ixy="0.0" ixz="0.0" iyy="0.0001" iyz="0.0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="link3"/>
    <child link="tip"/>
    <origin xyz="0.5 0.0 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="tip"/>
</robot>
