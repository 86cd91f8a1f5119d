# Narrow passage: the tool, pointing forward (+x), reaches deep into a shelf compartment that is
# 0.20 m high and 0.5 m wide. The forearm has to enter the slot nearly level, so only narrow
# bands of arm angles (elbow out to one side) stay clear of the boards.
robot:
  urdf: iiwa14
  tip: iiwa_link_ee
  base: {xyz: [0, 0, 0], rpy: [0, 0, 0]}
  margin: 0.01
obstacles:
  - {name: floor, type: box, size: [1.6, 1.6, 0.04], pose: {xyz: [0.6, 0, -0.05]}}
  - {name: bottom_board, type: box, size: [0.5, 0.5, 0.02], pose: {xyz: [0.72, 0, 0.45]}}
  - {name: top_board, type: box, size: [0.5, 0.5, 0.02], pose: {xyz: [0.72, 0, 0.67]}}
  - {name: left_side, type: box, size: [0.5, 0.02, 0.9], pose: {xyz: [0.72, 0.26, 0.45]}}
  - {name: right_side, type: box, size: [0.5, 0.02, 0.9], pose: {xyz: [0.72, -0.26, 0.45]}}
  - {name: back, type: box, size: [0.02, 0.54, 0.9], pose: {xyz: [0.98, 0, 0.45]}}
task:
  path:
    type: line
    from: {xyz: [0.55, 0.0, 0.56], rpy: [0, 1.5707963267948966, 0]}
    to: {xyz: [0.9, 0.0, 0.56], rpy: [0, 1.5707963267948966, 0]}
planner:
  time_limit: 5.0
  algorithm: RRTConnect
  seed: 0
