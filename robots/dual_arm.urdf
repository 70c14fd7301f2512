<?xml version="1.0"?>
<!--
  Test tree robot: a torso on a fixed pedestal with a continuous head pan joint and two 7-DOF arms, each with a
  two-finger parallel gripper. Dimensions, joint ranges and link masses are modelled on Rethink Robotics' Baxter
  (arm mounts 0.22 m either side of the torso, yawed +/-45 deg; shoulder 0.27 m above the mount; upper arm
  0.364 m, forearm 0.374 m, wrist to hand 0.116 m; link masses 5.7/3.2/4.3/2.1/2.2/1.6/0.35 kg), but the
  link frames are this file's own: at q = 0 each arm points straight out along its mount's x axis and every arm
  link frame is parallel to the mount frame; axes s0 z, s1 y, e0 x, e1 y, w0 x, w1 y, w2 x.
  Grippers: fingers slide along the hand's y axis. Left: left_finger_r mimics left_finger_l_joint with
  multiplier -1 (same +y axis, so it moves the other way), offset 0. Right: right_finger_r has axis -y and
  mimics right_finger_l_joint with multiplier 1 and offset 0.005 m.
  q order (depth-first, document order): head_pan, left s0..w2, left_finger_l_joint, right s0..w2,
  right_finger_l_joint = 17 actuated joints (2 mimic joints are not in q).
  Tips: head_camera, left_tcp, left_finger_l, left_finger_r, right_tcp, right_finger_l, right_finger_r.
-->
<robot name="dual_arm">
  <link name="base">
    <inertial>
      <origin xyz="0.0 0.0 0.4" rpy="0.0 0.0 0.0"/>
      <mass value="20.0"/>
      <inertia ixx="1.48333" ixy="0.0" ixz="0.0" iyy="1.48333" iyz="0.0" izz="0.833333"/>
    </inertial>
  </link>
  <joint name="pedestal_fixed" type="fixed">
    <parent link="base"/>
    <child link="torso"/>
    <origin xyz="0.0 0.0 0.9" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="torso">
    <inertial>
      <origin xyz="0.0 0.0 0.3" rpy="0.0 0.0 0.0"/>
      <mass value="35.3"/>
      <inertia ixx="1.91208" ixy="0.0" ixz="0.0" iyy="1.70617" iyz="0.0" izz="0.735417"/>
    </inertial>
  </link>
  <joint name="head_pan" type="continuous">
    <parent link="torso"/>
    <child link="head"/>
    <origin xyz="0.06 0.0 0.686" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="8.0" velocity="1.5"/>
  </joint>
  <link name="head">
    <inertial>
      <origin xyz="0.05 0.0 0.03" rpy="0.0 0.0 0.0"/>
      <mass value="1.5"/>
      <inertia ixx="0.01625" ixy="0.0" ixz="0.0" iyy="0.0053125" iyz="0.0" izz="0.0115625"/>
    </inertial>
  </link>
  <joint name="head_camera_joint" type="fixed">
    <parent link="head"/>
    <child link="head_camera"/>
    <origin xyz="0.12 0.0 0.08" rpy="0.0 0.35 0.0"/>
  </joint>
  <link name="head_camera"/>
  <!-- left arm -->
  <joint name="left_torso_arm_mount" type="fixed">
    <parent link="torso"/>
    <child link="left_arm_mount"/>
    <origin xyz="0.024645 0.219645 0.118588" rpy="0.0 0.0 0.7853981633974483"/>
  </joint>
  <link name="left_arm_mount"/>
  <joint name="left_s0" type="revolute">
    <parent link="left_arm_mount"/>
    <child link="left_upper_shoulder"/>
    <origin xyz="0.055695 0.0 0.011038" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-1.70168" upper="1.70168" effort="50.0" velocity="1.5"/>
  </joint>
  <link name="left_upper_shoulder">
    <inertial>
      <origin xyz="0.035 0.0 0.15" rpy="0.0 0.0 0.0"/>
      <mass value="5.70044"/>
      <inertia ixx="0.0495938" ixy="0.0" ixz="0.0" iyy="0.0495938" iyz="0.0" izz="0.0136811"/>
    </inertial>
  </link>
  <joint name="left_s1" type="revolute">
    <parent link="left_upper_shoulder"/>
    <child link="left_lower_shoulder"/>
    <origin xyz="0.069 0.0 0.27035" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-2.147" upper="1.047" effort="50.0" velocity="1.5"/>
  </joint>
  <link name="left_lower_shoulder">
    <inertial>
      <origin xyz="0.05 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="3.22698"/>
      <inertia ixx="0.00774475" ixy="0.0" ixz="0.0" iyy="0.00774475" iyz="0.0" izz="0.00774475"/>
    </inertial>
  </link>
  <joint name="left_e0" type="revolute">
    <parent link="left_lower_shoulder"/>
    <child link="left_upper_elbow"/>
    <origin xyz="0.102 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit lower="-3.0541" upper="3.0541" effort="50.0" velocity="1.5"/>
  </joint>
  <link name="left_upper_elbow">
    <inertial>
      <origin xyz="0.14 0.0 -0.02" rpy="0.0 0.0 0.0"/>
      <mass value="4.31272"/>
      <inertia ixx="0.00718787" ixy="0.0" ixz="0.0" iyy="0.0359393" iyz="0.0" izz="0.0359393"/>
    </inertial>
  </link>
  <joint name="left_e1" type="revolute">
    <parent link="left_upper_elbow"/>
    <child link="left_lower_elbow"/>
    <origin xyz="0.26242 0.0 -0.069" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-0.05" upper="2.618" effort="50.0" velocity="1.5"/>
  </joint>
  <link name="left_lower_elbow">
    <inertial>
      <origin xyz="0.05 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="2.07206"/>
      <inertia ixx="0.00345343" ixy="0.0" ixz="0.0" iyy="0.00345343" iyz="0.0" izz="0.00345343"/>
    </inertial>
  </link>
  <joint name="left_w0" type="revolute">
    <parent link="left_lower_elbow"/>
    <child link="left_upper_forearm"/>
    <origin xyz="0.10359 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit lower="-3.059" upper="3.059" effort="15.0" velocity="4.0"/>
  </joint>
  <link name="left_upper_forearm">
    <inertial>
      <origin xyz="0.15 0.0 -0.005" rpy="0.0 0.0 0.0"/>
      <mass value="2.24665"/>
      <inertia ixx="0.00303298" ixy="0.0" ixz="0.0" iyy="0.0183664" iyz="0.0" izz="0.0183664"/>
    </inertial>
  </link>
  <joint name="left_w1" type="revolute">
    <parent link="left_upper_forearm"/>
    <child link="left_lower_forearm"/>
    <origin xyz="0.2707 0.0 -0.01" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-1.5707" upper="2.094" effort="15.0" velocity="4.0"/>
  </joint>
  <link name="left_lower_forearm">
    <inertial>
      <origin xyz="0.06 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="1.60979"/>
      <inertia ixx="0.00217322" ixy="0.0" ixz="0.0" iyy="0.00217322" iyz="0.0" izz="0.00217322"/>
    </inertial>
  </link>
  <joint name="left_w2" type="revolute">
    <parent link="left_lower_forearm"/>
    <child link="left_wrist"/>
    <origin xyz="0.115975 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit lower="-3.059" upper="3.059" effort="15.0" velocity="4.0"/>
  </joint>
  <link name="left_wrist">
    <inertial>
      <origin xyz="0.01 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.35093"/>
      <inertia ixx="0.000374325" ixy="0.0" ixz="0.0" iyy="0.000233953" iyz="0.0" izz="0.000233953"/>
    </inertial>
  </link>
  <joint name="left_hand_joint" type="fixed">
    <parent link="left_wrist"/>
    <child link="left_hand"/>
    <origin xyz="0.11355 0.0 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="left_hand">
    <inertial>
      <origin xyz="0.01 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.19125"/>
      <inertia ixx="0.000153" ixy="0.0" ixz="0.0" iyy="9.08437e-05" iyz="0.0" izz="9.08437e-05"/>
    </inertial>
  </link>
  <joint name="left_gripper_base_joint" type="fixed">
    <parent link="left_hand"/>
    <child link="left_gripper_base"/>
    <origin xyz="0.025 0.0 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="left_gripper_base">
    <inertial>
      <origin xyz="0.02 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0003125" ixy="0.0" ixz="0.0" iyy="0.0001025" iyz="0.0" izz="0.00029"/>
    </inertial>
  </link>
  <joint name="left_tcp_joint" type="fixed">
    <parent link="left_gripper_base"/>
    <child link="left_tcp"/>
    <origin xyz="0.1 0.0 0.0" rpy="0.0 1.5707963267948966 0.0"/>
  </joint>
  <link name="left_tcp"/>
  <joint name="left_finger_l_joint" type="prismatic">
    <parent link="left_gripper_base"/>
    <child link="left_finger_l"/>
    <origin xyz="0.05 0.01 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="0.0" upper="0.04" effort="20.0" velocity="0.1"/>
  </joint>
  <link name="left_finger_l">
    <inertial>
      <origin xyz="0.025 0.005 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.02"/>
      <inertia ixx="8.33333e-07" ixy="0.0" ixz="0.0" iyy="4.83333e-06" iyz="0.0" izz="4.33333e-06"/>
    </inertial>
  </link>
  <joint name="left_finger_r_joint" type="prismatic">
    <parent link="left_gripper_base"/>
    <child link="left_finger_r"/>
    <origin xyz="0.05 -0.01 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-0.04" upper="0.0" effort="20.0" velocity="0.1"/>
    <mimic joint="left_finger_l_joint" multiplier="-1.0" offset="0.0"/>
  </joint>
  <link name="left_finger_r">
    <inertial>
      <origin xyz="0.025 -0.005 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.02"/>
      <inertia ixx="8.33333e-07" ixy="0.0" ixz="0.0" iyy="4.83333e-06" iyz="0.0" izz="4.33333e-06"/>
    </inertial>
  </link>
  <!-- right arm -->
  <joint name="right_torso_arm_mount" type="fixed">
    <parent link="torso"/>
    <child link="right_arm_mount"/>
    <origin xyz="0.024645 -0.219645 0.118588" rpy="0.0 0.0 -0.7853981633974483"/>
  </joint>
  <link name="right_arm_mount"/>
  <joint name="right_s0" type="revolute">
    <parent link="right_arm_mount"/>
    <child link="right_upper_shoulder"/>
    <origin xyz="0.055695 0.0 0.011038" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-1.70168" upper="1.70168" effort="50.0" velocity="1.5"/>
  </joint>
  <link name="right_upper_shoulder">
    <inertial>
      <origin xyz="0.035 0.0 0.15" rpy="0.0 0.0 0.0"/>
      <mass value="5.70044"/>
      <inertia ixx="0.0495938" ixy="0.0" ixz="0.0" iyy="0.0495938" iyz="0.0" izz="0.0136811"/>
    </inertial>
  </link>
  <joint name="right_s1" type="revolute">
    <parent link="right_upper_shoulder"/>
    <child link="right_lower_shoulder"/>
    <origin xyz="0.069 0.0 0.27035" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-2.147" upper="1.047" effort="50.0" velocity="1.5"/>
  </joint>
  <link name="right_lower_shoulder">
    <inertial>
      <origin xyz="0.05 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="3.22698"/>
      <inertia ixx="0.00774475" ixy="0.0" ixz="0.0" iyy="0.00774475" iyz="0.0" izz="0.00774475"/>
    </inertial>
  </link>
  <joint name="right_e0" type="revolute">
    <parent link="right_lower_shoulder"/>
    <child link="right_upper_elbow"/>
    <origin xyz="0.102 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit lower="-3.0541" upper="3.0541" effort="50.0" velocity="1.5"/>
  </joint>
  <link name="right_upper_elbow">
    <inertial>
      <origin xyz="0.14 0.0 -0.02" rpy="0.0 0.0 0.0"/>
      <mass value="4.31272"/>
      <inertia ixx="0.00718787" ixy="0.0" ixz="0.0" iyy="0.0359393" iyz="0.0" izz="0.0359393"/>
    </inertial>
  </link>
  <joint name="right_e1" type="revolute">
    <parent link="right_upper_elbow"/>
    <child link="right_lower_elbow"/>
    <origin xyz="0.26242 0.0 -0.069" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-0.05" upper="2.618" effort="50.0" velocity="1.5"/>
  </joint>
  <link name="right_lower_elbow">
    <inertial>
      <origin xyz="0.05 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="2.07206"/>
      <inertia ixx="0.00345343" ixy="0.0" ixz="0.0" iyy="0.00345343" iyz="0.0" izz="0.00345343"/>
    </inertial>
  </link>
  <joint name="right_w0" type="revolute">
    <parent link="right_lower_elbow"/>
    <child link="right_upper_forearm"/>
    <origin xyz="0.10359 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit lower="-3.059" upper="3.059" effort="15.0" velocity="4.0"/>
  </joint>
  <link name="right_upper_forearm">
    <inertial>
      <origin xyz="0.15 0.0 -0.005" rpy="0.0 0.0 0.0"/>
      <mass value="2.24665"/>
      <inertia ixx="0.00303298" ixy="0.0" ixz="0.0" iyy="0.0183664" iyz="0.0" izz="0.0183664"/>
    </inertial>
  </link>
  <joint name="right_w1" type="revolute">
    <parent link="right_upper_forearm"/>
    <child link="right_lower_forearm"/>
    <origin xyz="0.2707 0.0 -0.01" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="-1.5707" upper="2.094" effort="15.0" velocity="4.0"/>
  </joint>
  <link name="right_lower_forearm">
    <inertial>
      <origin xyz="0.06 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="1.60979"/>
      <inertia ixx="0.00217322" ixy="0.0" ixz="0.0" iyy="0.00217322" iyz="0.0" izz="0.00217322"/>
    </inertial>
  </link>
  <joint name="right_w2" type="revolute">
    <parent link="right_lower_forearm"/>
    <child link="right_wrist"/>
    <origin xyz="0.115975 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit lower="-3.059" upper="3.059" effort="15.0" velocity="4.0"/>
  </joint>
  <link name="right_wrist">
    <inertial>
      <origin xyz="0.01 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.35093"/>
      <inertia ixx="0.000374325" ixy="0.0" ixz="0.0" iyy="0.000233953" iyz="0.0" izz="0.000233953"/>
    </inertial>
  </link>
  <joint name="right_hand_joint" type="fixed">
    <parent link="right_wrist"/>
    <child link="right_hand"/>
    <origin xyz="0.11355 0.0 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="right_hand">
    <inertial>
      <origin xyz="0.01 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.19125"/>
      <inertia ixx="0.000153" ixy="0.0" ixz="0.0" iyy="9.08437e-05" iyz="0.0" izz="9.08437e-05"/>
    </inertial>
  </link>
  <joint name="right_gripper_base_joint" type="fixed">
    <parent link="right_hand"/>
    <child link="right_gripper_base"/>
    <origin xyz="0.025 0.0 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="right_gripper_base">
    <inertial>
      <origin xyz="0.02 0.0 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0003125" ixy="0.0" ixz="0.0" iyy="0.0001025" iyz="0.0" izz="0.00029"/>
    </inertial>
  </link>
  <joint name="right_tcp_joint" type="fixed">
    <parent link="right_gripper_base"/>
    <child link="right_tcp"/>
    <origin xyz="0.1 0.0 0.0" rpy="0.0 1.5707963267948966 0.0"/>
  </joint>
  <link name="right_tcp"/>
  <joint name="right_finger_l_joint" type="prismatic">
    <parent link="right_gripper_base"/>
    <child link="right_finger_l"/>
    <origin xyz="0.05 0.01 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit lower="0.0" upper="0.04" effort="20.0" velocity="0.1"/>
  </joint>
  <link name="right_finger_l">
    <inertial>
      <origin xyz="0.025 0.005 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.02"/>
      <inertia ixx="8.33333e-07" ixy="0.0" ixz="0.0" iyy="4.83333e-06" iyz="0.0" izz="4.33333e-06"/>
    </inertial>
  </link>
  <joint name="right_finger_r_joint" type="prismatic">
    <parent link="right_gripper_base"/>
    <child link="right_finger_r"/>
    <origin xyz="0.05 -0.01 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 -1.0 0.0"/>
    <limit lower="0.005" upper="0.045" effort="20.0" velocity="0.1"/>
    <mimic joint="right_finger_l_joint" multiplier="1.0" offset="0.005"/>
  </joint>
  <link name="right_finger_r">
    <inertial>
      <origin xyz="0.025 -0.005 0.0" rpy="0.0 0.0 0.0"/>
      <mass value="0.02"/>
      <inertia ixx="8.33333e-07" ixy="0.0" ixz="0.0" iyy="4.83333e-06" iyz="0.0" izz="4.33333e-06"/>
    </inertial>
  </link>
</robot>
