<?xml version="1.0"?>
<!-- I2RT YAM arm, written by scripts/robot_models.py from shared/robots/README.md. -->
<!-- Joint velocity limits here are nominal motor figures; planning uses configs/robots. -->
<robot name="yam">
  <link name="base">
    <collision><origin xyz="0 0 0.026" rpy="0 0 0"/><geometry><cylinder radius="0.033" length="0.02"/></geometry></collision>
    <collision><origin xyz="0 0 0.016"/><geometry><sphere radius="0.033"/></geometry></collision>
    <collision><origin xyz="0 0 0.036"/><geometry><sphere radius="0.033"/></geometry></collision>
  </link>
  <link name="link_1">
    <inertial><origin xyz="-0.00192861 -0.00795735 0.0208176"/><mass value="0.12415"/><inertia ixx="0.000180751" ixy="0" ixz="0" iyy="0.000145532" iyz="0" izz="5.89179e-05"/></inertial>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base"/><child link="link_1"/>
    <origin xyz="0 0 0.0631" rpy="0 -0 1.57079632679"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.61799" upper="3.05433" effort="28" velocity="3"/>
  </joint>
  <link name="link_2">
    <inertial><origin xyz="0.132008 2.1e-06 0.000293073"/><mass value="1.24434"/><inertia ixx="0.0121902" ixy="0" ixz="0" iyy="0.0121318" iyz="0" izz="0.000683304"/></inertial>
    <collision><origin xyz="0.13 0 0" rpy="0 1.57079632679 0"/><geometry><cylinder radius="0.032" length="0.22"/></geometry></collision>
    <collision><origin xyz="0.02 0 0"/><geometry><sphere radius="0.032"/></geometry></collision>
    <collision><origin xyz="0.24 0 0"/><geometry><sphere radius="0.032"/></geometry></collision>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.033" length="0.04"/></geometry></collision>
    <collision><origin xyz="0 0 -0.02"/><geometry><sphere radius="0.033"/></geometry></collision>
    <collision><origin xyz="0 0 0.02"/><geometry><sphere radius="0.033"/></geometry></collision>
    <collision><origin xyz="0.265 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.033" length="0.05"/></geometry></collision>
    <collision><origin xyz="0.265 0 -0.025"/><geometry><sphere radius="0.033"/></geometry></collision>
    <collision><origin xyz="0.265 0 0.025"/><geometry><sphere radius="0.033"/></geometry></collision>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link_1"/><child link="link_2"/>
    <origin xyz="2.5e-05 -0.02 0.0409" rpy="1.57079632679 -0 1.57079632679"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="3.66519" effort="28" velocity="3"/>
  </joint>
  <link name="link_3">
    <inertial><origin xyz="-0.121816 -0.054846 -0.000111108"/><mass value="0.853698"/><inertia ixx="0.00699732" ixy="0" ixz="0" iyy="0.00696112" iyz="0" izz="0.000788244"/></inertial>
    <collision><origin xyz="-0.14 -0.06 0" rpy="0 1.57079632679 0"/><geometry><cylinder radius="0.034" length="0.24"/></geometry></collision>
    <collision><origin xyz="-0.26 -0.06 0"/><geometry><sphere radius="0.034"/></geometry></collision>
    <collision><origin xyz="-0.02 -0.06 0"/><geometry><sphere radius="0.034"/></geometry></collision>
    <collision><origin xyz="-0.24 -0.06 0" rpy="0 0 0"/><geometry><cylinder radius="0.034" length="0.03"/></geometry></collision>
    <collision><origin xyz="-0.24 -0.06 -0.015"/><geometry><sphere radius="0.034"/></geometry></collision>
    <collision><origin xyz="-0.24 -0.06 0.015"/><geometry><sphere radius="0.034"/></geometry></collision>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link_2"/><child link="link_3"/>
    <origin xyz="0.264 0 0" rpy="3.14159265359 -0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="3.66519" effort="28" velocity="3"/>
  </joint>
  <link name="link_4">
    <inertial><origin xyz="-0.0769778 -0.0527104 0.000154878"/><mass value="0.463511"/><inertia ixx="0.000791532" ixy="0" ixz="0" iyy="0.000744733" iyz="0" izz="0.000282116"/></inertial>
    <collision><origin xyz="-0.073 -0.06 0" rpy="0 0 0"/><geometry><cylinder radius="0.03" length="0.03"/></geometry></collision>
    <collision><origin xyz="-0.073 -0.06 -0.015"/><geometry><sphere radius="0.03"/></geometry></collision>
    <collision><origin xyz="-0.073 -0.06 0.015"/><geometry><sphere radius="0.03"/></geometry></collision>
  </link>
  <joint name="joint4" type="revolute">
    <parent link="link_3"/><child link="link_4"/>
    <origin xyz="-0.245 -0.06 0" rpy="0 -0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" effort="10" velocity="3"/>
  </joint>
  <link name="link_5">
    <inertial><origin xyz="3.64861e-05 0.00025665 0.0353526"/><mass value="0.350962"/><inertia ixx="0.000197802" ixy="0" ixz="0" iyy="0.0001775" iyz="0" izz="0.000147402"/></inertial>
    <collision><origin xyz="0 0.025 0.0395" rpy="0 0 0"/><geometry><cylinder radius="0.03" length="0.03"/></geometry></collision>
    <collision><origin xyz="0 0.025 0.0245"/><geometry><sphere radius="0.03"/></geometry></collision>
    <collision><origin xyz="0 0.025 0.0545"/><geometry><sphere radius="0.03"/></geometry></collision>
  </link>
  <joint name="joint5" type="revolute">
    <parent link="link_4"/><child link="link_5"/>
    <origin xyz="-0.074 -0.0395 2.5e-05" rpy="-1.57079632679 1.57079632679 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" effort="10" velocity="3"/>
  </joint>
  <link name="link_6">
    <inertial><origin xyz="-0.000217767 7.37059e-05 0.0270545"/><mass value="0.367476"/><inertia ixx="0.000265958" ixy="0" ixz="0" iyy="0.000242686" iyz="0" izz="0.000227409"/></inertial>
    <collision><origin xyz="0 0 0.03" rpy="0 0 0"/><geometry><cylinder radius="0.03" length="0.01"/></geometry></collision>
    <collision><origin xyz="0 0 0.025"/><geometry><sphere radius="0.03"/></geometry></collision>
    <collision><origin xyz="0 0 0.035"/><geometry><sphere radius="0.03"/></geometry></collision>
    <collision><origin xyz="0 0.039 0.052" rpy="0 0 0"/><geometry><cylinder radius="0.01" length="0.07"/></geometry></collision>
    <collision><origin xyz="0 0.039 0.017"/><geometry><sphere radius="0.01"/></geometry></collision>
    <collision><origin xyz="0 0.039 0.087"/><geometry><sphere radius="0.01"/></geometry></collision>
    <collision><origin xyz="0 -0.039 0.052" rpy="0 0 0"/><geometry><cylinder radius="0.01" length="0.07"/></geometry></collision>
    <collision><origin xyz="0 -0.039 0.017"/><geometry><sphere radius="0.01"/></geometry></collision>
    <collision><origin xyz="0 -0.039 0.087"/><geometry><sphere radius="0.01"/></geometry></collision>
  </link>
  <joint name="joint6" type="revolute">
    <parent link="link_5"/><child link="link_6"/>
    <origin xyz="0 0.0353 0.0395" rpy="-1.57079632679 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0944" upper="2.0944" effort="10" velocity="3"/>
  </joint>
  <link name="flange">
  </link>
  <joint name="flange_joint" type="fixed">
    <parent link="link_6"/><child link="flange"/>
    <origin xyz="0 0 0" rpy="0 0 -1.57079632679"/>
  </joint>
  <link name="tcp">
  </link>
  <joint name="tcp_joint" type="fixed">
    <parent link="link_6"/><child link="tcp"/>
    <origin xyz="0 0 0.1347" rpy="0 0 -1.57079632679"/>
  </joint>
</robot>
