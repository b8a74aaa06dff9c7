<mujoco model="wamv scene">
  <!-- The WAM-V on calm water. Hydrodynamics are applied by usv-mujoco through
       xfrc_applied; the water plane is visual only (no contacts). -->
  <include file="wamv.xml"/>
  <statistic center="0 0 0.5" extent="6"/>
  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="150" elevation="-20"/>
  </visual>
  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.55 0.7 0.9" rgb2="0.1 0.2 0.4" width="256" height="256"/>
    <texture name="water" type="2d" builtin="checker" rgb1="0.12 0.3 0.45" rgb2="0.1 0.27 0.42" width="256" height="256"/>
    <material name="water" texture="water" texrepeat="40 40" reflectance="0.2" rgba="1 1 1 0.85"/>
  </asset>
  <worldbody>
    <light name="sun" pos="0 0 20" dir="0 0 -1" directional="true"/>
    <geom name="water" type="plane" size="200 200 0.1" material="water" contype="0" conaffinity="0" group="1"/>
    <camera name="chase" mode="trackcom" pos="-9 -6 4" xyaxes="0.55 -0.83 0 0.25 0.17 0.95"/>
    <camera name="top" mode="trackcom" pos="0 0 25" xyaxes="1 0 0 0 1 0"/>
  </worldbody>
</mujoco>
