"""bench.counting: the counting proxy counts rows, scans and coal queries, delegates the rest."""

from __future__ import annotations

import numpy as np
import pytest
from bench.counting import CountingCollision, as_counting, configs_checked, counted_checker
from bench_scenes import POSE_A, free, ik_q, walled

from planner.errors import InputError
from planner.planning.motion.joint_motion import JointSpaceChecker
from planner.planning.motion.reach import reach_goal
from planner.robot.ik import GC
from planner.sets.feasible import feasible_set


def test_counts_rows_and_queries_of_clearance() -> None:
    robot, _ = free()
    cm = walled()
    proxy = CountingCollision(cm)
    q = np.random.default_rng(0).uniform(robot.lower, robot.upper, size=(5, 7))
    direct = cm.clearance_q(q)
    res = proxy.clearance_q(q)
    np.testing.assert_array_equal(res.distance, direct.distance)
    assert proxy.configs_checked == 5 and proxy.coal_queries == res.n_queries > 0
    proxy.clearance_q(q[0])  # one configuration as a (7,) vector
    assert proxy.configs_checked == 6
    n = proxy.coal_queries
    c = proxy.clearance(POSE_A, (1, 1, 1), [0.0, 0.5])
    assert proxy.configs_checked == 6 and proxy.coal_queries == n + c.n_queries
    np.testing.assert_array_equal(proxy.free_q(q), cm.free_q(q))
    assert proxy.configs_checked == 11
    wide = cm.margin + 0.3  # the margin objective asks with a raised clearance
    np.testing.assert_array_equal(proxy.free_q(q, margin=wide), cm.free_q(q, margin=wide))
    assert not np.array_equal(cm.free_q(q, margin=wide), cm.free_q(q))  # the margin reached it
    assert proxy.configs_checked == 16
    folded = np.array([0.0, 2.0, 0.0, 2.09, 0.0, 2.0, 0.0])  # the hand in the base
    qc = np.vstack([q[cm.free_q(q)][:2], folded, q])
    assert proxy.first_collision_q(qc) == 2 == cm.first_collision_q(qc)
    assert proxy.configs_checked == 16 + 3  # checked up to the collision, not beyond
    n = proxy.configs_checked
    assert proxy.all_free_q(qc[:2]) and proxy.configs_checked == n + 2
    n, nq = proxy.configs_checked, proxy.coal_queries
    oc = proxy.obstacle_clearance_q(q)  # the lazy programmes' clearance (self pairs yes/no)
    np.testing.assert_array_equal(oc.obstacle_distance, direct.obstacle_distance)
    assert proxy.configs_checked == n + 5 and proxy.coal_queries == nq + oc.n_queries > nq
    # delegation: everything else is the model's
    assert proxy.margin == cm.margin and proxy.robot is cm.robot and proxy.pairs is cm.pairs
    assert as_counting(proxy) is proxy and CountingCollision(proxy).wrapped is cm


def test_counts_scans_through_the_feasible_set_and_the_reach_goal() -> None:
    robot, _ = free()
    cm = walled()
    proxy = CountingCollision(cm)
    fs = feasible_set(robot, proxy, POSE_A, GC(1, 1, 1))
    assert fs.feasible == feasible_set(robot, cm, POSE_A, GC(1, 1, 1)).feasible
    assert proxy.scans == 1 and proxy.coal_queries > 0 and proxy.configs_checked == 0
    free_set = proxy.collision_free_intervals(POSE_A, GC(1, 1, 1))
    assert proxy.scans == 2 and not free_set.is_empty
    before = proxy.counts()
    g = reach_goal(robot, proxy, POSE_A)
    after = proxy.counts()
    assert after[0] - before[0] == 1  # the goal's one collision check
    assert after[1] - before[1] >= 1 and after[2] > before[2]
    assert g.q.shape == (7,)


def test_counted_checker_counts_configurations_collision_checked() -> None:
    robot, cm = free()
    chk = counted_checker(robot, cm)
    q = ik_q(robot, POSE_A)
    assert chk.valid(q) and configs_checked(chk) == 1
    out = q.copy()
    out[3] = robot.upper[3] + 0.1
    assert not chk.valid(out) and configs_checked(chk) == 1  # the limits reject it first
    with pytest.raises(InputError, match="CountingCollision"):
        configs_checked(JointSpaceChecker(robot, cm))
