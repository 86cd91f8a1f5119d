"""bench.motion: the 7-D motion baseline as a JointPath with its collision checks."""

from __future__ import annotations

import numpy as np
import pytest
from bench.counting import counted_checker
from bench.motion import joint_motion_path
from bench_scenes import DOWN, POSE_A, POSE_B, free, ik_q, walled

from planner.core.poses import pose_from_xyz_rpy
from planner.errors import InputError
from planner.planning.motion.joint_motion import JointSpaceChecker


def test_motion_counts_its_collision_checks() -> None:
    robot, _ = free()
    qa, qb = ik_q(robot, POSE_A), ik_q(robot, POSE_B)
    chk = counted_checker(robot, walled())
    m = joint_motion_path(chk, qa, qb, algorithm="RRTConnect", time_limit=10.0, seed=3)
    assert m.success, m.reason
    assert m.method == "RRTConnect" and m.fraction == 1.0
    assert m.s[0] == 0.0 and m.s[-1] == 1.0 and m.q.shape[0] >= 3
    assert JointSpaceChecker(robot, walled(), resolution=0.01).path_ok(m.q)
    assert m.collision_checks > 0 and m.adjustments == m.collision_checks
    assert m.stats["waypoints"] == m.q.shape[0] and m.stats["raw_waypoints"] >= 2


def test_motion_reports_invalid_ends_as_failures() -> None:
    robot, _ = free()
    chk = counted_checker(robot, walled())
    qa = ik_q(robot, POSE_A)
    inside = ik_q(robot, pose_from_xyz_rpy([0.5, 0.0, 0.3], DOWN))  # tool inside the wall
    m = joint_motion_path(chk, qa, inside, time_limit=1.0)
    assert not m.success and "goal configuration invalid" in m.reason and m.q.shape == (0, 7)
    assert m.fraction == 0.0
    m = joint_motion_path(chk, inside, qa, time_limit=1.0)
    assert not m.success and "start configuration invalid" in m.reason
    with pytest.raises(InputError, match="algorithm"):
        joint_motion_path(chk, qa, qa, algorithm="PRM")
    with pytest.raises(InputError, match="CountingCollision"):
        joint_motion_path(JointSpaceChecker(robot, walled()), qa, qa)
    assert np.all(np.isfinite(qa))
