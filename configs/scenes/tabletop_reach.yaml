# A reach task from the robot's current configuration: the tool, pointing down above the table,
# reaches down between the crate and the stack of boxes (the tabletop scene's obstacles).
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
  # the tool at (0.45, 0.25, 0.5) pointing down, gc (1, 1, 1), arm angle 0.5 rad
  start: {q: [-0.2299, 0.5149, 1.0449, 1.5727, -0.4553, 1.3193, -2.2675]}
  goal: {xyz: [0.4, -0.25, 0.12], rpy: [3.141592653589793, 0, 0]}
planner:
  time_limit: 5.0
  algorithm: RRTConnect
  seed: 0
