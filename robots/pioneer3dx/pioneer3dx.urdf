<?xml version="1.0"?>
<!--
  Pioneer 3-DX, written for tracklab from the numbers in shared/docs/pioneer3dx.md ("p3dx doc").
  Frames: base_link at the drive-axle centre, x forward, y left, z up; the floor is at z = -0.0975
  (the drive wheel radius). Total mass 9.0 kg: body 8.0, drive wheels 0.4 each, caster 0.1 + 0.1.

  Inertias are computed by hand about each link's centre of mass:
    box a x b x c, mass m:     Ixx = m (b^2 + c^2) / 12, Iyy = m (a^2 + c^2) / 12, Izz = m (a^2 + b^2) / 12
    cylinder radius r, length h, mass m, axis along the link's y:
                               Iyy = m r^2 / 2,  Ixx = Izz = m (3 r^2 + h^2) / 12
  body:         8.0 kg box 0.455 x 0.26 x 0.18  -> 0.066667, 0.159617, 0.183083 kg m^2
  drive wheel:  0.4 kg cylinder r 0.0975, h 0.047 -> Iyy 0.00190125, Ixx = Izz 0.00102426
  caster swivel: 0.1 kg box 0.05 x 0.04 x 0.03  -> 2.0833e-5, 2.8333e-5, 3.4167e-5
  caster wheel:  0.1 kg cylinder r 0.0375, h 0.03 -> Iyy 7.03125e-5, Ixx = Izz 4.265625e-5
  The motors' rotor inertia (reflected through the gearbox) is not in the wheel inertials: the
  simulator adds it from the robot profile's motor constants, so it is not counted twice.

  Body centre of mass (-0.06, 0, 0.06) from the axle centre (p3dx doc, Webots); the inertia is that of
  a uniform box of the chassis' size about it (the real mass distribution is not published).
  Envelope: chassis box 0.455 long centred 45.5 mm behind the axle (the rotation centre is ~45 mm
  forward of the footprint centre); bumpers bring it to front 0.210 / rear 0.301 m (p3dx doc, ARIA);
  top plate at 0.235 m above the floor (~0.237 m, MobileSim). The top plate is visual only: its
  overhang beyond the chassis box is 15 mm, and every collider costs a contact test each step.
  Caster: swivel at x = -0.185 (p3dx doc); its wheel axle 26 mm behind and 16 mm below the swivel,
  radius 0.0375 m. The swivel height is set (z = -0.044) so the caster touches the floor when the
  body is level: the public URDFs' 0.055 m above their base frame leaves a 1.5 mm gap here.
-->
<robot name="pioneer3dx">
  <material name="pioneer_red"><color rgba="0.72 0.06 0.04 1"/></material>
  <material name="tyre_black"><color rgba="0.05 0.05 0.05 1"/></material>
  <material name="plate_black"><color rgba="0.12 0.12 0.12 1"/></material>
  <material name="bumper_grey"><color rgba="0.25 0.25 0.25 1"/></material>
  <material name="hub_grey"><color rgba="0.6 0.6 0.6 1"/></material>

  <link name="base_link">
    <inertial>
      <origin xyz="-0.06 0 0.06" rpy="0 0 0"/>
      <mass value="8.0"/>
      <inertia ixx="0.066667" ixy="0" ixz="0" iyy="0.159617" iyz="0" izz="0.183083"/>
    </inertial>
    <visual name="chassis">
      <origin xyz="-0.0455 0 0.0425" rpy="0 0 0"/>
      <geometry><box size="0.455 0.26 0.18"/></geometry>
      <material name="pioneer_red"/>
    </visual>
    <visual name="top_plate">
      <origin xyz="-0.0455 0 0.135" rpy="0 0 0"/>
      <geometry><box size="0.485 0.30 0.005"/></geometry>
      <material name="plate_black"/>
    </visual>
    <visual name="front_bumper">
      <origin xyz="0.196 0 0.0" rpy="0 0 0"/>
      <geometry><box size="0.028 0.30 0.06"/></geometry>
      <material name="bumper_grey"/>
    </visual>
    <visual name="rear_bumper">
      <origin xyz="-0.287 0 0.0" rpy="0 0 0"/>
      <geometry><box size="0.028 0.30 0.06"/></geometry>
      <material name="bumper_grey"/>
    </visual>
    <collision name="chassis">
      <origin xyz="-0.0455 0 0.0425" rpy="0 0 0"/>
      <geometry><box size="0.455 0.26 0.18"/></geometry>
    </collision>
    <collision name="front_bumper">
      <origin xyz="0.196 0 0.0" rpy="0 0 0"/>
      <geometry><box size="0.028 0.30 0.06"/></geometry>
    </collision>
    <collision name="rear_bumper">
      <origin xyz="-0.287 0 0.0" rpy="0 0 0"/>
      <geometry><box size="0.028 0.30 0.06"/></geometry>
    </collision>
  </link>

  <!-- Drive wheels: hinges at y = +-0.165 (track 0.33 m, p3dx doc), axis +y so + is forward. -->
  <joint name="left_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="left_wheel"/>
    <origin xyz="0 0.165 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="left_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.00102426" ixy="0" ixz="0" iyy="0.00190125" iyz="0" izz="0.00102426"/>
    </inertial>
    <visual name="tyre">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0975" length="0.047"/></geometry>
      <material name="tyre_black"/>
    </visual>
    <visual name="hub">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.055" length="0.049"/></geometry>
      <material name="hub_grey"/>
    </visual>
    <collision name="tyre">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0975" length="0.047"/></geometry>
    </collision>
  </link>

  <joint name="right_wheel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="right_wheel"/>
    <origin xyz="0 -0.165 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="right_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.00102426" ixy="0" ixz="0" iyy="0.00190125" iyz="0" izz="0.00102426"/>
    </inertial>
    <visual name="tyre">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0975" length="0.047"/></geometry>
      <material name="tyre_black"/>
    </visual>
    <visual name="hub">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.055" length="0.049"/></geometry>
      <material name="hub_grey"/>
    </visual>
    <collision name="tyre">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0975" length="0.047"/></geometry>
    </collision>
  </link>

  <!-- Caster: the swivel turns freely about z; friction of both caster joints comes from the
       simulator's options (dynamics/friction here is the default it starts from). -->
  <joint name="caster_swivel_joint" type="continuous">
    <parent link="base_link"/>
    <child link="caster_swivel"/>
    <origin xyz="-0.185 0 -0.044" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0" friction="0.01"/>
  </joint>
  <link name="caster_swivel">
    <inertial>
      <origin xyz="-0.013 0 -0.008" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="2.0833e-05" ixy="0" ixz="0" iyy="2.8333e-05" iyz="0" izz="3.4167e-05"/>
    </inertial>
    <visual name="fork">
      <origin xyz="-0.013 0 -0.008" rpy="0 0 0"/>
      <geometry><box size="0.05 0.04 0.03"/></geometry>
      <material name="hub_grey"/>
    </visual>
    <!-- No collision: the fork sits under the chassis, 30 mm above the floor, behind the caster
         wheel; anything it could touch, the bumper or the wheel meets first. -->
  </link>

  <joint name="caster_wheel_joint" type="continuous">
    <parent link="caster_swivel"/>
    <child link="caster_wheel"/>
    <origin xyz="-0.026 0 -0.016" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <dynamics damping="0" friction="0.005"/>
  </joint>
  <link name="caster_wheel">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="4.265625e-05" ixy="0" ixz="0" iyy="7.03125e-05" iyz="0" izz="4.265625e-05"/>
    </inertial>
    <visual name="tyre">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0375" length="0.03"/></geometry>
      <material name="tyre_black"/>
    </visual>
    <collision name="tyre">
      <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.0375" length="0.03"/></geometry>
    </collision>
  </link>
</robot>
