<?xml version="1.0"?>
<!-- usv-mujoco WAM-V building blocks. Numbers from PHYSICS.md §8 and the
     published VRX 1 WAM-V parameters; geometry drawn for this project. -->
<robot xmlns:xacro="http://ros.org/wiki/xacro">

  <!-- A pontoon: visual mesh, collision as three cylinders (main float, bow pieces). -->
  <xacro:macro name="pontoon" params="side y">
    <visual name="${side}_pontoon_visual">
      <origin xyz="0 ${y} 0" rpy="0 0 0"/>
      <geometry><mesh filename="assets/pontoon.stl"/></geometry>
    </visual>
    <collision name="${side}_float">
      <origin xyz="-0.4 ${y} 0.2" rpy="0 ${pi/2} 0"/>
      <geometry><cylinder length="4.0" radius="0.2"/></geometry>
    </collision>
    <collision name="${side}_bow_float">
      <origin xyz="1.85 ${y} 0.3" rpy="0 1.38 0"/>
      <geometry><cylinder length="0.5" radius="0.17"/></geometry>
    </collision>
    <collision name="${side}_bow_tip">
      <origin xyz="2.3 ${y} 0.4" rpy="0 1.3 0"/>
      <geometry><cylinder length="0.45" radius="0.12"/></geometry>
    </collision>
  </xacro:macro>

  <!-- Two legs (strut pairs) from a pontoon up to the deck frame. -->
  <xacro:macro name="struts" params="side reflect">
    <xacro:property name="yy" value="${1.03*reflect}"/>
    <visual name="${side}_front_strut">
      <origin xyz="0.85 ${0.90*reflect} 0.85" rpy="${0.55*reflect} 0 0"/>
      <geometry><cylinder length="0.85" radius="0.04"/></geometry>
    </visual>
    <visual name="${side}_rear_strut">
      <origin xyz="-0.65 ${0.90*reflect} 0.85" rpy="${0.55*reflect} 0 0"/>
      <geometry><cylinder length="0.85" radius="0.04"/></geometry>
    </visual>
    <visual name="${side}_spring_box">
      <origin xyz="0.1 ${yy} 0.5" rpy="0 0 0"/>
      <geometry><box size="1.9 0.12 0.1"/></geometry>
    </visual>
  </xacro:macro>

  <!-- A battery box: 23.5 kg, CoM 0.15 m above its link origin. -->
  <xacro:macro name="battery" params="prefix xyz">
    <link name="wamv/${prefix}_battery_link">
      <visual name="${prefix}_battery_visual">
        <origin xyz="0 0 0.15" rpy="0 0 0"/>
        <geometry><box size="0.6 0.4 0.31"/></geometry>
      </visual>
      <collision name="${prefix}_battery_collision">
        <origin xyz="0 0 0.15" rpy="0 0 0"/>
        <geometry><box size="0.6 0.4 0.31"/></geometry>
      </collision>
      <inertial>
        <origin xyz="0 0 0.15" rpy="0 0 0"/>
        <mass value="23.5"/>
        <inertia ixx="0.50152917" ixy="0" ixz="0" iyy="0.89319583" iyz="0" izz="1.01833333"/>
      </inertial>
    </link>
    <joint name="wamv/${prefix}_battery_joint" type="fixed">
      <origin xyz="${xyz}" rpy="0 0 0"/>
      <parent link="wamv/base_link"/>
      <child link="wamv/${prefix}_battery_link"/>
    </joint>
  </xacro:macro>

  <!-- An outboard engine (15 kg) steering about z at its pivot, with a
       0.5 kg propeller 0.278 m aft and 0.509 m below the pivot. -->
  <xacro:macro name="engine" params="prefix xyz">
    <link name="wamv/${prefix}_engine_link">
      <visual name="${prefix}_engine_head">
        <origin xyz="-0.12 0 0.12" rpy="0 0 0"/>
        <geometry><box size="0.36 0.22 0.3"/></geometry>
      </visual>
      <visual name="${prefix}_engine_leg">
        <origin xyz="-0.2 0 -0.22" rpy="0 0 0"/>
        <geometry><box size="0.12 0.08 0.6"/></geometry>
      </visual>
      <collision name="${prefix}_engine_collision">
        <origin xyz="-0.16 0 -0.24" rpy="0 0 0"/>
        <geometry><box size="0.2 0.15 0.83"/></geometry>
      </collision>
      <inertial>
        <mass value="15"/>
        <inertia ixx="0.889245" ixy="0" ixz="0" iyy="0.911125" iyz="0" izz="0.078125"/>
      </inertial>
    </link>
    <link name="wamv/${prefix}_propeller_link">
      <visual name="${prefix}_propeller_visual">
        <origin xyz="-0.04 0 0" rpy="0 ${pi/2} 0"/>
        <geometry><cylinder length="0.08" radius="0.12"/></geometry>
      </visual>
      <inertial>
        <mass value="0.5"/>
        <inertia ixx="0.008545" ixy="0" ixz="0" iyy="0.008545" iyz="0" izz="0.0144"/>
      </inertial>
    </link>
    <joint name="wamv/${prefix}_chasis_engine_joint" type="revolute">
      <axis xyz="0 0 1"/>
      <limit lower="${-pi}" upper="${pi}" effort="10" velocity="10"/>
      <origin xyz="${xyz}" rpy="0 0 0"/>
      <parent link="wamv/base_link"/>
      <child link="wamv/${prefix}_engine_link"/>
    </joint>
    <joint name="wamv/${prefix}_engine_propeller_joint" type="continuous">
      <axis xyz="1 0 0"/>
      <origin xyz="-0.278156 0 -0.509371" rpy="0 0 0"/>
      <parent link="wamv/${prefix}_engine_link"/>
      <child link="wamv/${prefix}_propeller_link"/>
    </joint>
  </xacro:macro>

  <!-- VRX 1 thrust plugin entry for one engine. -->
  <xacro:macro name="thruster_entry" params="name">
    <thruster>
      <linkName>wamv/${name}_propeller_link</linkName>
      <propJointName>wamv/${name}_engine_propeller_joint</propJointName>
      <engineJointName>wamv/${name}_chasis_engine_joint</engineJointName>
      <cmdTopic>thrusters/${name}_thrust_cmd</cmdTopic>
      <angleTopic>thrusters/${name}_thrust_angle</angleTopic>
      <enableAngle>true</enableAngle>
      <mappingType>1</mappingType>
      <maxCmd>1.0</maxCmd>
      <maxForceFwd>250.0</maxForceFwd>
      <maxForceRev>-100.0</maxForceRev>
      <maxAngle>${pi/2}</maxAngle>
    </thruster>
  </xacro:macro>

  <!-- A gz-sensors Gaussian noise block (VRX 2's IMU values are passed in). -->
  <xacro:macro name="gaussian_noise" params="stddev bias_mean bias_stddev dynamic_bias_stddev correlation_time precision">
    <noise type="gaussian">
      <mean>0</mean>
      <stddev>${stddev}</stddev>
      <bias_mean>${bias_mean}</bias_mean>
      <bias_stddev>${bias_stddev}</bias_stddev>
      <dynamic_bias_stddev>${dynamic_bias_stddev}</dynamic_bias_stddev>
      <dynamic_bias_correlation_time>${correlation_time}</dynamic_bias_correlation_time>
      <precision>${precision}</precision>
    </noise>
  </xacro:macro>

  <!-- The same noise block on x, y and z of an IMU channel. -->
  <xacro:macro name="imu_channel" params="channel stddev bias_mean bias_stddev dynamic_bias_stddev correlation_time precision">
    <xacro:element xacro:name="${channel}">
      <x><xacro:gaussian_noise stddev="${stddev}" bias_mean="${bias_mean}" bias_stddev="${bias_stddev}" dynamic_bias_stddev="${dynamic_bias_stddev}" correlation_time="${correlation_time}" precision="${precision}"/></x>
      <y><xacro:gaussian_noise stddev="${stddev}" bias_mean="${bias_mean}" bias_stddev="${bias_stddev}" dynamic_bias_stddev="${dynamic_bias_stddev}" correlation_time="${correlation_time}" precision="${precision}"/></y>
      <z><xacro:gaussian_noise stddev="${stddev}" bias_mean="${bias_mean}" bias_stddev="${bias_stddev}" dynamic_bias_stddev="${dynamic_bias_stddev}" correlation_time="${correlation_time}" precision="${precision}"/></z>
    </xacro:element>
  </xacro:macro>
</robot>
