# Figure 27 of the seed paper re-created: a cuboid and a cylinder beside the arm leave only the
# arm-angle range [1.5585, 2.1789] collision-free for the goal pose at the end of the path
# (the paper reports [1.5584, 2.1784]; the paper's exact obstacle data are not given, these
# were fitted to it). Contact counts as collision (margin 0), as in the paper. The path lowers
# the tool onto that pose; it is feasible all along for the fixed configuration (1, 1, -1).
robot:
  urdf: iiwa14
  tip: iiwa_link_ee
  margin: 0.0
obstacles:
  - {name: cuboid, type: box, size: [0.4077, 0.5932, 0.0924], pose: {xyz: [0.3266, 0.1198, 0.3818]}}
  - {name: cylinder, type: cylinder, radius: 0.05, length: 0.8, pose: {xyz: [0.2, -0.0461, 0.4963], rpy: [0, 1.5707963267948966, 0]}}
task:
  path:
    type: line
    from: {xyz: [0.5, -0.2, 0.62], rpy: [0, 1.5707963267948966, 0]}
    to: {xyz: [0.5, -0.2, 0.5], rpy: [0, 1.5707963267948966, 0]}
  gc: [1, 1, -1]
planner:
  time_limit: 5.0
  algorithm: RRTConnect
  seed: 0
