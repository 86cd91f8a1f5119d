"""7-D joint-space baselines: validity checks, goal loops, OMPL motions, ladder graph, greedy IK."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from bench.goals import exact_goal, numerical_goal
from bench.greedy import GreedyParams, greedy_cartesian_path
from bench.joint_space import (
    JOINT_PLANNERS,
    JointSpaceChecker,
    densify_joint_path,
    plan_joint_motion,
)
from bench.ladder import LadderParams, ladder_graph_path
from bench.numik import NumIKParams, numerical_ik, pose_error
from bench.waypoints import waypoint_grid
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.app.scene import Scene, load_scene, parse_scene
from planner.core.poses import pose_from_xyz_rpy
from planner.errors import InputError
from planner.planning.paths import LinePath
from planner.robot.ik import GC
from planner.robot.model import Robot
from planner.sets.collision import CollisionModel
from planner.sets.feasible import feasible_set

REPO = Path(__file__).resolve().parents[2]
PI = math.pi
DOWN = [PI, 0.0, 0.0]
FORWARD = [0.0, PI / 2, 0.0]


def _scene(obstacles: list[dict[str, object]], margin: float = 0.02) -> Scene:
    data = {
        "robot": {"urdf": "iiwa14", "tip": "iiwa_link_ee", "margin": margin},
        "obstacles": obstacles,
    }
    return parse_scene(data, REPO)


FLOOR = {"name": "floor", "type": "box", "size": [2.0, 2.0, 0.04], "pose": {"xyz": [0, 0, -0.05]}}
#: A wall across the straight joint-space motion between POSE_A and POSE_B (both clear of it).
WALL = {"name": "wall", "type": "box", "size": [0.5, 0.04, 0.5], "pose": {"xyz": [0.5, 0, 0.3]}}
POSE_A = pose_from_xyz_rpy([0.45, -0.3, 0.4], DOWN)
POSE_B = pose_from_xyz_rpy([0.45, 0.3, 0.4], DOWN)


@pytest.fixture(scope="module")
def free() -> tuple[Robot, CollisionModel]:
    from planner.app.pipeline import robot_for_scene

    scene = _scene([FLOOR])
    robot = robot_for_scene(scene)
    return robot, CollisionModel.from_scene(scene, robot)


@pytest.fixture(scope="module")
def walled(free: tuple[Robot, CollisionModel]) -> CollisionModel:
    return CollisionModel.from_scene(_scene([FLOOR, WALL]), free[0])


@pytest.fixture(scope="module")
def shelf() -> tuple[Robot, CollisionModel]:
    from planner.app.pipeline import robot_for_scene

    scene = load_scene(REPO / "configs" / "scenes" / "shelf.yaml")
    robot = robot_for_scene(scene)
    return robot, CollisionModel.from_scene(scene, robot)


def _q(robot: Robot, T: np.ndarray, psi: float = 0.0) -> np.ndarray:
    return np.asarray(robot.ik(T, psi, (1, 1, 1)), dtype=float)


# ------------------------------------------------------------------------------ checker


def test_checker_agrees_with_the_collision_model_and_limits(
    free: tuple[Robot, CollisionModel], walled: CollisionModel
) -> None:
    robot, _ = free
    chk = JointSpaceChecker(robot, walled)
    rng = np.random.default_rng(3)
    q = rng.uniform(robot.lower, robot.upper, size=(60, 7))
    expected = walled.clearance_q(q).free
    assert 0 < expected.sum() < 60  # both kinds present
    np.testing.assert_array_equal(chk.valid_batch(q), expected)
    assert chk.n_checks == 60
    out = q[expected][0].copy()
    out[3] = robot.upper[3] + 1e-6
    assert not chk.valid(out)
    assert chk.n_checks == 61
    with pytest.raises(InputError, match="resolution"):
        JointSpaceChecker(robot, walled, resolution=0.0)
    with pytest.raises(InputError, match="shape"):
        chk.valid_batch(np.zeros((2, 6)))


def test_motion_check_catches_a_collision_between_valid_ends(
    free: tuple[Robot, CollisionModel], walled: CollisionModel
) -> None:
    robot, cm = free
    qa, qb = _q(robot, POSE_A), _q(robot, POSE_B)
    chk = JointSpaceChecker(robot, walled, resolution=0.02)
    assert chk.valid(qa) and chk.valid(qb)
    assert not chk.motion_ok(qa, qb)  # the wall stands between them
    assert not chk.path_ok(np.stack([qa, qb]))
    free_chk = JointSpaceChecker(robot, cm, resolution=0.02)
    n0 = free_chk.n_checks
    assert free_chk.motion_ok(qa, qb)
    # every configuration at most `resolution` apart is checked, the end included
    assert free_chk.n_checks - n0 == math.ceil(np.linalg.norm(qb - qa) / 0.02)


# ------------------------------------------------------------------------------ helpers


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


def test_waypoint_grid_spacing() -> None:
    T0 = pose_from_xyz_rpy([0.4, -0.2, 0.4], DOWN)
    T1 = pose_from_xyz_rpy([0.4, 0.2, 0.4], DOWN)
    s = waypoint_grid(LinePath(T0, T1), step_m=0.01, step_rad=0.05)
    assert s.size == 41 and s[0] == 0.0 and s[-1] == 1.0
    T2 = pose_from_xyz_rpy([0.4, 0.2, 0.4], [PI, 0.0, 1.0])  # a 1 rad turn dominates
    assert waypoint_grid(LinePath(T0, T2), step_m=0.01, step_rad=0.01).size == 101
    assert waypoint_grid(LinePath(T0, T1), step_m=0.001, n_max=50).size == 50


def test_limit_margin_keeps_solutions_inside(iiwa: Robot) -> None:
    rng = np.random.default_rng(5)
    m = 0.05
    for k in range(20):
        q = rng.uniform(iiwa.lower + m, iiwa.upper - m)
        T = iiwa.fk(q)
        res = numerical_ik(iiwa, T, rng=k, params=NumIKParams(limit_margin=m))
        assert res.success and res.q is not None
        assert np.all(res.q >= iiwa.lower + m - 1e-12) and np.all(res.q <= iiwa.upper - m + 1e-12)
        assert max(pose_error(iiwa, res.q, T)) < 1e-9
    with pytest.raises(InputError, match="limit_margin"):
        NumIKParams(limit_margin=-0.1)


# ------------------------------------------------------------------------------ goals


def test_numerical_goal_counts_its_adjustments(
    free: tuple[Robot, CollisionModel], walled: CollisionModel
) -> None:
    robot, _ = free
    chk = JointSpaceChecker(robot, walled)
    g = numerical_goal(robot, chk, POSE_A, rng=1)
    assert g.success and g.q is not None and g.method == "numerical-ik"
    assert chk.valid(g.q) and max(pose_error(robot, g.q, POSE_A)) < 1e-9
    assert g.collision_checks >= 1 and g.ik_solves >= g.collision_checks
    assert g.adjustments == g.ik_solves + g.collision_checks and g.set_computations == 0
    # seeded with a valid solution: one attempt, one check
    seeded = numerical_goal(robot, chk, POSE_A, rng=1, q_seed=g.q)
    assert seeded.ik_solves == 1 and seeded.collision_checks == 1
    np.testing.assert_allclose(seeded.q, g.q, atol=1e-9)


def test_rejection_loop_gives_up_on_a_blocked_goal(shelf: tuple[Robot, CollisionModel]) -> None:
    robot, cm = shelf
    T = pose_from_xyz_rpy([0.85, -0.15, 0.52], FORWARD)  # reachable, every solution collides
    chk = JointSpaceChecker(robot, cm)
    g = numerical_goal(robot, chk, T, rng=0, max_attempts=60)
    assert not g.success and g.q is None
    assert g.ik_solves == 60 and g.collision_checks > 0
    assert "60 attempts" in g.reason
    e = exact_goal(robot, cm, T, checker=chk)
    assert not e.success and e.set_computations == 8 and e.collision_checks == 0
    assert "empty for all 8" in e.reason


def test_exact_goal_is_feasible_and_prefers_the_start(
    free: tuple[Robot, CollisionModel], walled: CollisionModel
) -> None:
    robot, _ = free
    q_start = np.asarray(robot.ik(POSE_A, 0.3, (1, -1, 1)), dtype=float)
    chk = JointSpaceChecker(robot, walled)
    g = exact_goal(robot, walled, POSE_B, checker=chk, q_start=q_start)
    assert g.success and g.q is not None and g.method == "arm-angle"
    assert g.gc == GC(1, -1, 1)  # the start's configuration is tried first
    assert g.set_computations == 1 and g.collision_checks == 1 and g.ik_solves == 0
    assert g.adjustments == 2
    assert max(pose_error(robot, g.q, POSE_B)) < 1e-9 and chk.valid(g.q)
    feasible = feasible_set(walled.robot, walled, POSE_B, g.gc).feasible
    assert feasible.contains(g.psi)
    psi, gc = robot.arm_angle(g.q)
    assert gc == g.gc and abs(math.remainder(psi - g.psi, 2 * PI)) < 1e-9


# ------------------------------------------------------------------------------ OMPL motions


def test_plan_joint_motion_avoids_the_wall_and_repeats(
    free: tuple[Robot, CollisionModel], walled: CollisionModel
) -> None:
    robot, _ = free
    qa, qb = _q(robot, POSE_A), _q(robot, POSE_B)
    chk = JointSpaceChecker(robot, walled)
    m = plan_joint_motion(chk, qa, qb, algorithm="RRTConnect", time_limit=10.0, seed=3, range_=0.5)
    assert m.success, m.reason
    np.testing.assert_allclose(m.q[0], qa, atol=1e-12)
    np.testing.assert_allclose(m.q[-1], qb, atol=1e-12)
    assert m.q.shape[0] >= 3  # the straight motion collides: it must detour
    assert JointSpaceChecker(robot, walled, resolution=0.01).path_ok(m.q)
    assert m.s[0] == 0.0 and m.s[-1] == 1.0 and np.all(np.diff(m.s) > 0)
    assert m.collision_checks > 0 and m.adjustments == m.collision_checks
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
    m = plan_joint_motion(chk, qa, qb, algorithm="BKPIECE1", time_limit=10.0, seed=0)
    assert m.success and m.method == "BKPIECE1" and chk.path_ok(m.q)
    assert "BKPIECE1" in JOINT_PLANNERS and "PRM" not in JOINT_PLANNERS


def test_plan_joint_motion_reports_invalid_ends_and_bad_input(
    free: tuple[Robot, CollisionModel], walled: CollisionModel
) -> None:
    robot, _ = free
    chk = JointSpaceChecker(robot, walled)
    qa = _q(robot, POSE_A)
    inside = _q(robot, pose_from_xyz_rpy([0.5, 0.0, 0.3], DOWN))  # tool inside the wall
    m = plan_joint_motion(chk, qa, inside, time_limit=1.0)
    assert not m.success and "goal configuration invalid" in m.reason and m.q.shape == (0, 7)
    assert m.fraction == 0.0
    m = plan_joint_motion(chk, inside, qa, time_limit=1.0)
    assert not m.success and "start configuration invalid" in m.reason
    with pytest.raises(InputError, match="algorithm"):
        plan_joint_motion(chk, qa, qa, algorithm="PRM")
    with pytest.raises(InputError, match="q_goal"):
        plan_joint_motion(chk, qa, qa[:6])


# ------------------------------------------------------------------------------ path following


def _check_path_result(
    robot: Robot, chk: JointSpaceChecker, path: LinePath, jp: object, max_step: float
) -> None:
    s, q = jp.s, jp.q  # type: ignore[attr-defined]
    assert s.shape == (q.shape[0],) and s[0] == 0.0 and s[-1] == 1.0
    T = path.pose(s)
    for k in range(q.shape[0]):  # the tool is on the path at every waypoint
        assert max(pose_error(robot, q[k], T[k])) < 1e-9
    assert np.all(np.max(np.abs(np.diff(q, axis=0)), axis=1) <= max_step)
    assert np.all(chk.valid_batch(q))


def test_ladder_graph_follows_a_free_path(free: tuple[Robot, CollisionModel]) -> None:
    robot, cm = free
    path = LinePath(POSE_A, pose_from_xyz_rpy([0.55, -0.1, 0.5], [PI, 0.0, 0.5]))
    chk = JointSpaceChecker(robot, cm)
    params = LadderParams(random_samples=4, rung_size=8)
    jp = ladder_graph_path(robot, chk, path, rng=2, params=params)
    assert jp.success and jp.method == "ladder" and jp.fraction == 1.0, jp.reason
    np.testing.assert_array_equal(jp.s, waypoint_grid(path))
    _check_path_result(robot, chk, path, jp, params.max_joint_step)
    assert JointSpaceChecker(robot, cm, resolution=0.01).path_ok(jp.q)  # edges verified
    assert jp.ik_solves > 0 and jp.adjustments == jp.ik_solves + jp.collision_checks
    assert jp.stats["rungs"] == jp.s.size and 1 <= jp.stats["mean_rung_size"] <= 8


def test_greedy_follows_a_free_path(free: tuple[Robot, CollisionModel]) -> None:
    robot, cm = free
    path = LinePath(POSE_A, pose_from_xyz_rpy([0.55, -0.1, 0.5], [PI, 0.0, 0.5]))
    chk = JointSpaceChecker(robot, cm)
    jp = greedy_cartesian_path(robot, chk, path, rng=4)
    assert jp.success and jp.method == "greedy" and jp.fraction == 1.0, jp.reason
    _check_path_result(robot, chk, path, jp, GreedyParams().jump_threshold)
    # one seeded IK per step after the start loop
    assert jp.ik_solves >= jp.s.size - 1


def test_path_followers_fail_where_the_path_is_blocked(
    free: tuple[Robot, CollisionModel], walled: CollisionModel
) -> None:
    robot, _ = free
    path = LinePath(POSE_A, POSE_B)  # the tool passes through the wall
    chk = JointSpaceChecker(robot, walled)
    g = greedy_cartesian_path(robot, chk, path, rng=0, params=GreedyParams(start_attempts=2))
    assert not g.success and 0 < g.fraction < 1 and "s = " in g.reason
    assert g.q.shape[0] >= 1 and g.stats["tries"] == 2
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
    with pytest.raises(InputError, match="jump_threshold"):
        GreedyParams(jump_threshold=-1.0)
