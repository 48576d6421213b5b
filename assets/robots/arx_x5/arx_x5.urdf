<?xml version="1.0"?>
<!-- ARX X5 arm (ARX L5 figures), written by scripts/robot_models.py from shared/robots/README.md. -->
<!-- Velocity limits stand for the SDK limits (planning uses 0.25x, configs/robots). Collision capsules are our own approximations: the public figures give only the finger boxes. -->
<robot name="arx_x5">
  <link name="base_link">
    <collision><origin xyz="0 0 0.03" rpy="0 0 0"/><geometry><cylinder radius="0.04" length="0.04"/></geometry></collision>
    <collision><origin xyz="0 0 0.01"/><geometry><sphere radius="0.04"/></geometry></collision>
    <collision><origin xyz="0 0 0.05"/><geometry><sphere radius="0.04"/></geometry></collision>
  </link>
  <link name="link1">
    <inertial><origin xyz="0.0050395 -0.0077407 0.020897"/><mass value="0.096804"/><inertia ixx="0.000118945" ixy="0" ixz="0" iyy="9.40205e-05" iyz="0" izz="4.70346e-05"/></inertial>
    <collision><origin xyz="0 0 0.025" rpy="0 0 0"/><geometry><cylinder radius="0.035" length="0.04"/></geometry></collision>
    <collision><origin xyz="0 0 0.005"/><geometry><sphere radius="0.035"/></geometry></collision>
    <collision><origin xyz="0 0 0.045"/><geometry><sphere radius="0.035"/></geometry></collision>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0.0565" rpy="0 -0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="100" velocity="2.4"/>
  </joint>
  <link name="link2">
    <inertial><origin xyz="-0.12992 -0.0011822 -2.6366e-05"/><mass value="1.1988"/><inertia ixx="0.0164704" ixy="0" ixz="0" iyy="0.01646" iyz="0" izz="0.000649595"/></inertial>
    <collision><origin xyz="-0.132 0 0" rpy="0 1.57079632679 0"/><geometry><cylinder radius="0.032" length="0.24"/></geometry></collision>
    <collision><origin xyz="-0.252 0 0"/><geometry><sphere radius="0.032"/></geometry></collision>
    <collision><origin xyz="-0.012 0 0"/><geometry><sphere radius="0.032"/></geometry></collision>
  </link>
  <joint name="joint2" type="revolute">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0.02 0 0.047" rpy="0 -0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="3.14" effort="100" velocity="2.4"/>
  </joint>
  <link name="link3">
    <inertial><origin xyz="0.16181 0.0011723 -0.05455"/><mass value="0.84082"/><inertia ixx="0.0084909" ixy="0" ixz="0" iyy="0.00841207" iyz="0" izz="0.000747034"/></inertial>
    <collision><origin xyz="0.13 0 -0.055" rpy="0 1.57079632679 0"/><geometry><cylinder radius="0.03" length="0.22"/></geometry></collision>
    <collision><origin xyz="0.02 0 -0.055"/><geometry><sphere radius="0.03"/></geometry></collision>
    <collision><origin xyz="0.24 0 -0.055"/><geometry><sphere radius="0.03"/></geometry></collision>
  </link>
  <joint name="joint3" type="revolute">
    <parent link="link2"/><child link="link3"/>
    <origin xyz="-0.264 0 0" rpy="3.14158530717 -0 -0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="3.14" effort="100" velocity="2.4"/>
  </joint>
  <link name="link4">
    <inertial><origin xyz="0.041751 0.0054236 -0.03337"/><mass value="0.12432"/><inertia ixx="0.000303193" ixy="0" ixz="0" iyy="0.000235316" iyz="0" izz="0.000101491"/></inertial>
    <collision><origin xyz="0.05 0 -0.04" rpy="0 0 0"/><geometry><cylinder radius="0.03" length="0.06"/></geometry></collision>
    <collision><origin xyz="0.05 0 -0.07"/><geometry><sphere radius="0.03"/></geometry></collision>
    <collision><origin xyz="0.05 0 -0.01"/><geometry><sphere radius="0.03"/></geometry></collision>
  </link>
  <joint name="joint4" type="revolute">
    <parent link="link3"/><child link="link4"/>
    <origin xyz="0.245 -5e-05 -0.06" rpy="0 -0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.7" upper="1.7" effort="40" velocity="2.4"/>
  </joint>
  <link name="link5">
    <inertial><origin xyz="-8.3435e-05 -1.5428e-05 0.052216"/><mass value="0.63601"/><inertia ixx="0.000848329" ixy="0" ixz="0" iyy="0.00082" iyz="0" izz="0.000251671"/></inertial>
    <collision><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><cylinder radius="0.03" length="0.06"/></geometry></collision>
    <collision><origin xyz="0 0 0.02"/><geometry><sphere radius="0.03"/></geometry></collision>
    <collision><origin xyz="0 0 0.08"/><geometry><sphere radius="0.03"/></geometry></collision>
  </link>
  <joint name="joint5" type="revolute">
    <parent link="link4"/><child link="link5"/>
    <origin xyz="0.073914 5e-05 -0.083391" rpy="0 -0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7" upper="1.7" effort="40" velocity="2.4"/>
  </joint>
  <link name="link6">
    <inertial><origin xyz="0.041697 2.4368e-05 0.00014464"/><mass value="0.44089"/><inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.00038" iyz="0" izz="0.00028"/></inertial>
    <collision><origin xyz="0.04 0 0" rpy="0 1.57079632679 0"/><geometry><cylinder radius="0.03" length="0.08"/></geometry></collision>
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.03"/></geometry></collision>
    <collision><origin xyz="0.08 0 0"/><geometry><sphere radius="0.03"/></geometry></collision>
    <collision><origin xyz="0.11 0.023 0" rpy="0 1.57079632679 0"/><geometry><cylinder radius="0.008" length="0.06"/></geometry></collision>
    <collision><origin xyz="0.08 0.023 0"/><geometry><sphere radius="0.008"/></geometry></collision>
    <collision><origin xyz="0.14 0.023 0"/><geometry><sphere radius="0.008"/></geometry></collision>
    <collision><origin xyz="0.11 -0.023 0" rpy="0 1.57079632679 0"/><geometry><cylinder radius="0.008" length="0.06"/></geometry></collision>
    <collision><origin xyz="0.08 -0.023 0"/><geometry><sphere radius="0.008"/></geometry></collision>
    <collision><origin xyz="0.14 -0.023 0"/><geometry><sphere radius="0.008"/></geometry></collision>
  </link>
  <joint name="joint6" type="revolute">
    <parent link="link5"/><child link="link6"/>
    <origin xyz="0.025286 0 0.083391" rpy="-3.14158530717 -0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.14" upper="3.14" effort="40" velocity="2.4"/>
  </joint>
  <link name="flange">
  </link>
  <joint name="flange_joint" type="fixed">
    <parent link="link6"/><child link="flange"/>
    <origin xyz="0 0 0" rpy="0 -0 0"/>
  </joint>
  <link name="tcp">
  </link>
  <joint name="tcp_joint" type="fixed">
    <parent link="link6"/><child link="tcp"/>
    <origin xyz="0.145 0 0" rpy="-0 1.57079632679 0"/>
  </joint>
</robot>
