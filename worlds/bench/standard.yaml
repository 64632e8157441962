# The standard tracking benchmark: every built-in trajectory at slow, paper and fast speeds, then
# the paper's square with a start offset and with robot variation (payload, latency, friction,
# wheel radius, odometry error). Each task is 10 robots (mass, latencies and floor friction
# drawn per sample, then the task's own variation), 30 s each; every controller meets the same
# robots.
#   tracklab bench --controllers lacr,lacr-kinematic,pi --out out/bench
# Change a task and the version goes up: scores are comparable only within one version.
suite: standard
version: 1
defaults:
  config: ../paper-square.yaml
  # 10 paired runs: the exact two-sided Wilcoxon p of a task where every run differs the same
  # way is 2 / 2^10 = 0.002, under 5 % after Holm's correction over the 21 tasks (0.0024).
  samples: 10
  set: [duration=30]
  # Robot-to-robot spread that shows on a straight line too (friction alone would not: the
  # tyres do not slip there): the body's mass and the host link's latencies around the
  # profile's 0.05 s and 0.23 s.
  random:
    robot.mass_scale: "normal(1,0.03)"
    robot.firmware.trans_latency: "uniform(0.03,0.08)"
    robot.firmware.rot_latency: "uniform(0.2,0.26)"
    world.floor_friction: "uniform(0.6,1)"
tasks:
  - name: square-slow
    set: [trajectory.name=square, trajectory.speed=0.15]
  - name: square-paper
    set: [trajectory.name=square, trajectory.speed=0.3]
  - name: square-fast
    set: [trajectory.name=square, trajectory.speed=0.6]
  - name: circle-slow
    set: [trajectory.name=circle, trajectory.speed=0.15]
  - name: circle-paper
    set: [trajectory.name=circle, trajectory.speed=0.3]
  - name: circle-fast
    set: [trajectory.name=circle, trajectory.speed=0.6]
  - name: lemniscate-slow
    set: [trajectory.name=lemniscate, trajectory.speed=0.15]
  - name: lemniscate-paper
    set: [trajectory.name=lemniscate, trajectory.speed=0.3]
  - name: lemniscate-fast
    set: [trajectory.name=lemniscate, trajectory.speed=0.6]
  - name: figure-eight-slow
    set: [trajectory.name=figure-eight, trajectory.speed=0.15]
  - name: figure-eight-paper
    set: [trajectory.name=figure-eight, trajectory.speed=0.3]
  - name: figure-eight-fast
    set: [trajectory.name=figure-eight, trajectory.speed=0.6]
  - name: line-slow
    set: [trajectory.name=line, trajectory.speed=0.15]
  - name: line-paper
    set: [trajectory.name=line, trajectory.speed=0.3]
  - name: line-fast
    set: [trajectory.name=line, trajectory.speed=0.6]
  # The paper's square from a start pose off the reference: the transient.
  - name: start-offset
    random:
      initial_offset.x: "uniform(-0.3,0.3)"
      initial_offset.y: "uniform(-0.3,0.3)"
      initial_offset.theta: "uniform(-0.5,0.5)"
  # Up to 10 kg on the top plate (0.14 m above the axle), anywhere along it.
  - name: payload
    set: [robot.payload.z=0.14]
    random:
      robot.payload.mass: "uniform(0,10)"
      robot.payload.x: "uniform(-0.25,0.15)"
  # A slow host link: two to four times the profile's 0.05 s and up to 0.45 s for turning.
  - name: latency
    random:
      robot.firmware.trans_latency: "uniform(0.1,0.2)"
      robot.firmware.rot_latency: "uniform(0.3,0.45)"
  # A slippery floor (wet tiles, dust) against the default 0.8.
  - name: low-friction
    random:
      world.floor_friction: "uniform(0.2,0.4)"
  # True tyre radius off the URDF's by about 1 % (wear, pressure): the wheels run faster or
  # slower than the firmware believes, both alike.
  - name: wheel-radius
    random:
      robot.wheel_radius_scale: "normal(1,0.01)"
  # Odometry error: the firmware's belief of each tyre's radius off by 0.5 % (1 sigma) per side,
  # so the pose the controller sees drifts in length and in heading.
  - name: odometry
    random:
      robot.firmware.wheel_radius_left: "normal(0.0975,0.0005)"
      robot.firmware.wheel_radius_right: "normal(0.0975,0.0005)"
