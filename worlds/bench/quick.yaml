# A small suite for trying `tracklab bench` and for the tests: the paper's square from the start
# point and from a start offset, 8 robots each, 15 s per run (past the first corner at 13.3 s).
#   tracklab bench --suite worlds/bench/quick.yaml --controllers lacr,pi --out out/quick
suite: quick
version: 1
defaults:
  config: ../paper-square.yaml
  # 8 paired runs: the fewest for which the exact two-sided Wilcoxon p (2 / 2^8) stays under
  # 5 % after Holm's correction over the two tasks.
  samples: 8
  set: [duration=15]
  # Robot-to-robot spread that shows on a straight line too (friction alone would not: the
  # tyres do not slip there): the body's mass and the host link's latencies.
  random:
    robot.mass_scale: "normal(1,0.03)"
    robot.firmware.trans_latency: "uniform(0.03,0.08)"
    robot.firmware.rot_latency: "uniform(0.2,0.26)"
    world.floor_friction: "uniform(0.5,1)"
tasks:
  - name: square
  - name: offset
    random:
      initial_offset.y: "uniform(0.1,0.3)"
      initial_offset.theta: "uniform(-0.3,0.3)"
