# An 8 x 6 m office as an ARIA 2D-Map (worlds/aria-office.map, MobileSim's format): its LINES
# are 0.5 m walls, its DATA points 5 cm posts (a scanned table edge, a pillar). The robot starts
# at the origin, heading +x. `tracklab serve --world worlds/aria-office.yaml` serves it to ARIA
# programs; `tracklab run --config worlds/aria-office.yaml` runs a controller in it: the 2 m
# square's first side runs into the wall that starts at (1.5, 0), a valid experiment whose
# contacts the log's contact column and metrics.json's collisions count.
robot:
  urdf: ../robots/pioneer3dx/pioneer3dx.urdf
  profile: ../robots/pioneer3dx/profile.yaml
world:
  floor_friction: 0.8
  map: aria-office.map
  map_wall_height: 0.5
  map_post_size: 0.05
trajectory:
  name: square
  size: 2.0
  speed: 0.3
controller:
  name: lacr
T: 0.1
backend: sim
