"""bench.ladder: the Descartes-style ladder graph over sampled numerical-IK solutions."""

from __future__ import annotations

import numpy as np
import pytest
from bench.counting import counted_checker
from bench.ladder import LadderParams, ladder_graph_path
from bench.waypoints import waypoint_grid
from bench_scenes import PI, POSE_A, POSE_B, check_path_result, free, walled

from planner.core.poses import pose_from_xyz_rpy
from planner.errors import InputError
from planner.planning.motion.joint_motion import JointSpaceChecker
from planner.planning.paths.spec import LinePath


def test_ladder_graph_follows_a_free_path() -> None:
    robot, cm = free()
    path = LinePath(POSE_A, pose_from_xyz_rpy([0.55, -0.1, 0.5], [PI, 0.0, 0.5]))
    chk = counted_checker(robot, cm)
    params = LadderParams(random_samples=4, rung_size=8)
    jp = ladder_graph_path(robot, chk, path, rng=2, params=params)
    assert jp.success and jp.method == "ladder" and jp.fraction == 1.0, jp.reason
    np.testing.assert_array_equal(jp.s, waypoint_grid(path))
    check_path_result(robot, chk, path, jp, params.max_joint_step)
    assert JointSpaceChecker(robot, cm, resolution=0.01).path_ok(jp.q)  # edges verified
    assert jp.ik_solves > 0 and jp.adjustments == jp.ik_solves + jp.collision_checks
    assert jp.stats["rungs"] == jp.s.size and 1 <= jp.stats["mean_rung_size"] <= 8


def test_ladder_fails_where_the_path_is_blocked() -> None:
    robot, _ = free()
    path = LinePath(POSE_A, POSE_B)  # the tool passes through the wall
    chk = counted_checker(robot, walled())
    ladder = ladder_graph_path(
        robot,
        chk,
        path,
        rng=0,
        params=LadderParams(random_samples=2, rung_size=4, fill_attempts=20),
    )
    assert not ladder.success and ladder.q.shape == (0, 7) and "s = " in ladder.reason
    assert 0 < ladder.fraction < 1
    with pytest.raises(InputError, match="rung_size"):
        LadderParams(rung_size=0)
