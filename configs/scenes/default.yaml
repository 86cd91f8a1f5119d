# Packaged default scene: the tool traces an ellipse in a vertical plane in front of the arm,
# pointing down, between a post and a ball; a table lies below. Feasible for at least one
# configuration along the whole path (planned in tests/app/test_plan.py with every packaged
# path scene).
robot:
  urdf: iiwa14
  tip: iiwa_link_ee
  base: {xyz: [0, 0, 0], rpy: [0, 0, 0]}
  margin: 0.02
obstacles:
  - {name: table, type: box, size: [0.8, 1.0, 0.04], pose: {xyz: [0.75, 0, 0.0]}}
  - {name: post, type: cylinder, radius: 0.05, length: 0.9, pose: {xyz: [0.3, -0.3, 0.45]}}
  - {name: ball, type: sphere, radius: 0.1, pose: {xyz: [0.25, 0.28, 0.8]}}
task:
  path:
    type: ellipse
    center: [0.55, 0.0, 0.5]
    axes: [[0, 0.2, 0], [0, 0, 0.15]]
    angles: [-3.141592653589793, 3.141592653589793]
    orientation: {rpy: [3.141592653589793, 0, 0]}
planner:
  time_limit: 5.0
  algorithm: RRTConnect
  seed: 0
limits:
  velocity_scale: 1.0
  acceleration: [8.57, 8.57, 8.74, 11.36, 12.23, 15.72, 15.72]
