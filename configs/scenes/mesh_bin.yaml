# A mesh obstacle: the tool, pointing down, reaches into an open bin (configs/scenes/meshes/
# bin.stl: floor and four 15 mm walls, 0.40 x 0.34 x 0.30 m) standing on the floor in front of
# the arm, next to a pillar. The forearm has to stay clear of the bin's rim.
robot:
  urdf: iiwa14
  tip: iiwa_link_ee
  margin: 0.01
obstacles:
  - {name: floor, type: box, size: [1.6, 1.6, 0.04], pose: {xyz: [0.5, 0, -0.05]}}
  - {name: bin, type: mesh, file: meshes/bin.stl, scale: 1.0, pose: {xyz: [0.62, 0.05, -0.03], rpy: [0, 0, 0.2]}}
  - {name: pillar, type: cylinder, radius: 0.06, length: 1.2, pose: {xyz: [0.3, -0.38, 0.6]}}
task:
  path:
    type: line
    from: {xyz: [0.6, 0.05, 0.45], rpy: [3.141592653589793, 0, 0]}
    to: {xyz: [0.62, 0.05, 0.1], rpy: [3.141592653589793, 0, 0.4]}
planner:
  time_limit: 5.0
  algorithm: RRTConnect
  seed: 0
