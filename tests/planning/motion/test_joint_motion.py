"""planner.planning.motion.joint_motion: validity checks, densification, OMPL motions in 7-D."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.typing import ArrayLike, NDArray

from planner.app.pipeline import robot_for_scene
from planner.app.scene import parse_scene
from planner.core.poses import pose_from_xyz_rpy
from planner.errors import InputError, NoPlanError
from planner.planning.motion.joint_motion import (
    JOINT_PLANNERS,
    JointSpaceChecker,
    densify_joint_path,
    plan_joint_motion,
)
from planner.robot.model import Robot
from planner.sets.collision import CollisionModel

REPO = Path(__file__).resolve().parents[3]
DOWN = [math.pi, 0.0, 0.0]
FLOOR = {"name": "floor", "type": "box", "size": [2.0, 2.0, 0.04], "pose": {"xyz": [0, 0, -0.05]}}
#: A wall across the straight joint-space motion between POSE_A and POSE_B (both clear of it).
WALL = {"name": "wall", "type": "box", "size": [0.5, 0.04, 0.5], "pose": {"xyz": [0.5, 0, 0.3]}}
POSE_A = pose_from_xyz_rpy([0.45, -0.3, 0.4], DOWN)
POSE_B = pose_from_xyz_rpy([0.45, 0.3, 0.4], DOWN)


def _scene(obstacles: list[dict[str, object]]):  # type: ignore[no-untyped-def]
    robot = {"urdf": "iiwa14", "tip": "iiwa_link_ee", "margin": 0.02}
    return parse_scene({"robot": robot, "obstacles": obstacles}, REPO)


@pytest.fixture(scope="module")
def free() -> tuple[Robot, CollisionModel]:
    scene = _scene([FLOOR])
    robot = robot_for_scene(scene)
    return robot, CollisionModel.from_scene(scene, robot)


@pytest.fixture(scope="module")
def walled(free: tuple[Robot, CollisionModel]) -> CollisionModel:
    return CollisionModel.from_scene(_scene([FLOOR, WALL]), free[0])


class _Counting(JointSpaceChecker):
    """Counts the configurations asked about (every row of every `valid_batch` and
    `all_valid` call)."""

    __slots__ = ("n",)

    def __init__(self, *args: object, **kwargs: object) -> None:
        super().__init__(*args, **kwargs)  # type: ignore[arg-type]
        self.n = 0

    def valid_batch(self, q: ArrayLike) -> NDArray[np.bool_]:
        self.n += int(np.atleast_2d(np.asarray(q)).shape[0])
        return super().valid_batch(q)

    def all_valid(self, q: ArrayLike) -> bool:
        self.n += int(np.asarray(q).shape[0])
        return super().all_valid(q)


def _q(robot: Robot, T: np.ndarray, psi: float = 0.0) -> np.ndarray:
    return np.asarray(robot.ik(T, psi, (1, 1, 1)), dtype=float)


# ------------------------------------------------------------------------------ checker


def test_checker_agrees_with_the_collision_model_and_limits(
    free: tuple[Robot, CollisionModel], walled: CollisionModel
) -> None:
    robot, _ = free
    chk = _Counting(robot, walled)
    rng = np.random.default_rng(3)
    q = rng.uniform(robot.lower, robot.upper, size=(60, 7))
    c = walled.clearance_q(q)
    expected = c.free
    assert 0 < expected.sum() < 60  # both kinds present
    assert np.all(np.abs(c.distance - walled.margin) > 1e-4)  # none in free_q's 12 um band
    np.testing.assert_array_equal(chk.valid_batch(q), expected)
    assert chk.n == 60
    out = q[expected][0].copy()
    out[3] = robot.upper[3] + 1e-6
    assert not chk.valid(out)
    assert chk.n == 61
    assert chk.why_invalid(out) == "joint 4 outside its limits"
    assert chk.why_invalid(q[expected][0]) == ""
    assert chk.why_invalid(q[~expected][0]).startswith("in collision (")
    with pytest.raises(InputError, match="resolution"):
        JointSpaceChecker(robot, walled, resolution=0.0)
    with pytest.raises(InputError, match="shape"):
        chk.valid_batch(np.zeros((2, 6)))


def test_joint_margin_shrinks_the_limits(free: tuple[Robot, CollisionModel]) -> None:
    robot, cm = free
    q = _q(robot, POSE_A)
    chk = JointSpaceChecker(robot, cm, joint_margin=0.05)
    np.testing.assert_allclose(chk.lower, robot.lower + 0.05)
    edge = q.copy()
    edge[0] = robot.upper[0] - 0.01
    assert JointSpaceChecker(robot, cm).valid(edge)  # joint 1 turns about the vertical
    assert not chk.valid(edge) and chk.valid(q)
    with pytest.raises(InputError, match="joint_margin"):
        JointSpaceChecker(robot, cm, joint_margin=-0.1)


def test_motion_check_catches_a_collision_between_valid_ends(
    free: tuple[Robot, CollisionModel], walled: CollisionModel
) -> None:
    robot, cm = free
    qa, qb = _q(robot, POSE_A), _q(robot, POSE_B)
    chk = JointSpaceChecker(robot, walled, resolution=0.02)
    assert chk.valid(qa) and chk.valid(qb)
    assert not chk.motion_ok(qa, qb)  # the wall stands between them
    assert not chk.path_ok(np.stack([qa, qb]))
    free_chk = _Counting(robot, cm, resolution=0.02)
    n0 = free_chk.n
    assert free_chk.motion_ok(qa, qb)
    # every configuration at most `resolution` apart is checked, the end included
    assert free_chk.n - n0 == math.ceil(np.linalg.norm(qb - qa) / 0.02)


def test_motion_states_are_the_uniform_grid_coarse_first(
    free: tuple[Robot, CollisionModel],
) -> None:
    robot, _ = free
    chk = JointSpaceChecker(robot, None, resolution=0.02)
    qa, qb = _q(robot, POSE_A), _q(robot, POSE_B)
    n = math.ceil(np.linalg.norm(qb - qa) / 0.02)
    st = chk.motion_states(qa, qb)
    t = np.arange(1, n + 1) / n
    grid = qa + t[:, None] * (qb - qa)
    k = n // chk.STRIDE
    np.testing.assert_allclose(st[:k], grid[chk.STRIDE - 1 :: chk.STRIDE][:k], atol=1e-15)
    np.testing.assert_allclose(st[k], qb, atol=1e-15)  # the end is in the coarse pass
    np.testing.assert_allclose(np.sort(st, axis=0), np.sort(grid, axis=0), atol=1e-15)
    one = chk.motion_states(qa, qa + 0.001)
    np.testing.assert_allclose(one, (qa + 0.001)[None], atol=1e-15)


def test_motion_and_path_checks_equal_state_by_state(
    free: tuple[Robot, CollisionModel], walled: CollisionModel
) -> None:
    """Batched motion checks (one C++ call per edge or path) equal the states checked one by
    one with `valid` on OMPL's grid, for random motions through the walled scene."""
    robot, _ = free
    chk = JointSpaceChecker(robot, walled, resolution=0.05)
    rng = np.random.default_rng(5)
    ends = rng.uniform(robot.lower, robot.upper, size=(80, 7))
    ends = ends[chk.valid_batch(ends)]
    results = []
    for a, end in itertools.pairwise(ends):
        b = a + rng.uniform(0.1, 1.0) * (end - a)  # some short motions, which often pass
        n = max(1, math.ceil(np.linalg.norm(b - a) / 0.05 - 1e-12))
        grid = a + (np.arange(1, n + 1)[:, None] / n) * (b - a)
        one_by_one = all(chk.valid(x) for x in grid)
        assert chk.motion_ok(a, b) == one_by_one
        assert chk.path_ok(np.stack([a, b])) == one_by_one
        results.append(one_by_one)
    assert 3 < sum(results) < len(results) - 3
    path = ends[:4]
    seg = [chk.motion_ok(path[i], path[i + 1]) for i in range(3)]
    assert chk.path_ok(path) == all(seg)
    assert chk.all_valid(ends) and not chk.all_valid(np.vstack([ends, [robot.upper + 0.1]]))


# ------------------------------------------------------------------------------ densify


@settings(deadline=None, max_examples=40)
@given(
    st.integers(min_value=2, max_value=6),
    st.floats(min_value=0.01, max_value=1.0),
    st.integers(min_value=0, max_value=10_000),
)
def test_densify_keeps_waypoints_and_bounds_steps(m: int, step: float, seed: int) -> None:
    q = np.random.default_rng(seed).uniform(-2, 2, size=(m, 7))
    s, dense = densify_joint_path(q, step)
    assert s[0] == 0.0 and s[-1] == 1.0 and np.all(np.diff(s) > 0)
    d = np.linalg.norm(np.diff(dense, axis=0), axis=1)
    assert np.all(d <= step * (1 + 1e-9))
    for w in q:  # every waypoint is kept
        assert np.min(np.max(np.abs(dense - w), axis=1)) < 1e-12
    seg = np.linalg.norm(np.diff(dense, axis=0), axis=1)
    np.testing.assert_allclose(np.diff(s), seg / seg.sum(), rtol=1e-9, atol=1e-15)


def test_densify_rejects_a_path_that_does_not_move() -> None:
    with pytest.raises(InputError, match="does not move"):
        densify_joint_path(np.zeros((3, 7)), 0.1)
    with pytest.raises(InputError, match="max_step"):
        densify_joint_path(np.eye(7)[:2], 0.0)


# ------------------------------------------------------------------------------ OMPL motions


def test_plan_joint_motion_avoids_the_wall_and_repeats(
    free: tuple[Robot, CollisionModel], walled: CollisionModel
) -> None:
    robot, _ = free
    qa, qb = _q(robot, POSE_A), _q(robot, POSE_B)
    chk = _Counting(robot, walled)
    m = plan_joint_motion(chk, qa, qb, algorithm="RRTConnect", time_limit=10.0, seed=3, range_=0.5)
    assert m.algorithm == "RRTConnect" and m.raw_waypoints >= 2
    np.testing.assert_allclose(m.q[0], qa, atol=1e-12)
    np.testing.assert_allclose(m.q[-1], qb, atol=1e-12)
    assert m.q.shape[0] >= 3  # the straight motion collides: it must detour
    assert JointSpaceChecker(robot, walled, resolution=0.01).path_ok(m.q)
    assert m.s[0] == 0.0 and m.s[-1] == 1.0 and np.all(np.diff(m.s) > 0)
    assert chk.n > 0
    again = plan_joint_motion(
        chk, qa, qb, algorithm="RRTConnect", time_limit=10.0, seed=3, range_=0.5
    )
    np.testing.assert_array_equal(again.q, m.q)


def test_plan_joint_motion_with_a_partial_motion_planner(
    free: tuple[Robot, CollisionModel],
) -> None:
    robot, cm = free
    qa, qb = _q(robot, POSE_A), _q(robot, POSE_B)
    chk = JointSpaceChecker(robot, cm)
    m = plan_joint_motion(chk, qa, qb, algorithm="BKPIECE1", time_limit=10.0, seed=0, range_=None)
    assert m.algorithm == "BKPIECE1" and chk.path_ok(m.q)
    assert "BKPIECE1" in JOINT_PLANNERS and "PRM" not in JOINT_PLANNERS


def test_plan_joint_motion_reports_invalid_ends_and_bad_input(
    free: tuple[Robot, CollisionModel], walled: CollisionModel
) -> None:
    robot, _ = free
    chk = JointSpaceChecker(robot, walled)
    qa = _q(robot, POSE_A)
    inside = _q(robot, pose_from_xyz_rpy([0.5, 0.0, 0.3], DOWN))  # tool inside the wall
    with pytest.raises(NoPlanError, match="goal configuration invalid"):
        plan_joint_motion(chk, qa, inside, time_limit=1.0)
    with pytest.raises(NoPlanError, match="start configuration invalid"):
        plan_joint_motion(chk, inside, qa, time_limit=1.0)
    with pytest.raises(InputError, match="algorithm"):
        plan_joint_motion(chk, qa, qa, algorithm="PRM")
    with pytest.raises(InputError, match="q_goal"):
        plan_joint_motion(chk, qa, qa[:6])
    with pytest.raises(InputError, match="time_limit"):
        plan_joint_motion(chk, qa, qa, time_limit=0.0)
