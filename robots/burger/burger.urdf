<?xml version="1.0"?>
<!--
  A TurtleBot3 Burger-class robot, written for tracklab from the published specifications
  (ROBOTIS e-manual, TurtleBot3 "Specifications"; no file of theirs is copied): two driven
  wheels of 66 mm diameter (radius 0.033 m) on a 160 mm track, a ball caster behind, a body
  138 x 178 x 192 mm (W x L x H), mass about 1 kg, Dynamixel XL430-W250 wheel servos.

  It is laid out as published description packages are, so it walks the same paths:
    - base_footprint is a massless root on the floor under the axle centre, base_link 10 mm above
      it on a fixed joint;
    - the wheel joints turn their child frame with rpy = (-pi/2, 0, 0) on both sides, so the
      axis is z in the wheel frame and +y (left) in the body for both wheels; the simulator reads
      which way each one rolls forward from that geometry;
    - the caster is a fixed sphere, sliding on a gazebo friction of mu 0.1, not rolling;
    - <gazebo reference> blocks give mu1/mu2 (and kp/kd for the caster) as Gazebo classic reads them.

  Inertias by hand about each link's centre of mass:
    body:   0.90 kg box 0.140 x 0.140 x 0.143 -> Ixx = Iyy = m (b^2 + c^2) / 12 = 3.00368e-3,
            Izz = m (a^2 + b^2) / 12 = 2.94e-3 kg m^2; centre 32 mm behind the axle, 70 mm up
            (the battery and boards sit over and behind the wheels).
    wheel:  0.045 kg cylinder r 0.033, h 0.018 about its own z: Izz = m r^2 / 2 = 2.45025e-5,
            Ixx = Iyy = m (3 r^2 + h^2) / 12 = 1.346625e-5 kg m^2.
    caster: 0.010 kg sphere r 0.010: I = 2 m r^2 / 5 = 4.0e-7 kg m^2.
  Total 1.000 kg. The servos' rotor inertia is added by the simulator from the profile's motor.
  Caster 81 mm behind the axle, its ball's bottom on the floor when the body is level.
-->
<robot name="burger">
  <material name="burger_dark"><color rgba="0.15 0.15 0.15 1"/></material>
  <material name="burger_plate"><color rgba="0.25 0.45 0.30 1"/></material>
  <material name="tyre"><color rgba="0.05 0.05 0.05 1"/></material>
  <material name="lds_grey"><color rgba="0.55 0.55 0.6 1"/></material>

  <link name="base_footprint"/>

  <joint name="base_joint" type="fixed">
    <parent link="base_footprint"/>
    <child link="base_link"/>
    <origin xyz="0 0 0.010" rpy="0 0 0"/>
  </joint>

  <link name="base_link">
    <inertial>
      <origin xyz="-0.032 0 0.070" rpy="0 0 0"/>
      <mass value="0.90"/>
      <inertia ixx="3.00368e-3" ixy="0" ixz="0" iyy="3.00368e-3" iyz="0" izz="2.94e-3"/>
    </inertial>
    <visual>
      <origin xyz="-0.032 0 0.070" rpy="0 0 0"/>
      <geometry><box size="0.140 0.140 0.143"/></geometry>
      <material name="burger_plate"/>
    </visual>
    <visual>
      <origin xyz="-0.032 0 0.160" rpy="0 0 0"/>
      <geometry><cylinder radius="0.035" length="0.040"/></geometry>
      <material name="lds_grey"/>
    </visual>
    <collision>
      <origin xyz="-0.032 0 0.070" rpy="0 0 0"/>
      <geometry><box size="0.140 0.140 0.143"/></geometry>
    </collision>
  </link>

  <joint name="wheel_left_joint" type="continuous">
    <parent link="base_link"/>
    <child link="wheel_left_link"/>
    <origin xyz="0 0.080 0.023" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <link name="wheel_left_link">
    <inertial>
      <mass value="0.045"/>
      <inertia ixx="1.346625e-5" ixy="0" ixz="0" iyy="1.346625e-5" iyz="0" izz="2.45025e-5"/>
    </inertial>
    <visual>
      <geometry><cylinder radius="0.033" length="0.018"/></geometry>
      <material name="tyre"/>
    </visual>
    <collision>
      <geometry><cylinder radius="0.033" length="0.018"/></geometry>
    </collision>
  </link>

  <joint name="wheel_right_joint" type="continuous">
    <parent link="base_link"/>
    <child link="wheel_right_link"/>
    <origin xyz="0 -0.080 0.023" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <link name="wheel_right_link">
    <inertial>
      <mass value="0.045"/>
      <inertia ixx="1.346625e-5" ixy="0" ixz="0" iyy="1.346625e-5" iyz="0" izz="2.45025e-5"/>
    </inertial>
    <visual>
      <geometry><cylinder radius="0.033" length="0.018"/></geometry>
      <material name="tyre"/>
    </visual>
    <collision>
      <geometry><cylinder radius="0.033" length="0.018"/></geometry>
    </collision>
  </link>

  <joint name="caster_back_joint" type="fixed">
    <parent link="base_link"/>
    <child link="caster_back_link"/>
    <origin xyz="-0.081 0 0.0" rpy="0 0 0"/>
  </joint>

  <link name="caster_back_link">
    <inertial>
      <mass value="0.010"/>
      <inertia ixx="4.0e-7" ixy="0" ixz="0" iyy="4.0e-7" iyz="0" izz="4.0e-7"/>
    </inertial>
    <visual>
      <geometry><sphere radius="0.010"/></geometry>
      <material name="burger_dark"/>
    </visual>
    <collision>
      <geometry><sphere radius="0.010"/></geometry>
    </collision>
  </link>

  <!-- Gazebo classic's contact parameters: rubber tyres grip (mu 1, Gazebo's default), the
       ball caster slides (mu 0.1) on a stiff, damped contact. -->
  <gazebo reference="wheel_left_link">
    <mu1>1.0</mu1>
    <mu2>1.0</mu2>
  </gazebo>
  <gazebo reference="wheel_right_link">
    <mu1>1.0</mu1>
    <mu2>1.0</mu2>
  </gazebo>
  <gazebo reference="caster_back_link">
    <mu1>0.1</mu1>
    <mu2>0.1</mu2>
    <kp>1000000.0</kp>
    <kd>100.0</kd>
  </gazebo>
</robot>
