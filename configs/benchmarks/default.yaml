# Default benchmark suite of scripts/bench_compare.py: the arm-angle planner against the usual
# 7-D joint-space approach on the same scenes, with the same collision model and limits.
#
#   python scripts/bench_compare.py                 # this suite, every task and seed
#   python scripts/bench_compare.py --quick         # the `quick` subset below (CI)
#
# Scene paths are relative to this file. A task is a path task (the scene's task.path) unless it
# gives a `goal` pose (a reach task), which also needs a `start` configuration: `{q: [7 angles]}`
# or `{pose: POSE, gc: [arm, elbow, wrist], psi: ANGLE}` (psi omitted: the middle of the widest
# feasible arm-angle arc of that pose and gc). POSE is {xyz: [3], rpy: [3]} as in scene files.
name: default
description: >-
  Six path tasks (the shipped scenes plus a free-space line) and six reach tasks (a goal pose
  among obstacles, one in free space, one that no collision-free configuration reaches).
seeds: 20
time_limit: 5.0            # OMPL budget per joint-space motion [s] (reach tasks)

baselines:
  motion_resolution: 0.02  # joint-space collision-check step along motions [rad]
  ompl_range: 0.5          # RRTConnect / BKPIECE1 range [rad]: best of {OMPL's default 0.2 x
                           # extent = 2.8, 1.0, 0.5, 0.25, 0.1} on the reach tasks for both
  numik_max_attempts: 1000 # IK attempts of the conventional goal loop before it gives up
  ik_limit_margin: 0.01    # numerical IK keeps joints this far inside their limits [rad]
  ladder: {random_samples: 16, rung_size: 32, max_joint_step: 0.3, step_m: 0.01, step_rad: 0.05}
  greedy: {jump_threshold: 0.3, start_attempts: 5, step_m: 0.01, step_rad: 0.05}

methods:
  path: [armangle, armangle-feasible, ladder, greedy, tracik, mplib-screw, pyroboplan-cartesian]
  reach: [armangle+RRTConnect, numik+RRTConnect, numik+BKPIECE1, numik-random+RRTConnect, mplib,
          pyroboplan-rrtconnect]      # pyroboplan runs with --peers mplib,pyroboplan

tasks:
  # ---------------------------------------------------------------- path tasks
  - {name: free_line, scene: scenes/free_space.yaml}
  - {name: default_ellipse, scene: ../scenes/default.yaml}
  - {name: tabletop_line, scene: ../scenes/tabletop.yaml}
  - {name: fig27_line, scene: ../scenes/paper_fig27.yaml}
  - {name: shelf_line, scene: ../scenes/shelf.yaml}
  - {name: bin_line, scene: ../scenes/mesh_bin.yaml}
  # ---------------------------------------------------------------- reach tasks
  - name: free_reach
    scene: scenes/free_space.yaml
    start: {pose: {xyz: [0.4, -0.3, 0.5], rpy: [3.141592653589793, 0, 0]}, gc: [1, 1, 1], psi: 0.0}
    goal: {xyz: [0.45, 0.35, 0.35], rpy: [3.141592653589793, 0, 1.2]}
  - name: tabletop_reach    # pick between the crate and the stack of boxes
    scene: ../scenes/tabletop.yaml
    start: {pose: {xyz: [0.45, 0.25, 0.5], rpy: [3.141592653589793, 0, 0]}, gc: [1, 1, 1], psi: 0.5}
    goal: {xyz: [0.4, -0.25, 0.12], rpy: [3.141592653589793, 0, 0]}
  - name: fig27_reach       # the goal pose of the paper's Figure 27 (free arm angles [1.56, 2.18])
    scene: ../scenes/paper_fig27.yaml
    start: {pose: {xyz: [0.5, -0.2, 0.62], rpy: [0, 1.5707963267948966, 0]}, gc: [1, 1, -1]}
    goal: {xyz: [0.5, -0.2, 0.5], rpy: [0, 1.5707963267948966, 0]}
  - name: shelf_reach       # deep in the shelf: about 3 % of the arm-angle circles are free
    scene: ../scenes/shelf.yaml
    start: {pose: {xyz: [0.55, 0.0, 0.56], rpy: [0, 1.5707963267948966, 0]}, gc: [1, 1, 1]}
    goal: {xyz: [0.9, -0.1, 0.56], rpy: [0, 1.5707963267948966, 0]}
  - name: bin_reach         # the bottom of the mesh bin
    scene: ../scenes/mesh_bin.yaml
    start: {pose: {xyz: [0.4, -0.1, 0.6], rpy: [3.141592653589793, 0, 0]}, gc: [1, 1, 1], psi: 0.0}
    goal: {xyz: [0.62, 0.05, 0.1], rpy: [3.141592653589793, 0, 0.4]}
  - name: shelf_blocked     # reachable, but every IK solution collides: no method can succeed
    scene: ../scenes/shelf.yaml
    start: {pose: {xyz: [0.55, 0.0, 0.56], rpy: [0, 1.5707963267948966, 0]}, gc: [1, 1, 1]}
    goal: {xyz: [0.85, -0.15, 0.52], rpy: [0, 1.5707963267948966, 0]}

quick:                     # --quick: CI-sized (every task once, about half a minute on 2 cores)
  seeds: 1
  time_limit: 2.0
  peer_tasks: [fig27_line, tabletop_reach]  # the peers (mplib) run on these tasks only
