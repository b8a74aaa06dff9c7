<?xml version="1.0"?>
<!-- usv-mujoco's own WAM-V (16 ft twin-hull USV). See README.md beside this
     file for how every number was derived. Convert with
     usv-mujoco convert models/wamv/wamv.urdf.xacro -o models/wamv/wamv.xml -->
<robot xmlns:xacro="http://ros.org/wiki/xacro" name="wamv">
  <xacro:arg name="hull_mass" default="180.0"/>
  <xacro:arg name="x_dot_u" default="0.0"/>
  <xacro:arg name="y_dot_v" default="0.0"/>
  <xacro:arg name="n_dot_r" default="0.0"/>
  <xacro:include filename="wamv_macros.xacro"/>

  <!-- Hull: pontoons, struts, deck. 180 kg, inertia from the WAM-V spec sheet. -->
  <link name="wamv/base_link">
    <xacro:pontoon side="left" y="1.03"/>
    <xacro:pontoon side="right" y="-1.03"/>
    <xacro:struts side="left" reflect="1"/>
    <xacro:struts side="right" reflect="-1"/>
    <visual name="deck_visual">
      <origin xyz="0 0 1.22" rpy="0 0 0"/>
      <geometry><mesh filename="assets/deck.stl"/></geometry>
    </visual>
    <visual name="front_crossbar">
      <origin xyz="0.85 0 1.17" rpy="${pi/2} 0 0"/>
      <geometry><cylinder length="1.6" radius="0.035"/></geometry>
    </visual>
    <visual name="rear_crossbar">
      <origin xyz="-0.65 0 1.17" rpy="${pi/2} 0 0"/>
      <geometry><cylinder length="1.6" radius="0.035"/></geometry>
    </visual>
    <visual name="engine_mount">
      <origin xyz="-2.3 0 0.42" rpy="${pi/2} 0 0"/>
      <geometry><cylinder length="2.2" radius="0.03"/></geometry>
    </visual>
    <collision name="top_base">
      <origin xyz="0 0 1.25" rpy="0 0 0"/>
      <geometry><box size="1.85 1.0 0.1"/></geometry>
    </collision>
    <inertial>
      <mass value="$(arg hull_mass)"/>
      <inertia ixx="120.0" ixy="0" ixz="0" iyy="393.0" iyz="0" izz="446.0"/>
    </inertial>
  </link>

  <xacro:battery prefix="left" xyz="0 1 0.45"/>
  <xacro:battery prefix="right" xyz="0 -1 0.45"/>
  <xacro:engine prefix="left" xyz="-2.373776 1.027135 0.318237"/>
  <xacro:engine prefix="right" xyz="-2.373776 -1.027135 0.318237"/>

  <gazebo>
    <!-- Hydrodynamics and strip buoyancy, VRX 1 values and tag format. -->
    <plugin name="usv_dynamics_wamv" filename="libusv_gazebo_dynamics_plugin.so">
      <bodyName>wamv/base_link</bodyName>
      <waterLevel>0</waterLevel>
      <waterDensity>997.8</waterDensity>
      <xDotU>$(arg x_dot_u)</xDotU>
      <yDotV>$(arg y_dot_v)</yDotV>
      <nDotR>$(arg n_dot_r)</nDotR>
      <xU>51.3</xU>
      <xUU>72.4</xUU>
      <yV>40.0</yV>
      <yVV>0.0</yVV>
      <zW>500.0</zW>
      <kP>50.0</kP>
      <mQ>50.0</mQ>
      <nR>400.0</nR>
      <nRR>0.0</nRR>
      <hullRadius>0.213</hullRadius>
      <boatWidth>2.4</boatWidth>
      <boatLength>4.9</boatLength>
      <length_n>2</length_n>
    </plugin>
    <!-- Two aft engines, GLF command curve (mappingType 1). -->
    <plugin name="wamv_thrust" filename="libusv_gazebo_thrust_plugin.so">
      <xacro:thruster_entry name="left"/>
      <xacro:thruster_entry name="right"/>
    </plugin>
    <!-- Wind coefficients [Cx, Cy, Cn] (seed §1.4.3). -->
    <plugin name="wind" filename="libusv_gazebo_wind_plugin.so">
      <wind_obj>
        <name>wamv</name>
        <link_name>wamv/base_link</link_name>
        <coeff_vector>0.5 0.5 0.33</coeff_vector>
      </wind_obj>
    </plugin>
  </gazebo>

  <!-- Sensors with VRX 2's rates, mounts and noise (wamv_imu.xacro, wamv_gps.xacro, wamv_p3d.xacro); on
       base_link through their <pose>, so they add no mass. -->
  <gazebo reference="wamv/base_link">
    <sensor type="imu" name="imu_sensor">
      <update_rate>100</update_rate>
      <pose>0.3 -0.2 1.3 0 0 0</pose>
      <imu>
        <xacro:imu_channel channel="angular_velocity" stddev="0.009" bias_mean="0.00075" bias_stddev="0.005"
                           dynamic_bias_stddev="0.00002" correlation_time="400.0" precision="0.00025"/>
        <xacro:imu_channel channel="linear_acceleration" stddev="0.021" bias_mean="0.05" bias_stddev="0.0075"
                           dynamic_bias_stddev="0.000375" correlation_time="175.0" precision="0.005"/>
      </imu>
    </sensor>
    <sensor type="navsat" name="navsat">
      <update_rate>20</update_rate>
      <pose>-0.85 0 1.3 0 0 0</pose>
    </sensor>
  </gazebo>
  <gazebo>
    <plugin filename="gz-sim-odometry-publisher-system" name="gz::sim::systems::OdometryPublisher">
      <odom_publish_frequency>10.0</odom_publish_frequency>
      <robot_base_frame>wamv/base_link</robot_base_frame>
    </plugin>
  </gazebo>
  <!-- VRX 2's 3D lidar (wamv_3d_lidar.xacro, lidar.xacro: 16 beams over +-15 deg, 1875 samples over +-pi,
       0.1-130 m, sigma 0.01 m, 10 Hz) at its mount point (0.7, 0, 1.8) m: scans the objects in the water of a
       scenario with lidar = true (its post and case are left out: they add no mass here). -->
  <gazebo reference="wamv/base_link">
    <sensor type="gpu_ray" name="lidar_wamv_sensor">
      <update_rate>10</update_rate>
      <pose>0.7 0 1.8 0 0 0</pose>
      <ray>
        <scan>
          <horizontal><samples>1875</samples><resolution>1</resolution><min_angle>${-pi}</min_angle><max_angle>${pi}</max_angle></horizontal>
          <vertical><samples>16</samples><resolution>1</resolution><min_angle>${-pi/12}</min_angle><max_angle>${pi/12}</max_angle></vertical>
        </scan>
        <range><min>0.1</min><max>130</max></range>
        <noise><type>gaussian</type><mean>0.0</mean><stddev>0.01</stddev></noise>
      </ray>
    </sensor>
  </gazebo>
  <!-- VRX 2's three cameras (wamv_camera.xacro, wamv_gazebo.urdf.xacro: 1280 x 720 R8G8B8, 80 deg horizontal
       field of view, clip 0.05-400 m, gaussian noise sigma 0.007 on intensities in [0, 1], 30 Hz): front left,
       front right (0.75, +-0.10, 1.5) m pitched 15 deg down, middle right (0.5, -0.45, 1.5) m looking to
       starboard; their posts are left out (no mass here). Rendered only in a scenario with cameras on. -->
  <xacro:macro name="vrx_camera" params="name x y yaw">
    <sensor type="camera" name="${name}_sensor">
      <update_rate>30</update_rate>
      <pose>${x} ${y} 1.5 0 ${pi/12} ${yaw}</pose>
      <camera>
        <horizontal_fov>1.3962634</horizontal_fov>
        <image><width>1280</width><height>720</height><format>R8G8B8</format></image>
        <clip><near>0.05</near><far>400</far></clip>
        <noise><type>gaussian</type><mean>0.0</mean><stddev>0.007</stddev></noise>
      </camera>
    </sensor>
  </xacro:macro>
  <gazebo reference="wamv/base_link">
    <xacro:vrx_camera name="front_left_camera" x="0.75" y="0.1" yaw="0"/>
    <xacro:vrx_camera name="front_right_camera" x="0.75" y="-0.1" yaw="0"/>
    <xacro:vrx_camera name="middle_right_camera" x="0.5" y="-0.45" yaw="${-pi/2}"/>
  </gazebo>
  <!-- VRX 2's acoustic pinger receiver (wamv_pinger.xacro): range, bearing and elevation of the pinger from
       the vessel's pose, at the plugin's default 1 Hz; <position> is where the pinger is until a task moves it
       (world ENU [m]). Sampled only in the tasks that place a pinger. -->
  <gazebo>
    <plugin filename="libAcousticPingerPlugin.so" name="vrx::AcousticPingerPlugin">
      <position>-528 191 -2.0</position>
      <range_noise><noise><type>gaussian</type><mean>0.0</mean><stddev>3.0</stddev></noise></range_noise>
      <bearing_noise><noise><type>gaussian</type><mean>0.0</mean><stddev>0.01</stddev></noise></bearing_noise>
      <elevation_noise><noise><type>gaussian</type><mean>0.0</mean><stddev>0.01</stddev></noise></elevation_noise>
    </plugin>
  </gazebo>
</robot>
