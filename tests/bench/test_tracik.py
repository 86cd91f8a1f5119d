"""bench.tracik: greedy TRAC-IK steps along a path with a jump threshold (the MoveIt-style peer)."""

from __future__ import annotations

import numpy as np
import pytest
from bench.counting import counted_checker
from bench.runners import RUNNERS
from bench.suite import PATH_METHODS
from bench.tracik import TracIKParams, tracik_cartesian_path, tracik_solver
from bench_scenes import PI, POSE_A, POSE_B, free, walled

from planner.core.poses import pose_error, pose_from_xyz_rpy
from planner.errors import InputError
from planner.planning.motion.joint_motion import JointSpaceChecker
from planner.planning.paths.spec import LinePath
from planner.robot.model import Robot, load_robot
from planner.sets.collision import CollisionModel

#: TRAC-IK's tolerance is 1e-6 per twist component; the tool is this close at every waypoint.
ON_PATH = 1e-5
#: TRAC-IK stops a solve at a wall-clock timeout (5 ms by default): ten times that here, so that
#: the outcome does not depend on the machine's load.
PARAMS = TracIKParams(timeout=0.05)


def _check(robot: Robot, chk: JointSpaceChecker, path: LinePath, q: np.ndarray, s: np.ndarray):
    T = path.pose(s)
    for k in range(q.shape[0]):
        assert max(pose_error(robot.fk(q[k]), T[k])) < ON_PATH
    assert np.all(chk.valid_batch(q))
    margin = 0.01 - 1e-9  # the suite's IK limit margin
    assert np.all(q >= robot.lower + margin) and np.all(q <= robot.upper - margin)


def test_tracik_follows_a_free_path() -> None:
    robot, cm = free()
    path = LinePath(POSE_A, pose_from_xyz_rpy([0.55, -0.1, 0.5], [PI, 0.0, 0.5]))
    chk = counted_checker(robot, cm)
    jp = tracik_cartesian_path(robot, chk, path, rng=4, params=PARAMS)
    assert jp.success and jp.method == "tracik" and jp.fraction == 1.0, jp.reason
    assert jp.s[0] == 0.0 and jp.s[-1] == 1.0 and jp.q.shape == (jp.s.size, 7)
    _check(robot, chk, path, jp.q, jp.s)
    assert np.max(np.abs(np.diff(jp.q, axis=0))) <= TracIKParams().jump_threshold
    # one seeded solve per step after the start; every waypoint collision-checked
    assert jp.ik_solves >= jp.s.size and jp.collision_checks >= jp.s.size


def test_tracik_fails_where_the_path_is_blocked() -> None:
    robot, _ = free()
    path = LinePath(POSE_A, POSE_B)  # the tool passes through the wall
    chk = counted_checker(robot, walled())
    params = TracIKParams(start_attempts=2, timeout=0.05)
    jp = tracik_cartesian_path(robot, chk, path, rng=0, params=params)
    assert not jp.success and 0 < jp.fraction < 1 and "s = " in jp.reason
    assert jp.stats["tries"] == 2 and jp.q.shape[0] >= 1
    _check(robot, chk, path, jp.q, jp.s)  # the partial path is valid and on the path


def test_tracik_solves_in_the_root_frame_of_a_moved_base() -> None:
    base = pose_from_xyz_rpy([0.2, -0.1, 0.05], [0.0, 0.0, 0.7])
    robot = load_robot(base=base)
    cm = CollisionModel(robot)
    path = LinePath(base @ POSE_A, base @ pose_from_xyz_rpy([0.5, 0.0, 0.45], [PI, 0.0, 0.3]))
    chk = counted_checker(robot, cm)
    jp = tracik_cartesian_path(robot, chk, path, rng=1, params=PARAMS)
    assert jp.success, jp.reason
    _check(robot, chk, path, jp.q, jp.s)


def test_tracik_solver_is_cached_and_params_validated() -> None:
    robot, _ = free()
    assert tracik_solver(robot, TracIKParams(), 0.01) is tracik_solver(robot, TracIKParams(), 0.01)
    assert tracik_solver(robot, TracIKParams(), 0.02) is not tracik_solver(
        robot, TracIKParams(), 0.01
    )
    for bad in ({"jump_threshold": -1.0}, {"timeout": 0.0}, {"start_attempts": 0}):
        with pytest.raises(InputError):
            TracIKParams(**bad)  # type: ignore[arg-type]
    assert "tracik" in PATH_METHODS and "tracik" in RUNNERS
