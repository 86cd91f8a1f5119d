# A whole pick-and-place task from the robot's current configuration: a free motion to a pose
# above a crate on the table (approach), a straight line across the table with the tool pointing
# down (carry), and a free motion back to the start configuration (home).
robot:
  urdf: iiwa14
  tip: iiwa_link_ee
  base: {xyz: [0, 0, 0], rpy: [0, 0, 0]}
  margin: 0.02
obstacles:
  - {name: table, type: box, size: [0.8, 1.2, 0.04], pose: {xyz: [0.7, 0, -0.02]}}
  - {name: crate, type: box, size: [0.2, 0.25, 0.16], pose: {xyz: [0.6, 0.0, 0.08]}}
task:
  start: {q: [0, 0.5, 0, -1.2, 0, 0.9, 0]}
  segments:
    - name: approach
      goal: {xyz: [0.5, -0.3, 0.3], rpy: [3.141592653589793, 0, 0]}
    - name: carry
      path:
        type: line
        from: {xyz: [0.5, -0.3, 0.3], rpy: [3.141592653589793, 0, 0]}
        to: {xyz: [0.5, 0.3, 0.3], rpy: [3.141592653589793, 0, 0]}
    - name: home
      joints: [0, 0.5, 0, -1.2, 0, 0.9, 0]
planner:
  time_limit: 5.0
  algorithm: RRTConnect
  seed: 0
