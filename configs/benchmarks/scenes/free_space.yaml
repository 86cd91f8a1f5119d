# Free space: only the floor the arm stands on. Point-to-point motions and paths here need no
# obstacle avoidance, so they show the cost of the arm-angle machinery where it buys nothing.
robot:
  urdf: iiwa14
  tip: iiwa_link_ee
  margin: 0.02
obstacles:
  - {name: floor, type: box, size: [2.0, 2.0, 0.04], pose: {xyz: [0.0, 0.0, -0.05]}}
task:
  path:
    type: line
    from: {xyz: [0.45, -0.35, 0.35], rpy: [3.141592653589793, 0, 0]}
    to: {xyz: [0.55, 0.35, 0.65], rpy: [3.141592653589793, 0, 1.2]}
planner:
  time_limit: 5.0
  algorithm: RRTConnect
  seed: 0
