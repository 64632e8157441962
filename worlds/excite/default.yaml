# The default excitation plan of `tracklab excite` (sim/calibrate/plan.hpp): about 3 minutes of
# open-loop (v, w) commands, one per 0.1 s motor report, that excite each part of the firmware
# model `tracklab calibrate` fits. Every segment returns the robot near where it started; the
# whole plan needs 1.9 m x 2.0 m with the robot's body (`excite --space 3x3` checks it). Start
# the robot with free floor ahead of it and to both sides.
name: default
period: 0.1   # s: one command per motor report (ARCOS SipCycle)
segments:
  - {type: rest, duration: 2}                                   # the robot at rest: the baseline
  # Linear steps out and back at three amplitudes: latency, trans_accel/decel, the wheel loop.
  - {name: v step 0.1, type: step, v: 0.1, hold: 2, rest: 1.5}
  - {name: v step 0.3, type: step, v: 0.3, hold: 2.5, rest: 1.5}
  - {name: v step 0.5, type: step, v: 0.5, hold: 2, rest: 2}
  # Turns in place both ways (each step turns, then turns back): rot_latency, rot_accel/decel.
  - {name: w step 0.5, type: step, w: 0.5, hold: 2, rest: 1}
  - {name: w step -1.2, type: step, w: -1.2, hold: 1.5, rest: 1}
  # Ramps slower than the acceleration limits: the wheel loop's tracking lag alone.
  - {name: v ramp 0.4, type: ramp, v: 0.4, rise: 2, rest: 1}
  - {name: w ramp 1.0, type: ramp, w: 1.0, rise: 1.5, rest: 1}
  # Arcs (v and w together), driven out and retraced.
  - {name: arc left, type: arc, v: 0.25, w: 0.5, hold: 4, rest: 1}
  - {name: arc right, type: arc, v: 0.2, w: -0.8, hold: 3, rest: 1}
  # Stop-and-go: the profile's accelerations and decelerations, again and again.
  - {name: v stop-and-go, type: stop_and_go, v: 0.4, go: 1.0, stop: 1.0, repeat: 3}
  - {name: w stop-and-go, type: stop_and_go, w: 1.5, go: 1.0, stop: 1.0, repeat: 2}
  # Slow chirps, 0.1 to 1 Hz, each swept and then swept negated (so the robot comes back): the
  # latencies' phase lag across the band.
  - {name: v chirp, type: chirp, v: 0.15, f0: 0.1, f1: 1.0, duration: 15}
  - {name: w chirp, type: chirp, w: 0.8, f0: 0.1, f1: 1.0, duration: 12}
  # UMBmark: the 0.7 m square both ways (wheel radius and track errors show as opposite drifts).
  - {name: square ccw, type: square, side: 0.7, v: 0.3, w: 0.6, direction: ccw}
  - {name: square cw, type: square, side: 0.7, v: 0.3, w: 0.6, direction: cw}
  - {type: rest, duration: 2}                                   # settled before the stop
