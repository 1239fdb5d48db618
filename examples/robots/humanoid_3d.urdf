<?xml version="1.0"?>
<!--
  Spatial biped with six joints per leg for elastic-mpc (wrench_dim 6, floating base).

  ASSUMPTIONS: a generic humanoid lower body with a lumped upper body; every mass, length and
  inertia is an assumed, plausible value:
  - pelvis (base link) 8 kg; torso with arms and head 22 kg, fixed to the pelvis (lumped
    into the base body by the model), CoM 0.35 m above the pelvis origin;
  - hip yaw link 1.0 kg, hip roll link 1.2 kg, thigh 5 kg (0.4 m), shank 3 kg (0.4 m), ankle
    pitch link 0.4 kg, foot 1.2 kg: total 53.6 kg;
  - hip yaw axis 0.1 m to the side of and 0.05 m below the pelvis origin, hip roll and pitch
    axes intersect 0.05 m below it; ankle pitch and roll axes intersect 0.06 m above the sole;
  - foot box 0.2 x 0.1 x 0.05 m: sole half-width 0.05 m, heel 0.05 m behind and toe 0.15 m
    in front of the sole frame origin. Sole frames: x forward, z along the contact normal.
  Joint axes: hip yaw z, hip roll x, hip pitch y, knee y, ankle pitch y, ankle roll x.
  Effort limits 200 Nm as for the C-Runner actuators; velocity limits are assumed.
-->
<robot name="humanoid_3d">
  <link name="pelvis">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="8.0"/>
      <inertia ixx="0.075" ixy="0" ixz="0" iyy="0.0416667" iyz="0" izz="0.0866667"/>
    </inertial>
  </link>
  <joint name="torso_joint" type="fixed">
    <parent link="pelvis"/>
    <child link="torso"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
  </joint>
  <link name="torso">
    <inertial>
      <origin xyz="0 0 0.25" rpy="0 0 0"/>
      <mass value="22.0"/>
      <inertia ixx="0.751667" ixy="0" ixz="0" iyy="0.572917" iyz="0" izz="0.407917"/>
    </inertial>
  </link>
  <joint name="left_hip_yaw" type="revolute">
    <parent link="pelvis"/>
    <child link="left_hip_yaw_link"/>
    <origin xyz="0 0.1 -0.05" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.8" upper="0.8" effort="200.0" velocity="8.0"/>
  </joint>
  <link name="left_hip_yaw_link">
    <inertial>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.000833333" ixy="0" ixz="0" iyy="0.000833333" iyz="0" izz="0.00106667"/>
    </inertial>
  </link>
  <joint name="left_hip_roll" type="revolute">
    <parent link="left_hip_yaw_link"/>
    <child link="left_hip_roll_link"/>
    <origin xyz="0 0 -0.05" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="200.0" velocity="8.0"/>
  </joint>
  <link name="left_hip_roll_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.00128" ixy="0" ixz="0" iyy="0.00164" iyz="0" izz="0.00164"/>
    </inertial>
  </link>
  <joint name="left_hip_pitch" type="revolute">
    <parent link="left_hip_roll_link"/>
    <child link="left_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="0.8" effort="200.0" velocity="8.0"/>
  </joint>
  <link name="left_thigh">
    <inertial>
      <origin xyz="0 0 -0.17" rpy="0 0 0"/>
      <mass value="5.0"/>
      <inertia ixx="0.0711667" ixy="0" ixz="0" iyy="0.0711667" iyz="0" izz="0.009"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.4"/></geometry>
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
      <mass value="3.0"/>
      <inertia ixx="0.0415188" ixy="0" ixz="0" iyy="0.0415188" iyz="0" izz="0.0030375"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.4"/></geometry>
    </visual>
  </link>
  <joint name="left_ankle_pitch" type="revolute">
    <parent link="left_shank"/>
    <child link="left_ankle_pitch_link"/>
    <origin xyz="0 0 -0.4" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.8" upper="0.8" effort="200.0" velocity="8.0"/>
  </joint>
  <link name="left_ankle_pitch_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.000166667" ixy="0" ixz="0" iyy="0.000166667" iyz="0" izz="0.000166667"/>
    </inertial>
  </link>
  <joint name="left_ankle_roll" type="revolute">
    <parent link="left_ankle_pitch_link"/>
    <child link="left_foot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.5" effort="200.0" velocity="8.0"/>
  </joint>
  <link name="left_foot">
    <inertial>
      <origin xyz="0.05 0 -0.035" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.00125" ixy="0" ixz="0" iyy="0.00425" iyz="0" izz="0.005"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0 -0.035" rpy="0 0 0"/>
      <geometry><box size="0.2 0.1 0.05"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.05 0 -0.035" rpy="0 0 0"/>
      <geometry><box size="0.2 0.1 0.05"/></geometry>
    </collision>
  </link>
  <joint name="left_sole_joint" type="fixed">
    <parent link="left_foot"/>
    <child link="left_sole"/>
    <origin xyz="0 0 -0.06" rpy="0 0 0"/>
  </joint>
  <link name="left_sole"/>
  <joint name="right_hip_yaw" type="revolute">
    <parent link="pelvis"/>
    <child link="right_hip_yaw_link"/>
    <origin xyz="0 -0.1 -0.05" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.8" upper="0.8" effort="200.0" velocity="8.0"/>
  </joint>
  <link name="right_hip_yaw_link">
    <inertial>
      <origin xyz="0 0 -0.03" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.000833333" ixy="0" ixz="0" iyy="0.000833333" iyz="0" izz="0.00106667"/>
    </inertial>
  </link>
  <joint name="right_hip_roll" type="revolute">
    <parent link="right_hip_yaw_link"/>
    <child link="right_hip_roll_link"/>
    <origin xyz="0 0 -0.05" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.6" upper="0.6" effort="200.0" velocity="8.0"/>
  </joint>
  <link name="right_hip_roll_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.00128" ixy="0" ixz="0" iyy="0.00164" iyz="0" izz="0.00164"/>
    </inertial>
  </link>
  <joint name="right_hip_pitch" type="revolute">
    <parent link="right_hip_roll_link"/>
    <child link="right_thigh"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="0.8" effort="200.0" velocity="8.0"/>
  </joint>
  <link name="right_thigh">
    <inertial>
      <origin xyz="0 0 -0.17" rpy="0 0 0"/>
      <mass value="5.0"/>
      <inertia ixx="0.0711667" ixy="0" ixz="0" iyy="0.0711667" iyz="0" izz="0.009"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.4"/></geometry>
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
      <mass value="3.0"/>
      <inertia ixx="0.0415188" ixy="0" ixz="0" iyy="0.0415188" iyz="0" izz="0.0030375"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.4"/></geometry>
    </visual>
  </link>
  <joint name="right_ankle_pitch" type="revolute">
    <parent link="right_shank"/>
    <child link="right_ankle_pitch_link"/>
    <origin xyz="0 0 -0.4" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.8" upper="0.8" effort="200.0" velocity="8.0"/>
  </joint>
  <link name="right_ankle_pitch_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.000166667" ixy="0" ixz="0" iyy="0.000166667" iyz="0" izz="0.000166667"/>
    </inertial>
  </link>
  <joint name="right_ankle_roll" type="revolute">
    <parent link="right_ankle_pitch_link"/>
    <child link="right_foot"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.5" effort="200.0" velocity="8.0"/>
  </joint>
  <link name="right_foot">
    <inertial>
      <origin xyz="0.05 0 -0.035" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.00125" ixy="0" ixz="0" iyy="0.00425" iyz="0" izz="0.005"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0 -0.035" rpy="0 0 0"/>
      <geometry><box size="0.2 0.1 0.05"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.05 0 -0.035" rpy="0 0 0"/>
      <geometry><box size="0.2 0.1 0.05"/></geometry>
    </collision>
  </link>
  <joint name="right_sole_joint" type="fixed">
    <parent link="right_foot"/>
    <child link="right_sole"/>
    <origin xyz="0 0 -0.06" rpy="0 0 0"/>
  </joint>
  <link name="right_sole"/>
</robot>
