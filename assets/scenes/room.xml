<!-- A room for a mobile embodiment (issue 14): floor at z = 0, walls, one table whose top is at
     0.75 m; the builder inserts the robot's body (with its arms) at "gptpolicy:arms" and a task's
     objects at "gptpolicy:objects". The profile's safety obstacles mirror the fixed geoms here. -->
<mujoco model="gptpolicy_room">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicit" cone="elliptic" impratio="10"/>
  <size njmax="4000" nconmax="800"/>
  <visual>
    <global offwidth="1280" offheight="720"/>
    <quality shadowsize="0" offsamples="0"/>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.35 0.35 0.35" specular="0.05 0.05 0.05"/>
  </visual>
  <asset>
    <texture name="floor" type="2d" builtin="checker" rgb1="0.42 0.4 0.37" rgb2="0.37 0.35 0.32" width="256" height="256"/>
    <material name="floor" texture="floor" texrepeat="10 10"/>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.6 0.65" rgb2="0.25 0.27 0.3" width="256" height="256"/>
  </asset>
  <worldbody>
    <light name="key" pos="0.8 0.3 2.6" dir="0.1 -0.1 -1" directional="true" diffuse="0.45 0.45 0.45"/>
    <geom name="floor" type="plane" pos="0 0 0" size="5 5 0.1" material="floor"/>
    <geom name="wall_front" type="box" pos="2.6 0 1.2" size="0.05 3 1.2" rgba="0.7 0.72 0.74 1"/>
    <geom name="wall_back" type="box" pos="-1.6 0 1.2" size="0.05 3 1.2" rgba="0.7 0.72 0.74 1"/>
    <geom name="wall_left" type="box" pos="0.5 3 1.2" size="2.1 0.05 1.2" rgba="0.66 0.68 0.7 1"/>
    <geom name="wall_right" type="box" pos="0.5 -3 1.2" size="2.1 0.05 1.2" rgba="0.66 0.68 0.7 1"/>
    <geom name="table" type="box" pos="1.3 0 0.73" size="0.3 0.5 0.02" rgba="0.62 0.52 0.4 1" friction="0.8 0.01 0.001"/>
    <geom name="table_leg_a" type="box" pos="1.05 0.45 0.355" size="0.025 0.025 0.355" rgba="0.4 0.33 0.25 1"/>
    <geom name="table_leg_b" type="box" pos="1.05 -0.45 0.355" size="0.025 0.025 0.355" rgba="0.4 0.33 0.25 1"/>
    <geom name="table_leg_c" type="box" pos="1.55 0.45 0.355" size="0.025 0.025 0.355" rgba="0.4 0.33 0.25 1"/>
    <geom name="table_leg_d" type="box" pos="1.55 -0.45 0.355" size="0.025 0.025 0.355" rgba="0.4 0.33 0.25 1"/>
    <!-- gptpolicy:arms -->
    <!-- gptpolicy:objects -->
  </worldbody>
  <!-- gptpolicy:sections -->
</mujoco>
