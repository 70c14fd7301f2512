<?xml version="1.0"?>
<!--
  Universal Robots UR5e. Standard DH parameters, masses and centres of mass from Universal Robots'
  article "DH Parameters for calculations of kinematics and dynamics" (universal-robots.com):
    d = [0.1625, 0, 0, 0.1333, 0.0997, 0.0996], a = [0, -0.425, -0.3922, 0, 0, 0],
    alpha = [pi/2, 0, 0, pi/2, -pi/2, 0], masses [3.761, 8.058, 2.846, 1.37, 1.3, 0.365] kg.
  Frames: link<i> coincides EXACTLY with standard-DH frame i (base_link = DH frame 0, tool0 = DH frame 6).
  A URDF joint rotates its child about an axis through the child's origin, whereas DH frame i moves off
  joint i's axis by a_i, so each DH step is split in two:
    link<i-1>  => joint i (revolute, origin Trans_z(d_i), axis z)         => link<i>_proximal
    link<i>_proximal => link<i>_dh_joint (fixed, origin Trans_x(a_i) Rot_x(alpha_i)) => link<i> (= DH frame i)
  link<i>_proximal is frame i-1 moved d_i along z_{i-1} and rotated by q_i about it (massless helper frame).
  Inertials sit on link<i> with the published centres of mass (DH frame i) unchanged. UR publishes no
  inertia tensors for the UR5e (stated negligible); small cylinder-shaped tensors are used here.
  Limits: +/-360 deg, elbow +/-180 deg; effort 150/150/150/28/28/28 N m; velocity 180 deg/s.
  Link frames differ from Universal Robots' ROS description (ur_description), only the DH frames are kept.
-->
<robot name="ur5e">
  <link name="base_link"/>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link"/>
    <child link="link1_proximal"/>
    <origin xyz="0.0 0.0 0.1625" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150.0" velocity="3.141592653589793"/>
  </joint>
  <link name="link1_proximal"/>
  <joint name="link1_dh_joint" type="fixed">
    <parent link="link1_proximal"/>
    <child link="link1"/>
    <origin xyz="0.0 0.0 0.0" rpy="1.5707963267948966 0.0 0.0"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.0 -0.02561 0.00193" rpy="0.0 0.0 0.0"/>
      <mass value="3.761"/>
      <inertia ixx="0.0078981" ixy="0.0" ixz="0.0" iyy="0.0067698" iyz="0.0" izz="0.0078981"/>
    </inertial>
  </link>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="link1"/>
    <child link="link2_proximal"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150.0" velocity="3.141592653589793"/>
  </joint>
  <link name="link2_proximal"/>
  <joint name="link2_dh_joint" type="fixed">
    <parent link="link2_proximal"/>
    <child link="link2"/>
    <origin xyz="-0.425 0.0 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.2125 0.0 0.11336" rpy="0.0 0.0 0.0"/>
      <mass value="8.058"/>
      <inertia ixx="0.0145044" ixy="0.0" ixz="0.0" iyy="0.128542" iyz="0.0" izz="0.128542"/>
    </inertial>
  </link>
  <joint name="elbow_joint" type="revolute">
    <parent link="link2"/>
    <child link="link3_proximal"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="150.0" velocity="3.141592653589793"/>
  </joint>
  <link name="link3_proximal"/>
  <joint name="link3_dh_joint" type="fixed">
    <parent link="link3_proximal"/>
    <child link="link3"/>
    <origin xyz="-0.3922 0.0 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.15 0.0 0.0265" rpy="0.0 0.0 0.0"/>
      <mass value="2.846"/>
      <inertia ixx="0.00288157" ixy="0.0" ixz="0.0" iyy="0.0378848" iyz="0.0" izz="0.0378848"/>
    </inertial>
  </link>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="link3"/>
    <child link="link4_proximal"/>
    <origin xyz="0.0 0.0 0.1333" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28.0" velocity="3.141592653589793"/>
  </joint>
  <link name="link4_proximal"/>
  <joint name="link4_dh_joint" type="fixed">
    <parent link="link4_proximal"/>
    <child link="link4"/>
    <origin xyz="0.0 0.0 0.0" rpy="1.5707963267948966 0.0 0.0"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0.0 -0.0018 0.01634" rpy="0.0 0.0 0.0"/>
      <mass value="1.37"/>
      <inertia ixx="0.00168967" ixy="0.0" ixz="0.0" iyy="0.001096" iyz="0.0" izz="0.00168967"/>
    </inertial>
  </link>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="link4"/>
    <child link="link5_proximal"/>
    <origin xyz="0.0 0.0 0.0997" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28.0" velocity="3.141592653589793"/>
  </joint>
  <link name="link5_proximal"/>
  <joint name="link5_dh_joint" type="fixed">
    <parent link="link5_proximal"/>
    <child link="link5"/>
    <origin xyz="0.0 0.0 0.0" rpy="-1.5707963267948966 0.0 0.0"/>
  </joint>
  <link name="link5">
    <inertial>
      <origin xyz="0.0 0.0018 0.01634" rpy="0.0 0.0 0.0"/>
      <mass value="1.3"/>
      <inertia ixx="0.00160333" ixy="0.0" ixz="0.0" iyy="0.00104" iyz="0.0" izz="0.00160333"/>
    </inertial>
  </link>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="link5"/>
    <child link="link6_proximal"/>
    <origin xyz="0.0 0.0 0.0996" rpy="0.0 0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28.0" velocity="3.141592653589793"/>
  </joint>
  <link name="link6_proximal"/>
  <joint name="link6_dh_joint" type="fixed">
    <parent link="link6_proximal"/>
    <child link="link6"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="link6">
    <inertial>
      <origin xyz="0.0 0.0 -0.001159" rpy="0.0 0.0 0.0"/>
      <mass value="0.365"/>
      <inertia ixx="0.000173375" ixy="0.0" ixz="0.0" iyy="0.000173375" iyz="0.0" izz="0.000292"/>
    </inertial>
  </link>
  <joint name="tool0_joint" type="fixed">
    <parent link="link6"/>
    <child link="tool0"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 0.0 0.0"/>
  </joint>
  <link name="tool0"/>
</robot>
