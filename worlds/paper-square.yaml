# The paper's square (Guevara et al. 2019, sections 4.2 and 4.3.1): side 4 m at 0.3 m/s,
# T = 0.1 s, the controller sees the robot's odometry, the robot starts on the first reference
# point. Controller parameters not given here take the plugin's defaults.
robot:
  urdf: ../robots/pioneer3dx/pioneer3dx.urdf
  profile: ../robots/pioneer3dx/profile.yaml
world:
  floor_friction: 0.8
trajectory:
  name: square
  size: 4.0
  speed: 0.3
controller:
  name: lacr
T: 0.1
pose_source: odometry
backend: sim
