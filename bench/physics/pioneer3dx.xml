<!--
  The Pioneer 3-DX for MuJoCo (bench_physics_accuracy's comparison), written from the same numbers
  as robots/pioneer3dx/pioneer3dx.urdf: frames, masses, inertias, colliders, caster joint friction.
  The drive joints' armature is the motor rotor reflected through the gearbox
  (robots/pioneer3dx/profile.yaml: 7.1e-6 kg m^2 x 38.3^2 = 0.0104 kg m^2), which the Bullet robot
  adds the same way. The wheels are driven by the bench's own motor and firmware models through
  qfrc_applied, as in Bullet. The floor's friction is the one coefficient the contacts use (MuJoCo
  takes the larger of the two geoms', so the robot's are tiny). Everything else is MuJoCo's
  default (soft contacts, solref 0.02, pyramidal cone, Newton solver), as the issue compares it.
-->
<mujoco model="pioneer3dx">
  <compiler angle="radian"/>
  <option timestep="0.001" gravity="0 0 -9.81"/>
  <default>
    <geom friction="0.001 0.0001 0.0001" condim="3"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 1" friction="0.9 0.0001 0.0001"/>
    <body name="base_link" pos="0 0 0.0975">
      <freejoint name="root"/>
      <inertial pos="-0.06 0 0.06" mass="8.0" diaginertia="0.066667 0.159617 0.183083"/>
      <geom name="chassis" type="box" pos="-0.0455 0 0.0425" size="0.2275 0.13 0.09"/>
      <geom name="front_bumper" type="box" pos="0.196 0 0" size="0.014 0.15 0.03"/>
      <geom name="rear_bumper" type="box" pos="-0.287 0 0" size="0.014 0.15 0.03"/>
      <body name="left_wheel" pos="0 0.165 0">
        <joint name="left_wheel_joint" type="hinge" axis="0 1 0" armature="0.01041519"/>
        <inertial pos="0 0 0" mass="0.4" diaginertia="0.00102426 0.00190125 0.00102426"/>
        <geom name="left_tyre" type="cylinder" size="0.0975 0.0235" zaxis="0 1 0"/>
      </body>
      <body name="right_wheel" pos="0 -0.165 0">
        <joint name="right_wheel_joint" type="hinge" axis="0 1 0" armature="0.01041519"/>
        <inertial pos="0 0 0" mass="0.4" diaginertia="0.00102426 0.00190125 0.00102426"/>
        <geom name="right_tyre" type="cylinder" size="0.0975 0.0235" zaxis="0 1 0"/>
      </body>
      <body name="caster_swivel" pos="-0.185 0 -0.044">
        <joint name="caster_swivel_joint" type="hinge" axis="0 0 1" frictionloss="0.01"/>
        <inertial pos="-0.013 0 -0.008" mass="0.1" diaginertia="2.0833e-05 2.8333e-05 3.4167e-05"/>
        <body name="caster_wheel" pos="-0.026 0 -0.016">
          <joint name="caster_wheel_joint" type="hinge" axis="0 1 0" frictionloss="0.005"/>
          <inertial pos="0 0 0" mass="0.1" diaginertia="4.265625e-05 7.03125e-05 4.265625e-05"/>
          <!-- A sphere of the caster's radius: MuJoCo 2.2.2's cylinder-plane contact on this thin
               cylinder (r 37.5 mm, 30 mm wide) goes unstable within 0.12 s at 1 ms. -->
          <geom name="caster_tyre" type="sphere" size="0.0375"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
