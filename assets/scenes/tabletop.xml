<!-- The bimanual tabletop: a table, a fixed top camera and light; the builder inserts the two
     arms of the chosen embodiment at "gptpolicy:arms" and a task's objects at "gptpolicy:objects". -->
<mujoco model="gptpolicy_tabletop">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicit" cone="elliptic" impratio="10"/>
  <size njmax="3000" nconmax="600"/>
  <visual>
    <global offwidth="640" offheight="480"/>
    <quality shadowsize="0" offsamples="0"/>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.35 0.35 0.35" specular="0.05 0.05 0.05"/>
  </visual>
  <asset>
    <texture name="floor" type="2d" builtin="checker" rgb1="0.35 0.37 0.4" rgb2="0.3 0.32 0.35" width="256" height="256"/>
    <material name="floor" texture="floor" texrepeat="8 8"/>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.6 0.65" rgb2="0.25 0.27 0.3" width="256" height="256"/>
  </asset>
  <worldbody>
    <light name="key" pos="0.3 0.3 1.6" dir="0 -0.2 -1" directional="true" diffuse="0.45 0.45 0.45"/>
    <geom name="backdrop" type="box" pos="1.3 0 0.3" size="0.02 1.5 1.05" rgba="0.62 0.65 0.68 1" contype="0" conaffinity="0"/>
    <geom name="floor" type="plane" pos="0 0 -0.75" size="3 3 0.1" material="floor"/>
    <geom name="table" type="box" pos="0.3 0 -0.02" size="0.45 0.65 0.02" rgba="0.62 0.52 0.4 1" friction="0.8 0.01 0.001"/>
    <camera name="top" pos="0.32 0 0.95" xyaxes="0 -1 0 1 0 0" fovy="60"/>
    <!-- gptpolicy:arms -->
    <!-- gptpolicy:objects -->
  </worldbody>
  <!-- gptpolicy:sections -->
</mujoco>
