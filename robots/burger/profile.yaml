# TurtleBot3 Burger-class robot profile (burger.urdf beside it). All values SI (m, rad, s, V, A,
# N m); every key is required and unknown keys are rejected (sim/robot/profile.cpp). Sources: the
# ROBOTIS e-manual's TurtleBot3 specifications ("TB3 spec": max 0.22 m/s and 2.84 rad/s, 66 mm
# wheels, 160 mm track, 11.1 V LiPo) and the Dynamixel XL430-W250 datasheet ("XL430": 12 V,
# 258.5:1 gear, stall 1.5 N m at 1.4 A, no load 61 rpm, 4096-count absolute encoder).

urdf: burger.urdf
left_wheel_joint: wheel_left_joint   # continuous joints of the drive wheels in the URDF
right_wheel_joint: wheel_right_joint

# The ball caster slides: the URDF's gazebo mu 0.1 is kept; this block could change it (it wins).
contact:
  caster_back_link: {friction: 0.1, restitution: 0.0}

# One XL430-W250 per wheel, as a DC motor + gearbox (its numbers at the wheel, XL430).
motor:
  battery_voltage: 12.0     # V; the XL430's rated voltage (the Burger's 11.1 V pack, charged)
  resistance: 8.57          # ohm; 12 V / 1.4 A stall current (XL430)
  torque_constant: 0.00727  # N m/A; no load 61 rpm = 6.39 rad/s at the wheel: V / (kt G) (XL430)
  gear_ratio: 258.5         # motor turns per wheel turn (XL430)
  gear_efficiency: 0.57     # stall 1.5 N m = kt G eff x 1.4 A (XL430)
  current_limit: 1.4        # A; the stall current: the servo limits no lower (XL430)
  rotor_inertia: 5.0e-8     # kg m^2 at the motor shaft: a 12 mm cored motor's order (x 258.5^2
                            #   = 3.3e-3 at the wheel, the servo's main inertia)
  viscous_friction: 0.002   # N m s/rad at the wheel; gear drag, small next to back-EMF (1.9 V s/rad)

# The servos' velocity loops and the board's profile generator.
firmware:
  wheel_radius_left: 0.033    # m; 66 mm wheels (TB3 spec)
  wheel_radius_right: 0.033   # m
  wheel_separation: 0.160     # m; track (TB3 spec)
  encoder_ticks_per_rev: 4096 # ticks per wheel turn: the XL430's 12-bit output encoder

  servo_rate: 100.0           # Hz; 10 ms wheel loop. The 4096-count output encoder resolves rim
                              #   speed to 0.005 m/s per tick per 10 ms; at 200 Hz and kp 25 the
                              #   count noise became a limit cycle and the robot made 87 % of the
                              #   commanded speed (measured with identify)
  kp: 10.0                    # duty per m/s: 1 duty drives the rim at 0.21 m/s no-load, a loop
                              #   gain of 2.1; 15 at 50 Hz already oscillates (the wheel's own
                              #   time constant, J R / (kt G)^2 / eff, is only 17 ms)
  ki: 100.0                   # duty per m; PI zero at 10 rad/s as on the Pioneer
  kd: 0.0                     # duty per m/s^2; unused
  max_duty: 1.0

  trans_accel: 0.5            # m/s^2; a 0.1 m/s step ramps in 0.2 s
  trans_decel: 0.5            # m/s^2
  rot_accel: 3.0              # rad/s^2
  rot_decel: 3.0              # rad/s^2
  trans_vel_max: 0.18         # m/s; settable maximum below the top
  rot_vel_max: 2.0            # rad/s
  trans_vel_top: 0.19         # m/s; TB3 spec says 0.22, but the XL430 reaches 0.21 m/s rim speed
                              #   only unloaded at 12 V: 0.19 keeps the wheel loop 10 % headroom
  rot_vel_top: 2.3            # rad/s; 2.84 in TB3 spec; 2.3 x 0.08 m = 0.18 m/s at each rim

  trans_latency: 0.02         # s; host link to the board (serial, a few ms) and one servo cycle
  rot_latency: 0.02           # s
  report_period: 0.1          # s; odometry to the controller every 0.1 s (the scenarios' T)
  watchdog_timeout: 2.0       # s

  stall_duty: 0.95
  stall_time: 0.5             # s
  stall_speed: 0.005          # m/s rim

# Reduced-order models the controllers read: `tracklab identify --profile robots/burger/profile.yaml
# --v-step 0.1 --w-step 1.0` (two-point reading) on this robot gave k 1.000, tau 0.135 s, t0 0.087 s
# (linear) and k 0.998, tau 0.190 s, t0 0.115 s (angular).
models:
  linear: {k: 1.0, tau: 0.135, t0: 0.087}
  angular: {k: 1.0, tau: 0.19, t0: 0.115}
