# Robots added to the bundled ones of the image: every key *.urdf or *.dh.json becomes
# a robot named after the file (`x.urdf` -> `x`, `x.dh.json` -> `x`), loaded by every
# pod at start-up from /etc/kinserve/robots (KINSERVE_EXTRA_ROBOTS_DIRS). A robot whose
# name is bundled already must have the same content, or the pods fail to start
# (CrashLoopBackOff with the file named in the log).
#
# The pods read the directory once: after changing this ConfigMap, roll them
# (`kubectl rollout restart deployment/kinserve`); kustomize's configMapGenerator does
# that by itself through a hashed name.
apiVersion: v1
kind: ConfigMap
metadata:
  name: kinserve-extra-robots
  labels:
    app.kubernetes.io/name: kinserve
    app.kubernetes.io/component: server
data:
  # A pan-tilt camera head: pan about z, then tilt about y, camera 0.1 m ahead.
  pan_tilt.urdf: |
    <?xml version="1.0"?>
    <robot name="pan_tilt">
      <link name="base_link"/>
      <joint name="pan" type="revolute">
        <parent link="base_link"/>
        <child link="pan_link"/>
        <origin xyz="0 0 0.05" rpy="0 0 0"/>
        <axis xyz="0 0 1"/>
        <limit lower="-2.9" upper="2.9" effort="5" velocity="3"/>
      </joint>
      <link name="pan_link">
        <inertial>
          <origin xyz="0 0 0.02" rpy="0 0 0"/>
          <mass value="0.3"/>
          <inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/>
        </inertial>
      </link>
      <joint name="tilt" type="revolute">
        <parent link="pan_link"/>
        <child link="tilt_link"/>
        <origin xyz="0 0 0.04" rpy="0 0 0"/>
        <axis xyz="0 1 0"/>
        <limit lower="-1.2" upper="1.2" effort="5" velocity="3"/>
      </joint>
      <link name="tilt_link">
        <inertial>
          <origin xyz="0.03 0 0" rpy="0 0 0"/>
          <mass value="0.2"/>
          <inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/>
        </inertial>
      </link>
      <joint name="camera_joint" type="fixed">
        <parent link="tilt_link"/>
        <child link="camera"/>
        <origin xyz="0.1 0 0" rpy="0 0 0"/>
      </joint>
      <link name="camera"/>
    </robot>
  # A DH table works the same way (the bundled planar 2R arm under another name).
  planar_2r_site.dh.json: |
    {"name": "planar_2r_site", "convention": "standard",
     "joints": [
       {"name": "joint1", "type": "revolute", "a": 1.0, "alpha": 0.0, "d": 0.0, "offset": 0.0,
        "lower": -3.141592653589793, "upper": 3.141592653589793, "link": "link1"},
       {"name": "joint2", "type": "revolute", "a": 0.8, "alpha": 0.0, "d": 0.0, "offset": 0.0,
        "lower": -3.141592653589793, "upper": 3.141592653589793, "link": "link2"}]}
