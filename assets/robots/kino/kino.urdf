<?xml version="1.0"?>
<!-- Morphi Kino (our model), written by scripts/robot_models.py; docs/robots/kino.md. -->
<!-- Arm velocity limits are nominal; planning uses min(0.2, URDF) (configs/robots/kino.json). -->
<robot name="kino">
  <link name="world">
  </link>
  <link name="base_x_link">
  </link>
  <link name="base_y_link">
  </link>
  <joint name="base_x" type="prismatic">
    <parent link="world"/><child link="base_x_link"/>
    <origin xyz="0 0 0" rpy="0 -0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-20" upper="20" effort="500" velocity="0.3"/>
  </joint>
  <joint name="base_y" type="prismatic">
    <parent link="base_x_link"/><child link="base_y_link"/>
    <origin xyz="0 0 0" rpy="0 -0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-20" upper="20" effort="500" velocity="0.3"/>
  </joint>
  <link name="base_link">
    <collision><origin xyz="0 0 0.18"/><geometry><box size="0.52 0.46 0.26"/></geometry></collision>
  </link>
  <joint name="base_yaw" type="continuous">
    <parent link="base_y_link"/><child link="base_link"/>
    <origin xyz="0 0 0" rpy="0 -0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="500" velocity="1"/>
  </joint>
  <link name="torso_link">
    <collision><origin xyz="0 0 0.38"/><geometry><box size="0.2 0.3 0.64"/></geometry></collision>
  </link>
  <joint name="waist" type="revolute">
    <parent link="base_link"/><child link="torso_link"/>
    <origin xyz="0 0 0.42" rpy="0 -0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.1" upper="0.6" effort="300" velocity="0.5"/>
  </joint>
  <link name="head_pan_link">
  </link>
  <link name="head_link">
  </link>
  <joint name="head_pan" type="revolute">
    <parent link="torso_link"/><child link="head_pan_link"/>
    <origin xyz="0 0 0.9" rpy="0 -0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.2" upper="1.2" effort="20" velocity="1"/>
  </joint>
  <joint name="head_tilt" type="revolute">
    <parent link="head_pan_link"/><child link="head_link"/>
    <origin xyz="0 0 0.07" rpy="0 -0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.35" upper="1" effort="20" velocity="1"/>
  </joint>
  <link name="head_camera_link">
  </link>
  <joint name="head_camera_joint" type="fixed">
    <parent link="head_link"/><child link="head_camera_link"/>
    <origin xyz="0.09 0 0.03" rpy="1.57079632679 -0 -1.57079632679"/>
  </joint>
  <link name="chest_camera_link">
  </link>
  <joint name="chest_camera_joint" type="fixed">
    <parent link="torso_link"/><child link="chest_camera_link"/>
    <origin xyz="0.11 0 0.5" rpy="1.22079632679 -0 -1.57079632679"/>
  </joint>
  <link name="Larm00_link">
  </link>
  <joint name="Larm_mount" type="fixed">
    <parent link="torso_link"/><child link="Larm00_link"/>
    <origin xyz="0.03 0.22 0.68" rpy="0 -0 0"/>
  </joint>
  <link name="Larm01_link">
    <inertial><origin xyz="0.03 0 0"/><mass value="1.2"/><inertia ixx="0.0006" ixy="0" ixz="0" iyy="0.0048" iyz="0" izz="0.0048"/></inertial>
    <collision><origin xyz="0.03 0 0" rpy="0 1.57079632679 0"/><geometry><cylinder radius="0.05" length="0.06"/></geometry></collision>
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
    <collision><origin xyz="0.06 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <joint name="Ljoint1" type="revolute">
    <parent link="Larm00_link"/><child link="Larm01_link"/>
    <origin xyz="0 0 0" rpy="0 -0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1" upper="2.6" effort="60" velocity="1.5"/>
  </joint>
  <link name="Larm02_link">
    <inertial><origin xyz="0.03 0 0"/><mass value="1"/><inertia ixx="0.000405" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.004"/></inertial>
    <collision><origin xyz="0.03 0 0" rpy="0 1.57079632679 0"/><geometry><cylinder radius="0.045" length="0.06"/></geometry></collision>
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.045"/></geometry></collision>
    <collision><origin xyz="0.06 0 0"/><geometry><sphere radius="0.045"/></geometry></collision>
  </link>
  <joint name="Ljoint2" type="revolute">
    <parent link="Larm01_link"/><child link="Larm02_link"/>
    <origin xyz="0.06 0 0" rpy="0 -0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.6" upper="1.6" effort="60" velocity="1.5"/>
  </joint>
  <link name="Larm03_link">
    <inertial><origin xyz="0.16 0 0"/><mass value="1"/><inertia ixx="0.00032" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.004"/></inertial>
    <collision><origin xyz="0.16 0 0" rpy="0 1.57079632679 0"/><geometry><cylinder radius="0.04" length="0.28"/></geometry></collision>
    <collision><origin xyz="0.02 0 0"/><geometry><sphere radius="0.04"/></geometry></collision>
    <collision><origin xyz="0.3 0 0"/><geometry><sphere radius="0.04"/></geometry></collision>
  </link>
  <joint name="Ljoint3" type="revolute">
    <parent link="Larm02_link"/><child link="Larm03_link"/>
    <origin xyz="0.06 0 0" rpy="0 -0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.8" upper="2.8" effort="60" velocity="1.5"/>
  </joint>
  <link name="Larm04_link">
    <inertial><origin xyz="0.085 0 0"/><mass value="0.8"/><inertia ixx="0.00020736" ixy="0" ixz="0" iyy="0.0032" iyz="0" izz="0.0032"/></inertial>
    <collision><origin xyz="0.085 0 0" rpy="0 1.57079632679 0"/><geometry><cylinder radius="0.036" length="0.13"/></geometry></collision>
    <collision><origin xyz="0.02 0 0"/><geometry><sphere radius="0.036"/></geometry></collision>
    <collision><origin xyz="0.15 0 0"/><geometry><sphere radius="0.036"/></geometry></collision>
  </link>
  <joint name="Ljoint4" type="revolute">
    <parent link="Larm03_link"/><child link="Larm04_link"/>
    <origin xyz="0.3 0 0" rpy="0 -0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="0.05" effort="60" velocity="1.5"/>
  </joint>
  <link name="Larm05_link">
    <inertial><origin xyz="0.085 0 0"/><mass value="0.6"/><inertia ixx="0.00013068" ixy="0" ixz="0" iyy="0.0024" iyz="0" izz="0.0024"/></inertial>
    <collision><origin xyz="0.085 0 0" rpy="0 1.57079632679 0"/><geometry><cylinder radius="0.033" length="0.13"/></geometry></collision>
    <collision><origin xyz="0.02 0 0"/><geometry><sphere radius="0.033"/></geometry></collision>
    <collision><origin xyz="0.15 0 0"/><geometry><sphere radius="0.033"/></geometry></collision>
  </link>
  <joint name="Ljoint5" type="revolute">
    <parent link="Larm04_link"/><child link="Larm05_link"/>
    <origin xyz="0.15 0 0" rpy="0 -0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.8" upper="2.8" effort="60" velocity="1.5"/>
  </joint>
  <link name="Larm06_link">
    <inertial><origin xyz="0.025 0 0"/><mass value="0.4"/><inertia ixx="7.2e-05" ixy="0" ixz="0" iyy="0.0016" iyz="0" izz="0.0016"/></inertial>
    <collision><origin xyz="0.025 0 0" rpy="0 1.57079632679 0"/><geometry><cylinder radius="0.03" length="0.04"/></geometry></collision>
    <collision><origin xyz="0.005 0 0"/><geometry><sphere radius="0.03"/></geometry></collision>
    <collision><origin xyz="0.045 0 0"/><geometry><sphere radius="0.03"/></geometry></collision>
  </link>
  <joint name="Ljoint6" type="revolute">
    <parent link="Larm05_link"/><child link="Larm06_link"/>
    <origin xyz="0.15 0 0" rpy="0 -0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.6" upper="2.6" effort="60" velocity="1.5"/>
  </joint>
  <link name="Larm07_link">
    <inertial><origin xyz="0.05 0 0"/><mass value="0.4"/><inertia ixx="9.8e-05" ixy="0" ixz="0" iyy="0.0016" iyz="0" izz="0.0016"/></inertial>
    <collision><origin xyz="0.05 0 0" rpy="0 1.57079632679 0"/><geometry><cylinder radius="0.035" length="0.06"/></geometry></collision>
    <collision><origin xyz="0.02 0 0"/><geometry><sphere radius="0.035"/></geometry></collision>
    <collision><origin xyz="0.08 0 0"/><geometry><sphere radius="0.035"/></geometry></collision>
  </link>
  <joint name="Ljoint7" type="revolute">
    <parent link="Larm06_link"/><child link="Larm07_link"/>
    <origin xyz="0.05 0 0" rpy="0 -0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.8" upper="2.8" effort="60" velocity="1.5"/>
  </joint>
  <link name="Larm08_link">
  </link>
  <joint name="Ltcp_joint" type="fixed">
    <parent link="Larm07_link"/><child link="Larm08_link"/>
    <origin xyz="0.16 0 0" rpy="-0 1.57079632679 0"/>
  </joint>
  <link name="Lwrist_camera_link">
  </link>
  <joint name="Lwrist_camera_joint" type="fixed">
    <parent link="Larm07_link"/><child link="Lwrist_camera_link"/>
    <origin xyz="0.06 0 0.06" rpy="1.12079632679 -0 -1.57079632679"/>
  </joint>
  <link name="Rarm00_link">
  </link>
  <joint name="Rarm_mount" type="fixed">
    <parent link="torso_link"/><child link="Rarm00_link"/>
    <origin xyz="0.03 -0.22 0.68" rpy="0 -0 0"/>
  </joint>
  <link name="Rarm01_link">
    <inertial><origin xyz="0.03 0 0"/><mass value="1.2"/><inertia ixx="0.0006" ixy="0" ixz="0" iyy="0.0048" iyz="0" izz="0.0048"/></inertial>
    <collision><origin xyz="0.03 0 0" rpy="0 1.57079632679 0"/><geometry><cylinder radius="0.05" length="0.06"/></geometry></collision>
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
    <collision><origin xyz="0.06 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <joint name="Rjoint1" type="revolute">
    <parent link="Rarm00_link"/><child link="Rarm01_link"/>
    <origin xyz="0 0 0" rpy="0 -0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1" upper="2.6" effort="60" velocity="1.5"/>
  </joint>
  <link name="Rarm02_link">
    <inertial><origin xyz="0.03 0 0"/><mass value="1"/><inertia ixx="0.000405" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.004"/></inertial>
    <collision><origin xyz="0.03 0 0" rpy="0 1.57079632679 0"/><geometry><cylinder radius="0.045" length="0.06"/></geometry></collision>
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.045"/></geometry></collision>
    <collision><origin xyz="0.06 0 0"/><geometry><sphere radius="0.045"/></geometry></collision>
  </link>
  <joint name="Rjoint2" type="revolute">
    <parent link="Rarm01_link"/><child link="Rarm02_link"/>
    <origin xyz="0.06 0 0" rpy="0 -0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.6" upper="1.6" effort="60" velocity="1.5"/>
  </joint>
  <link name="Rarm03_link">
    <inertial><origin xyz="0.16 0 0"/><mass value="1"/><inertia ixx="0.00032" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.004"/></inertial>
    <collision><origin xyz="0.16 0 0" rpy="0 1.57079632679 0"/><geometry><cylinder radius="0.04" length="0.28"/></geometry></collision>
    <collision><origin xyz="0.02 0 0"/><geometry><sphere radius="0.04"/></geometry></collision>
    <collision><origin xyz="0.3 0 0"/><geometry><sphere radius="0.04"/></geometry></collision>
  </link>
  <joint name="Rjoint3" type="revolute">
    <parent link="Rarm02_link"/><child link="Rarm03_link"/>
    <origin xyz="0.06 0 0" rpy="0 -0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.8" upper="2.8" effort="60" velocity="1.5"/>
  </joint>
  <link name="Rarm04_link">
    <inertial><origin xyz="0.085 0 0"/><mass value="0.8"/><inertia ixx="0.00020736" ixy="0" ixz="0" iyy="0.0032" iyz="0" izz="0.0032"/></inertial>
    <collision><origin xyz="0.085 0 0" rpy="0 1.57079632679 0"/><geometry><cylinder radius="0.036" length="0.13"/></geometry></collision>
    <collision><origin xyz="0.02 0 0"/><geometry><sphere radius="0.036"/></geometry></collision>
    <collision><origin xyz="0.15 0 0"/><geometry><sphere radius="0.036"/></geometry></collision>
  </link>
  <joint name="Rjoint4" type="revolute">
    <parent link="Rarm03_link"/><child link="Rarm04_link"/>
    <origin xyz="0.3 0 0" rpy="0 -0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="0.05" effort="60" velocity="1.5"/>
  </joint>
  <link name="Rarm05_link">
    <inertial><origin xyz="0.085 0 0"/><mass value="0.6"/><inertia ixx="0.00013068" ixy="0" ixz="0" iyy="0.0024" iyz="0" izz="0.0024"/></inertial>
    <collision><origin xyz="0.085 0 0" rpy="0 1.57079632679 0"/><geometry><cylinder radius="0.033" length="0.13"/></geometry></collision>
    <collision><origin xyz="0.02 0 0"/><geometry><sphere radius="0.033"/></geometry></collision>
    <collision><origin xyz="0.15 0 0"/><geometry><sphere radius="0.033"/></geometry></collision>
  </link>
  <joint name="Rjoint5" type="revolute">
    <parent link="Rarm04_link"/><child link="Rarm05_link"/>
    <origin xyz="0.15 0 0" rpy="0 -0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.8" upper="2.8" effort="60" velocity="1.5"/>
  </joint>
  <link name="Rarm06_link">
    <inertial><origin xyz="0.025 0 0"/><mass value="0.4"/><inertia ixx="7.2e-05" ixy="0" ixz="0" iyy="0.0016" iyz="0" izz="0.0016"/></inertial>
    <collision><origin xyz="0.025 0 0" rpy="0 1.57079632679 0"/><geometry><cylinder radius="0.03" length="0.04"/></geometry></collision>
    <collision><origin xyz="0.005 0 0"/><geometry><sphere radius="0.03"/></geometry></collision>
    <collision><origin xyz="0.045 0 0"/><geometry><sphere radius="0.03"/></geometry></collision>
  </link>
  <joint name="Rjoint6" type="revolute">
    <parent link="Rarm05_link"/><child link="Rarm06_link"/>
    <origin xyz="0.15 0 0" rpy="0 -0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.6" upper="2.6" effort="60" velocity="1.5"/>
  </joint>
  <link name="Rarm07_link">
    <inertial><origin xyz="0.05 0 0"/><mass value="0.4"/><inertia ixx="9.8e-05" ixy="0" ixz="0" iyy="0.0016" iyz="0" izz="0.0016"/></inertial>
    <collision><origin xyz="0.05 0 0" rpy="0 1.57079632679 0"/><geometry><cylinder radius="0.035" length="0.06"/></geometry></collision>
    <collision><origin xyz="0.02 0 0"/><geometry><sphere radius="0.035"/></geometry></collision>
    <collision><origin xyz="0.08 0 0"/><geometry><sphere radius="0.035"/></geometry></collision>
  </link>
  <joint name="Rjoint7" type="revolute">
    <parent link="Rarm06_link"/><child link="Rarm07_link"/>
    <origin xyz="0.05 0 0" rpy="0 -0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.8" upper="2.8" effort="60" velocity="1.5"/>
  </joint>
  <link name="Rarm08_link">
  </link>
  <joint name="Rtcp_joint" type="fixed">
    <parent link="Rarm07_link"/><child link="Rarm08_link"/>
    <origin xyz="0.16 0 0" rpy="-0 1.57079632679 0"/>
  </joint>
  <link name="Rwrist_camera_link">
  </link>
  <joint name="Rwrist_camera_joint" type="fixed">
    <parent link="Rarm07_link"/><child link="Rwrist_camera_link"/>
    <origin xyz="0.06 0 0.06" rpy="1.12079632679 -0 -1.57079632679"/>
  </joint>
</robot>
