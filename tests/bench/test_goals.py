"""bench.goals: the conventional rejection loop and the arm-angle goal, with their work counts."""

from __future__ import annotations

import math

import numpy as np
from bench.counting import configs_checked, counted_checker
from bench.goals import arm_angle_goal, numerical_goal
from bench_scenes import FORWARD, POSE_A, POSE_B, free, shelf, walled

from planner.core.poses import pose_error, pose_from_xyz_rpy
from planner.robot.ik import GC


def test_numerical_goal_counts_its_adjustments() -> None:
    robot, _ = free()
    chk = counted_checker(robot, walled())
    g = numerical_goal(robot, chk, POSE_A, rng=1)
    assert g.success and g.q is not None and g.method == "numerical-ik"
    assert chk.valid(g.q) and max(pose_error(robot.fk(g.q), POSE_A)) < 1e-9
    assert g.collision_checks >= 1 and g.ik_solves >= g.collision_checks
    assert g.adjustments == g.ik_solves + g.collision_checks and g.set_computations == 0
    # seeded with a valid solution: one attempt, one check
    seeded = numerical_goal(robot, chk, POSE_A, rng=1, q_seed=g.q)
    assert seeded.ik_solves == 1 and seeded.collision_checks == 1
    np.testing.assert_allclose(seeded.q, g.q, atol=1e-9)


def test_rejection_loop_gives_up_on_a_blocked_goal() -> None:
    robot, cm = shelf()
    T = pose_from_xyz_rpy([0.85, -0.15, 0.52], FORWARD)  # reachable, every solution collides
    chk = counted_checker(robot, cm)
    g = numerical_goal(robot, chk, T, rng=0, max_attempts=60)
    assert not g.success and g.q is None
    assert g.ik_solves == 60 and g.collision_checks > 0
    assert "60 attempts" in g.reason
    n0 = configs_checked(chk)
    e = arm_angle_goal(robot, chk.collision, T)
    assert not e.success and e.set_computations == 8 and e.collision_checks == 0
    assert "no feasible arm angle in any of the 8 configurations" in e.reason
    assert configs_checked(chk) == n0


def test_arm_angle_goal_counts_its_adjustments() -> None:
    robot, _ = free()
    cm = walled()
    q_start = np.asarray(robot.ik(POSE_A, 0.3, (1, -1, 1)), dtype=float)
    chk = counted_checker(robot, cm)
    g = arm_angle_goal(robot, cm, POSE_B, q_start=q_start)
    assert g.success and g.q is not None and g.method == "arm-angle"
    assert g.gc == GC(1, -1, 1)  # the start's configuration is tried first
    assert g.set_computations == 1 and g.collision_checks == 1 and g.ik_solves == 0
    assert g.adjustments == 2
    assert max(pose_error(robot.fk(g.q), POSE_B)) < 1e-9 and chk.valid(g.q)
    psi, gc = robot.arm_angle(g.q)
    assert gc == g.gc and abs(math.remainder(psi - g.psi, 2 * math.pi)) < 1e-9
