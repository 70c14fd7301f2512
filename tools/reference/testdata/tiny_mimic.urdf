<?xml version="1.0"?>
<!-- Small test robot for tools/reference/selfcheck.py.
     Joint names are chosen so that alphabetical order (what urdfdom/pinocchio use for siblings)
     differs from document order (what kinserve uses): a tree with a branch, a continuous joint,
     a prismatic joint, fixed joints, an unaligned axis and two mimic joints (one revolute with
     multiplier/offset and a link chain below it, one prismatic with multiplier -1). -->
<robot name="tiny_mimic">
  <link name="base_link">
    <inertial><origin xyz="0 0 0.05"/><mass value="2.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <link name="upper_arm">
    <inertial><origin xyz="0.1 0.02 0.15" rpy="0.1 0.2 0.3"/><mass value="1.5"/>
      <inertia ixx="0.02" ixy="0.001" ixz="0" iyy="0.03" iyz="0.002" izz="0.01"/></inertial>
  </link>
  <link name="forearm">
    <inertial><origin xyz="0.2 0 0.01"/><mass value="1.0"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <link name="wrist">
    <inertial><origin xyz="0 0.03 0.02"/><mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>
  <link name="coupled">
    <inertial><origin xyz="0.05 0 -0.02"/><mass value="0.3"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0005"/></inertial>
  </link>
  <link name="coupled_tip">
    <inertial><origin xyz="0.03 0.01 0"/><mass value="0.2"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/></inertial>
  </link>
  <link name="finger_left">
    <inertial><origin xyz="0 0.01 0.02"/><mass value="0.05"/>
      <inertia ixx="0.00001" ixy="0" ixz="0" iyy="0.00001" iyz="0" izz="0.00001"/></inertial>
  </link>
  <link name="finger_right">
    <inertial><origin xyz="0 -0.01 0.02"/><mass value="0.05"/>
      <inertia ixx="0.00001" ixy="0" ixz="0" iyy="0.00001" iyz="0" izz="0.00001"/></inertial>
  </link>
  <link name="tool"/>
  <link name="side_link">
    <inertial><origin xyz="0 0.1 0"/><mass value="0.8"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/></inertial>
  </link>
  <link name="side_slider">
    <inertial><origin xyz="0.02 0 0"/><mass value="0.4"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>

  <joint name="z_shoulder" type="revolute">
    <parent link="base_link"/><child link="upper_arm"/>
    <origin xyz="0 0 0.1" rpy="0 0 0.3"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="10" velocity="1"/>
  </joint>
  <joint name="y_elbow" type="continuous">
    <parent link="upper_arm"/><child link="forearm"/>
    <origin xyz="0.05 0 0.3" rpy="0.2 0 0"/><axis xyz="0 1 0"/>
  </joint>
  <joint name="x_wrist" type="revolute">
    <parent link="forearm"/><child link="wrist"/>
    <origin xyz="0.4 0 0" rpy="0 0.1 0"/><axis xyz="0.6 0 0.8"/>
    <limit lower="-1.5" upper="1.5" effort="10" velocity="1"/>
  </joint>
  <joint name="c_coupled" type="revolute">
    <parent link="wrist"/><child link="coupled"/>
    <origin xyz="0.05 0.02 0" rpy="0 0 0.5"/><axis xyz="1 0 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/>
    <mimic joint="x_wrist" multiplier="0.5" offset="0.1"/>
  </joint>
  <joint name="a_coupled_tip" type="revolute">
    <parent link="coupled"/><child link="coupled_tip"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/>
  </joint>
  <joint name="w_finger" type="prismatic">
    <parent link="wrist"/><child link="finger_left"/>
    <origin xyz="0 0.02 0.05"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="10" velocity="1"/>
  </joint>
  <joint name="b_finger_mimic" type="prismatic">
    <parent link="wrist"/><child link="finger_right"/>
    <origin xyz="0 -0.02 0.05"/><axis xyz="0 1 0"/>
    <limit lower="-0.04" upper="0" effort="10" velocity="1"/>
    <mimic joint="w_finger" multiplier="-1"/>
  </joint>
  <joint name="tool_fixed" type="fixed">
    <parent link="wrist"/><child link="tool"/>
    <origin xyz="0 0 0.1" rpy="0.1 0.2 0.3"/>
  </joint>
  <joint name="b_side" type="revolute">
    <parent link="base_link"/><child link="side_link"/>
    <origin xyz="0.1 0 0.02" rpy="0 0 0"/><axis xyz="0 0 -1"/>
    <limit lower="-10" upper="10" effort="10" velocity="1"/>
  </joint>
  <joint name="a_side_slide" type="prismatic">
    <parent link="side_link"/><child link="side_slider"/>
    <origin xyz="0 0.2 0" rpy="0 0.4 0"/><axis xyz="1 0 0"/>
    <limit lower="-5" upper="5" effort="10" velocity="1"/>
  </joint>
</robot>
