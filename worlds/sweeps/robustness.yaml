# Robustness of lacr, lacr-kinematic and pi on the paper's square over robot-to-robot variation:
# every controller meets the same 50 random robots (common random numbers), so the
# per-controller distributions in summary.csv compare like with like.
#   tracklab sweep --spec worlds/sweeps/robustness.yaml --out out/robustness
config: ../paper-square.yaml
controllers: [lacr, lacr-kinematic, pi]
samples: 50
seed: 1
random:
  # What the firmware believes of each tyre against the URDF's true 97.5 mm: +-0.5 % (1 sigma)
  # of wear and pressure, independently per side, so odometry drifts in length and heading.
  robot.firmware.wheel_radius_left: "normal(0.0975,0.0005)"
  robot.firmware.wheel_radius_right: "normal(0.0975,0.0005)"
  # A payload on the top plate, up to 5 kg (the P3-DX carries 17 kg), anywhere along it.
  robot.payload.mass: "uniform(0,5)"
  robot.payload.x: "uniform(-0.25,0.15)"
  # Lead-acid pack from nearly flat to freshly charged (12 V nominal).
  robot.motor.battery_voltage: "uniform(11,13)"
  # Floor: from polished concrete to carpet (Coulomb, tyre-floor).
  world.floor_friction: "uniform(0.4,1)"
  # Host link and firmware latencies around the profile's 0.05 s and 0.23 s.
  robot.firmware.trans_latency: "uniform(0.03,0.08)"
  robot.firmware.rot_latency: "uniform(0.2,0.26)"
  # Robot-to-robot spread of the body itself.
  robot.mass_scale: "normal(1,0.03)"
set:
  - robot.payload.z=0.14  # the top plate, 0.2375 m above the floor, is 0.14 m above the axle
keep: failed
