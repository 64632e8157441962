# The paper's circle (Guevara et al. 2019, section 4.3.2): radius 4 m at 0.3 m/s, T = 0.1 s,
# odometry as the controller's pose, starting on the first reference point. Duration defaults to
# one lap (2 pi 4 / 0.3 = 83.8 s).
robot:
  urdf: ../robots/pioneer3dx/pioneer3dx.urdf
  profile: ../robots/pioneer3dx/profile.yaml
world:
  floor_friction: 0.8
trajectory:
  name: circle
  size: 4.0
  speed: 0.3
controller:
  name: lacr
T: 0.1
pose_source: odometry
backend: sim
