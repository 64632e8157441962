# Pioneer 3-DX robot profile. All values SI (m, rad, s, V, A, N m); every key is required and
# unknown keys are rejected (sim/profile.cpp). Sources: shared/docs/pioneer3dx.md ("p3dx doc"),
# shared/docs/arcos-protocol.md ("ARCOS doc"), and the paper's section 4.1 ("paper").

urdf: pioneer3dx.urdf               # resolved against this file's folder
left_wheel_joint: left_wheel_joint  # continuous joint of the left drive wheel in the URDF
right_wheel_joint: right_wheel_joint

# One DC motor + gearbox per drive wheel (Pittman GM9236-class, 12 V winding).
motor:
  battery_voltage: 12.0     # V; the P3-DX runs on 12 V sealed lead-acid packs (p3dx doc)
  resistance: 0.71          # ohm; armature resistance of a 12 V 9236-frame winding (datasheet order)
  torque_constant: 0.0229   # N m/A = V s/rad; with 38.3:1 gives 12 V no-load 13.7 rad/s = 1.33 m/s rim,
                            #   just above the 1.2 m/s wheel limit (p3dx doc, Webots)
  gear_ratio: 38.3          # motor turns per wheel turn; of 19.7 and 38.3 this one matches ARCOS
                            #   TicksMM ~128 (500 x 4 x 38.3 / (pi 195 mm) = 125) and the 1.2 m/s top
  gear_efficiency: 0.73     # 3-stage spur gearbox, typical for the GM9236 38.3:1 head
  current_limit: 4.0        # A; drive limit: 2.6 N m at the wheel, ~5 m/s^2 for 9 kg, far above profile
  rotor_inertia: 7.1e-6     # kg m^2 at the motor shaft (9236-frame datasheet order); x38.3^2 at wheel
  viscous_friction: 0.002   # N m s/rad at the wheel; gearbox and bearing drag, small next to back-EMF

# The microcontroller (ARCOS) as sim/firmware.hpp models it.
firmware:
  wheel_radius_left: 0.0975   # m; 195 mm wheels (p3dx doc). Beliefs: set != URDF for odometry error
  wheel_radius_right: 0.0975  # m
  wheel_separation: 0.33      # m; geometric track, Webots hinges at y = +-0.165 (p3dx doc)
  encoder_ticks_per_rev: 76600  # ticks per wheel turn: 500-line encoder x 4 (quadrature) x 38.3

  servo_rate: 200.0           # Hz; 5 ms motor-control cycle, >> the ~15 Hz wheel loop it closes
  kp: 4.0                     # duty per m/s of rim-speed error; loop crossover ~ 5 x the motor's
                              #   open-loop bandwidth (1.33 m/s per unit duty)
  ki: 40.0                    # duty per m; PI zero at 10 rad/s, removes the back-EMF steady error
  kd: 0.0                     # duty per m/s^2; unused: encoder-difference speed is too coarse at 5 ms
  max_duty: 1.0               # PWM full scale (CONFIG PwmMax)

  trans_accel: 0.3            # m/s^2; ARCOS/MobileSim default TransAccel 300 mm/s^2 (p3dx doc);
                              #   a 0.3 m/s step ramps in 1 s; the two-point reading of a ramp of
                              #   length T is tau = 0.52 T: the paper's 0.5 s
  trans_decel: 0.3            # m/s^2; TransDecel 300 mm/s^2 (ARCOS doc)
  rot_accel: 1.7453292519943295  # rad/s^2 = 100 deg/s^2, RotAccel default (p3dx doc); a 0.5 rad/s
                                 #   step ramps in 0.29 s, read (0.52 T) as the paper's 0.15 s
  rot_decel: 1.7453292519943295  # rad/s^2 = 100 deg/s^2, RotDecel default (ARCOS doc)
  trans_vel_max: 1.0          # m/s; SETV default, MobileSim TransVelMax 1000 mm/s (ARCOS doc)
  rot_vel_max: 1.7453292519943295  # rad/s = 100 deg/s; MobileSim RotVelMax (ARCOS doc)
  trans_vel_top: 1.2          # m/s; absolute top: the wheel limit 1.2 m/s (p3dx doc) this motor holds
  rot_vel_top: 5.235987755982989  # rad/s = 300 deg/s; lower end of ARCOS RotVelTop (p3dx doc)

  trans_latency: 0.05         # s; host link + command parsing, set so the two-point t0 is the paper's
                              #   0.22 s: 0.05 + 0.05 (half the report window) + 0.02 (wheel loop
                              #   lag) + 0.11 T (a ramp's apparent dead time, T = 1 s)
  rot_latency: 0.23           # s; likewise for t0_w = 0.32 s: 0.23 + 0.05 + 0.02 + 0.11 x 0.29 s
                              # Check (tests/sim/sim_physics_identify_test.cpp, two-point fit on the
                              #   Bullet robot): linear k 1.00, tau 0.52, t0 0.22 s; angular k 1.00,
                              #   tau 0.16, t0 0.31 s against the paper's 0.5/0.22 and 0.15/0.32.
  report_period: 0.1          # s; SIP cycle 100 ms (ARCOS doc SipCycle)
  watchdog_timeout: 2.0       # s; ARCOS Watchdog ~2000 ms (ARCOS doc)

  stall_duty: 0.95            # fraction of full PWM counted as pushing hard (StallVal analogue)
  stall_time: 0.5             # s pushing hard without turning before the stall flag (StallCount)
  stall_speed: 0.01           # m/s rim; slower than this a pushed wheel counts as not turning

# The robot's reduced-order models (controllers read these); the paper's identified values.
models:
  linear: {k: 1.0, tau: 0.5, t0: 0.22}    # G_v = e^(-0.22 s)/(0.5 s + 1), 1, s, s (paper)
  angular: {k: 1.0, tau: 0.15, t0: 0.32}  # G_w = e^(-0.32 s)/(0.15 s + 1), 1, s, s (paper)

# How the robot is simulated (sim/physics/sim_robot.cpp). Chosen by measurement with
# bench_physics_accuracy (every figure the physics tests assert, next to its tolerance, and the
# cost per simulated second): 400 Hz, caster friction as torques and box friction pass every one
# of them (drift 0.01 mm over 10 m, turn rate 0.00 %, slip 0.68 / 0.00, FOPDT as at 1 kHz) at
# about 3x less CPU than the old 1 kHz / cone / joint-motor setup. Buy accuracy back with rate
# 1000, caster_friction motor, friction cone, solver_iterations 20; robot.physics.* overrides set
# the numbers.
physics:
  rate: 400.0                 # Hz; two physics steps per 5 ms servo tick. 200 Hz (one per tick,
                              #   the slowest the firmware allows) passes every physics figure and
                              #   the lockstep row-for-row match, 1.4x cheaper, but lacr's closed
                              #   loop then carries the protocol's rounding farther: the lockstep
                              #   square's e_w leaves the direct run's by 2.5x the spread of
                              #   half-quantum perturbations (tests/cli/cli_arcos_test.cpp allows
                              #   2x). 1000 divides too; 500 runs each servo tick at the end of its
                              #   step, which biases the wheel loop (106 mm of drift over 10 m);
                              #   333 is refused (0.1 s would be 33.3 steps)
  solver_iterations: 10       # sweeps per step; 5 still passes at 400 Hz with box friction, and
                              #   fails at 1 kHz with the cone (drift 22 mm)
  solver_residual: 0.0        # stop sweeping early below this squared residual; 0: all sweeps
                              #   (1e-8 saves ~3 % at 1 kHz: not worth the changed figures)
  contact_threshold: 0.0      # m; contact points farther from the floor get no solver rows;
                              #   0: every point (Bullet's way). A rolling tyre leaves old points
                              #   in its manifold: at 200 Hz the caster wheel carries up to 3, and
                              #   1e-5 m drops them (one point per wheel, a third less CPU). Not
                              #   the default: under a payload the sinking tyres' old points carry
                              #   load (12-20 kg on the top plate: truth ISE e_x 13-18x, 1 m of
                              #   odometry error on the square), and it moves lacr's e_w 13 %
  wheel_contact: cylinder     # cylinder | sphere: the same single point per round tyre on this
                              #   floor; collision is ~3 % of the cost, so sphere saves nothing
  friction: box               # box (two directions, solved apart) | cone (together) | single;
                              #   box: drift 0.01 mm against the cone's 4.4 mm at 400 Hz; single
                              #   lets a rolling tyre slide sideways (drift 56 m)
  caster_friction: torque     # torque (explicit Coulomb torque) | motor (a joint-motor row per
                              #   caster joint); torque: 15 % less CPU at 1 kHz, figures unchanged
