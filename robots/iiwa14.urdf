<?xml version="1.0"?>
<!--
  KUKA LBR iiwa 14 R820, 7 revolute joints.
  Kinematics: the published iiwa 14 R820 dimensions: 0.36 m base to A2, 0.42 m A2 to A4, 0.40 m A4 to A6,
  0.126 m A6 to flange (total 1.306 m stretched), split at the joints as
    0.1575 (base-A1 frame), 0.2025, 0.2045, 0.2155, 0.1845, 0.2155, 0.081, flange 0.045 along z.
  All link frames are parallel to the base at q = 0 (zero = arm stretched straight up) and the joint axes are
  z, y, z, -y, z, y, z (the axis directions in the base frame at q = 0 of the common iiwa_stack description:
  a positive A2 or A6 angle tilts the distal links towards +x, a positive A4 angle towards -x).
  Limits +/-170, 120, 170, 120, 170, 120, 175 deg; max torque 320/320/176/176/110/40/40 N m
  and speed 85/85/100/75/130/135/135 deg/s (KUKA LBR iiwa brochure).
  Inertials: link masses, centres of mass and principal moments of inertia of the iiwa14 as published by the
  MIT "Explicit" robotics library (explicit-robotics.github.io, Kuka LBR iiwa14: COMs given in the base frame
  at q = 0 with principal axes aligned with the base, converted here to each link frame by subtracting the
  link origin). The page lists (0.02, 0.02, 0.06) for link 3, which violates the triangle inequality
  of a rigid body; 0.006 is used for its third moment (assumed typo).
  iiwa_link_0 (the fixed base) mass is an estimate (iiwa 14 total 29.5 kg minus links 1-7);
  it does not affect any joint quantity. Link frames differ from iiwa_stack / Drake (which rotate the frames).
-->
<robot name="iiwa14">
  <link name="iiwa_link_0">
    <inertial>
      <origin xyz="-0.02 0.0 0.07" rpy="0.0 0.0 0.0"/>
      <mass value="3.2"/>
      <inertia ixx="0.015" ixy="0.0" ixz="0.0" iyy="0.018" iyz="0.0" izz="0.015"/>
    </inertial>
  </link>
  <joint name="iiwa_joint_1" type="revolute">
    <parent link="iiwa_link_0"/>
    <child link="iiwa_link_1"/>
    <origin xyz="0.0 0.0 0.1575" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="320.0" velocity="1.4835298641951802"/>
  </joint>
  <link name="iiwa_link_1">
    <inertial>
      <origin xyz="0.0 -0.014 0.097" rpy="0.0 0.0 0.0"/>
      <mass value="6.404"/>
      <inertia ixx="0.069" ixy="0.0" ixz="0.0" iyy="0.071" iyz="0.0" izz="0.02"/>
    </inertial>
  </link>
  <joint name="iiwa_joint_2" type="revolute">
    <parent link="iiwa_link_1"/>
    <child link="iiwa_link_2"/>
    <origin xyz="0.0 0.0 0.2025" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="320.0" velocity="1.4835298641951802"/>
  </joint>
  <link name="iiwa_link_2">
    <inertial>
      <origin xyz="0.0 0.003 0.064" rpy="0.0 0.0 0.0"/>
      <mass value="7.89"/>
      <inertia ixx="0.08" ixy="0.0" ixz="0.0" iyy="0.08" iyz="0.0" izz="0.01"/>
    </inertial>
  </link>
  <joint name="iiwa_joint_3" type="revolute">
    <parent link="iiwa_link_2"/>
    <child link="iiwa_link_3"/>
    <origin xyz="0.0 0.0 0.2045" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="176.0" velocity="1.7453292519943295"/>
  </joint>
  <link name="iiwa_link_3">
    <inertial>
      <origin xyz="0.0 0.019 0.126" rpy="0.0 0.0 0.0"/>
      <mass value="2.54"/>
      <inertia ixx="0.02" ixy="0.0" ixz="0.0" iyy="0.02" iyz="0.0" izz="0.006"/>
    </inertial>
  </link>
  <joint name="iiwa_joint_4" type="revolute">
    <parent link="iiwa_link_3"/>
    <child link="iiwa_link_4"/>
    <origin xyz="0.0 0.0 0.2155" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 -1.0 0.0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="176.0" velocity="1.3089969389957472"/>
  </joint>
  <link name="iiwa_link_4">
    <inertial>
      <origin xyz="0.0 -0.009 0.086" rpy="0.0 0.0 0.0"/>
      <mass value="4.82"/>
      <inertia ixx="0.04" ixy="0.0" ixz="0.0" iyy="0.03" iyz="0.0" izz="0.01"/>
    </inertial>
  </link>
  <joint name="iiwa_joint_5" type="revolute">
    <parent link="iiwa_link_4"/>
    <child link="iiwa_link_5"/>
    <origin xyz="0.0 0.0 0.1845" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="110.0" velocity="2.2689280275926285"/>
  </joint>
  <link name="iiwa_link_5">
    <inertial>
      <origin xyz="0.0 -0.013 0.094" rpy="0.0 0.0 0.0"/>
      <mass value="1.76"/>
      <inertia ixx="0.01" ixy="0.0" ixz="0.0" iyy="0.01" iyz="0.0" izz="0.01"/>
    </inertial>
  </link>
  <joint name="iiwa_joint_6" type="revolute">
    <parent link="iiwa_link_5"/>
    <child link="iiwa_link_6"/>
    <origin xyz="0.0 0.0 0.2155" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="40.0" velocity="2.356194490192345"/>
  </joint>
  <link name="iiwa_link_6">
    <inertial>
      <origin xyz="0.0 -0.002 0.016" rpy="0.0 0.0 0.0"/>
      <mass value="2.5"/>
      <inertia ixx="0.007" ixy="0.0" ixz="0.0" iyy="0.006" iyz="0.0" izz="0.005"/>
    </inertial>
  </link>
  <joint name="iiwa_joint_7" type="revolute">
    <parent link="iiwa_link_6"/>
    <child link="iiwa_link_7"/>
    <origin xyz="0.0 0.0 0.081" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-3.0543261909900767" upper="3.0543261909900767" effort="40.0" velocity="2.356194490192345"/>
  </joint>
  <link name="iiwa_link_7">
    <inertial>
      <origin xyz="0.0 0.0 0.0096" rpy="0.0 0.0 0.0"/>
      <mass value="0.42"/>
      <inertia ixx="0.0003" ixy="0.0" ixz="0.0" iyy="0.0003" iyz="0.0" izz="0.0005"/>
    </inertial>
  </link>
  <joint name="iiwa_joint_ee" type="fixed">
    <parent link="iiwa_link_7"/>
    <child link="iiwa_link_ee"/>
    <origin xyz="0.0 0.0 0.045" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="iiwa_link_ee"/>
</robot>
