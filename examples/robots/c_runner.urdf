<?xml version="1.0"?>
<!--
  Planar C-Runner-like biped for elastic-mpc (link side of eq. 2).

  ASSUMPTIONS: the paper publishes only the actuator data (motor inertia 1.62 kg m^2 reflected,
  spring stiffness 480 Nm/rad, joint torque limit 200 Nm). Every mass, length and inertia
  below is an assumed, plausible value, not a measurement of the real robot:
  - pelvis/trunk (base link) 16 kg, CoM 0.2 m above the hip axis, box 0.3 x 0.3 x 0.5 m;
  - thigh 4 kg, 0.4 m (hip to knee), CoM 0.17 m below the hip, cylinder r = 0.05 m;
  - shank 2.5 kg, 0.4 m (knee to ankle), CoM 0.16 m below the knee, cylinder r = 0.04 m;
  - foot 1 kg, box 0.2 x 0.1 x 0.06 m; the sole frame is 0.06 m below the ankle axis, the
    support polygon reaches 0.05 m behind (heel) and 0.15 m in front (toe) of it,
    matching the spec's cop: {heel: 0.05, toe: 0.15};
  - total mass 31 kg; hips 0.1 m to each side of the sagittal plane.
  All joint axes are parallel to y, so the robot moves in the x-z plane (x forward, z up).
  Positive joint angles rotate about +y: hip flexion and ankle dorsiflexion are negative,
  knee flexion is positive. Joint velocity limits are assumed. Sole frames: x forward,
  z along the contact normal.
-->
<robot name="c_runner">
  <link name="pelvis">
    <inertial>
      <origin xyz="0 0 0.2" rpy="0 0 0"/>
      <mass value="16.0"/>
      <inertia ixx="0.453333" ixy="0" ixz="0" iyy="0.453333" iyz="0" izz="0.24"/>
    </inertial>
  </link>
  <joint name="left_hip" type="revolute">
    <parent link="pelvis"/>
    <child link="left_thigh"/>
    <origin xyz="0 0.1 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="0.8" effort="200.0" velocity="8.0"/>
  </joint>
  <link name="left_thigh">
    <inertial>
      <origin xyz="0 0 -0.17" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.0558333" ixy="0" ixz="0" iyy="0.0558333" iyz="0" izz="0.005"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.4"/></geometry>
    </visual>
  </link>
  <joint name="left_knee" type="revolute">
    <parent link="left_thigh"/>
    <child link="left_shank"/>
    <origin xyz="0 0 -0.4" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="2.5" effort="200.0" velocity="8.0"/>
  </joint>
  <link name="left_shank">
    <inertial>
      <origin xyz="0 0 -0.16" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.0343333" ixy="0" ixz="0" iyy="0.0343333" iyz="0" izz="0.002"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.4"/></geometry>
    </visual>
  </link>
  <joint name="left_ankle" type="revolute">
    <parent link="left_shank"/>
    <child link="left_foot"/>
    <origin xyz="0 0 -0.4" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.8" upper="0.8" effort="200.0" velocity="8.0"/>
  </joint>
  <link name="left_foot">
    <inertial>
      <origin xyz="0.05 0 -0.03" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.00113333" ixy="0" ixz="0" iyy="0.00363333" iyz="0" izz="0.00416667"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0 -0.030" rpy="0 0 0"/>
      <geometry><box size="0.2 0.1 0.06"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.05 0 -0.030" rpy="0 0 0"/>
      <geometry><box size="0.2 0.1 0.06"/></geometry>
    </collision>
  </link>
  <joint name="left_sole_joint" type="fixed">
    <parent link="left_foot"/>
    <child link="left_sole"/>
    <origin xyz="0 0 -0.06" rpy="0 0 0"/>
  </joint>
  <link name="left_sole"/>
  <joint name="right_hip" type="revolute">
    <parent link="pelvis"/>
    <child link="right_thigh"/>
    <origin xyz="0 -0.1 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="0.8" effort="200.0" velocity="8.0"/>
  </joint>
  <link name="right_thigh">
    <inertial>
      <origin xyz="0 0 -0.17" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.0558333" ixy="0" ixz="0" iyy="0.0558333" iyz="0" izz="0.005"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.4"/></geometry>
    </visual>
  </link>
  <joint name="right_knee" type="revolute">
    <parent link="right_thigh"/>
    <child link="right_shank"/>
    <origin xyz="0 0 -0.4" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="2.5" effort="200.0" velocity="8.0"/>
  </joint>
  <link name="right_shank">
    <inertial>
      <origin xyz="0 0 -0.16" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.0343333" ixy="0" ixz="0" iyy="0.0343333" iyz="0" izz="0.002"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <geometry><cylinder radius="0.04" length="0.4"/></geometry>
    </visual>
  </link>
  <joint name="right_ankle" type="revolute">
    <parent link="right_shank"/>
    <child link="right_foot"/>
    <origin xyz="0 0 -0.4" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.8" upper="0.8" effort="200.0" velocity="8.0"/>
  </joint>
  <link name="right_foot">
    <inertial>
      <origin xyz="0.05 0 -0.03" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.00113333" ixy="0" ixz="0" iyy="0.00363333" iyz="0" izz="0.00416667"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0 -0.030" rpy="0 0 0"/>
      <geometry><box size="0.2 0.1 0.06"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.05 0 -0.030" rpy="0 0 0"/>
      <geometry><box size="0.2 0.1 0.06"/></geometry>
    </collision>
  </link>
  <joint name="right_sole_joint" type="fixed">
    <parent link="right_foot"/>
    <child link="right_sole"/>
    <origin xyz="0 0 -0.06" rpy="0 0 0"/>
  </joint>
  <link name="right_sole"/>
</robot>
