<?xml version="1.0"?>
<!--
  2R planar arm of the course lecture notes: a1 = 1.0 m, a2 = 0.8 m, both joints revolute about z,
  the arm moves in the x-y plane of base_link. Point masses m1 = 2.0 kg at the middle of link 1 and
  m2 = 1.5 kg at the middle of link 2 (inertia 1e-4 kg m^2 on the diagonal, i.e. nearly point masses).
  Frames: link1 rotates with joint 1 (origin on joint 1), link2 with joint 2 (origin at the elbow),
  tip = end of link 2 (the only tip, so requests may omit the frame). Same robot as planar_2r.dh.json
  (shared frames: base_link, tip).
-->
<robot name="planar_2r">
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
  <joint name="tip_joint" type="fixed">
    <parent link="link2"/>
    <child link="tip"/>
    <origin xyz="0.8 0.0 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="tip"/>
</robot>
