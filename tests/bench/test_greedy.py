"""bench.greedy: greedy seeded numerical IK along a path with a jump threshold."""

from __future__ import annotations

import pytest
from bench.counting import counted_checker
from bench.greedy import GreedyParams, greedy_cartesian_path
from bench_scenes import PI, POSE_A, POSE_B, check_path_result, free, walled

from planner.core.poses import pose_from_xyz_rpy
from planner.errors import InputError
from planner.planning.paths.spec import LinePath


def test_greedy_follows_a_free_path() -> None:
    robot, cm = free()
    path = LinePath(POSE_A, pose_from_xyz_rpy([0.55, -0.1, 0.5], [PI, 0.0, 0.5]))
    chk = counted_checker(robot, cm)
    jp = greedy_cartesian_path(robot, chk, path, rng=4)
    assert jp.success and jp.method == "greedy" and jp.fraction == 1.0, jp.reason
    check_path_result(robot, chk, path, jp, GreedyParams().jump_threshold)
    # one seeded IK per step after the start loop
    assert jp.ik_solves >= jp.s.size - 1


def test_greedy_fails_where_the_path_is_blocked() -> None:
    robot, _ = free()
    path = LinePath(POSE_A, POSE_B)  # the tool passes through the wall
    chk = counted_checker(robot, walled())
    g = greedy_cartesian_path(robot, chk, path, rng=0, params=GreedyParams(start_attempts=2))
    assert not g.success and 0 < g.fraction < 1 and "s = " in g.reason
    assert g.q.shape[0] >= 1 and g.stats["tries"] == 2
    with pytest.raises(InputError, match="jump_threshold"):
        GreedyParams(jump_threshold=-1.0)
