# Table-top pick-and-place: the tool, pointing down, moves in a straight line across the table
# over a crate, between a tall lamp post and a stack of boxes close to the arm.
robot:
  urdf: iiwa14
  tip: iiwa_link_ee
  base: {xyz: [0, 0, 0], rpy: [0, 0, 0]}
  margin: 0.02
obstacles:
  - {name: table, type: box, size: [1.0, 1.4, 0.04], pose: {xyz: [0.7, 0, -0.02]}}
  - {name: crate, type: box, size: [0.2, 0.25, 0.16], pose: {xyz: [0.55, 0.0, 0.08]}}
  - {name: lamp, type: cylinder, radius: 0.04, length: 1.0, pose: {xyz: [0.25, 0.42, 0.5]}}
  - {name: boxes, type: box, size: [0.25, 0.2, 0.5], pose: {xyz: [0.2, -0.45, 0.25], rpy: [0, 0, 0.3]}}
  - {name: bottle, type: capsule, radius: 0.035, length: 0.2, pose: {xyz: [0.75, -0.2, 0.135]}}
task:
  path:
    type: line
    from: {xyz: [0.5, -0.35, 0.25], rpy: [3.141592653589793, 0, 0]}
    to: {xyz: [0.5, 0.35, 0.25], rpy: [3.141592653589793, 0, 1.0]}
planner:
  time_limit: 5.0
  algorithm: RRTConnect
  seed: 0
