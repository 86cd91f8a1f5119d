"""bench.numik: convergence to 1e-9 within limits, restarts, rejection loop, seeding."""

from __future__ import annotations

import math

import numpy as np
import pytest
from bench.numik import NumIKParams, _project, numerical_ik
from conftest import random_in_limits
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.core.poses import pose_error
from planner.errors import InputError
from planner.robot.model import Robot, load_robot

TOL = 1e-9


def test_random_reachable_poses_converge_within_limits(iiwa: Robot) -> None:
    rng = np.random.default_rng(101)
    qs = random_in_limits(iiwa, 200, seed=100)
    restarts = []
    for q in qs:
        T = iiwa.fk(q)
        res = numerical_ik(iiwa, T, rng=rng)
        assert res.success, res
        assert res.q is not None
        dp, dr = pose_error(iiwa.fk(res.q), T)  # checked again, independently of the solver
        assert dp < TOL and dr < TOL, (dp, dr)
        assert res.pos_error_m < TOL and res.rot_error_rad < TOL
        assert bool(iiwa.within_limits(res.q)), res.q
        assert res.accept_calls == 0 and res.time_s > 0 and res.iterations >= 1
        restarts.append(res.restarts)
    # the default tuning solves most poses from the first random start
    assert np.mean(restarts) < 1.0, np.mean(restarts)


def test_start_at_a_solution_needs_no_iteration(iiwa: Robot) -> None:
    q = np.array([0.3, -0.7, 1.1, 1.4, -0.4, 0.9, 2.0])
    res = numerical_ik(iiwa, iiwa.fk(q), rng=0, q0=q)
    assert res.success and res.iterations == 0 and res.restarts == 0
    assert res.q is not None
    np.testing.assert_allclose(res.q, q, atol=1e-12)


def test_joints_on_their_limits(iiwa: Robot) -> None:
    rng = np.random.default_rng(7)
    for k in range(20):
        q = rng.uniform(iiwa.lower, iiwa.upper)
        at = rng.random(7) < 0.4
        q = np.where(at, np.where(rng.random(7) < 0.5, iiwa.lower, iiwa.upper), q)
        T = iiwa.fk(q)
        res = numerical_ik(iiwa, T, rng=k)
        assert res.success and res.q is not None
        assert bool(iiwa.within_limits(res.q))
        assert max(pose_error(iiwa.fk(res.q), T)) < TOL


def test_accept_rejection_is_honoured(iiwa: Robot) -> None:
    T = iiwa.fk(np.array([0.2, 0.6, -0.3, -1.2, 0.5, 1.0, 0.0]))
    seen: list[np.ndarray] = []

    def accept(q: np.ndarray) -> bool:
        seen.append(q.copy())
        return len(seen) >= 3  # reject the first two solutions

    res = numerical_ik(iiwa, T, rng=3, accept=accept)
    assert res.success and res.accept_calls == 3 and res.restarts >= 2
    assert res.q is not None
    np.testing.assert_array_equal(res.q, seen[-1])
    for q in seen:  # every solution offered to accept was converged and within limits
        assert max(pose_error(iiwa.fk(q), T)) < TOL and bool(iiwa.within_limits(q))

    # a predicate on the configuration: only solutions with joint 1 negative are accepted
    res = numerical_ik(iiwa, T, rng=4, accept=lambda q: bool(q[0] < 0.0))
    assert res.success and res.q is not None and res.q[0] < 0.0


def test_accept_rejecting_everything_fails(iiwa: Robot) -> None:
    T = iiwa.fk(np.array([0.2, 0.6, -0.3, -1.2, 0.5, 1.0, 0.0]))
    res = numerical_ik(iiwa, T, rng=5, max_restarts=6, accept=lambda q: False)
    assert not res.success and res.q is None
    assert res.restarts == 6 and 1 <= res.accept_calls <= 7


def test_seeded_reproducibility(iiwa: Robot) -> None:
    qs = random_in_limits(iiwa, 10, seed=8)
    for seed in (0, 1):
        a = [numerical_ik(iiwa, iiwa.fk(q), rng=np.random.default_rng(seed)) for q in qs]
        b = [numerical_ik(iiwa, iiwa.fk(q), rng=np.random.default_rng(seed)) for q in qs]
        for x, y in zip(a, b, strict=True):
            assert x.q is not None and y.q is not None
            np.testing.assert_array_equal(x.q, y.q)
            assert (x.restarts, x.iterations) == (y.restarts, y.iterations)
    # an int seed is the same as default_rng(seed)
    T = iiwa.fk(qs[0])
    x = numerical_ik(iiwa, T, rng=11)
    y = numerical_ik(iiwa, T, rng=np.random.default_rng(11))
    assert x.q is not None and y.q is not None
    np.testing.assert_array_equal(x.q, y.q)


def test_unreachable_pose_fails_cleanly(iiwa: Robot) -> None:
    T = np.eye(4)
    T[:3, 3] = [1.5, 0.0, 0.4]
    res = numerical_ik(iiwa, T, rng=0, max_restarts=3, max_iters=60)
    assert not res.success and res.q is None and res.restarts == 3
    assert res.pos_error_m > 0.1  # the best iterate is still far away


def test_world_frame_with_base_transform() -> None:
    base = np.eye(4)
    c, s = math.cos(0.7), math.sin(0.7)
    base[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    base[:3, 3] = [0.4, -0.2, 0.8]
    robot = load_robot(base=base)
    for q in random_in_limits(robot, 20, seed=9):
        T = robot.fk(q)
        res = numerical_ik(robot, T, rng=1)
        assert res.success and res.q is not None
        assert max(pose_error(robot.fk(res.q), T)) < TOL


def test_other_urdf_conventions(drake: Robot) -> None:
    """Drake's iiwa 14 (different frames, reversed joint axes) converges the same way."""
    rng = np.random.default_rng(12)
    for q in random_in_limits(drake, 30, seed=13):
        T = drake.fk(q)
        res = numerical_ik(drake, T, rng=rng)
        assert res.success and res.q is not None
        assert bool(drake.within_limits(res.q))
        assert max(pose_error(drake.fk(res.q), T)) < TOL


def test_without_limits_reaches_the_pose(iiwa: Robot) -> None:
    for q in random_in_limits(iiwa, 20, seed=10):
        T = iiwa.fk(q)
        res = numerical_ik(iiwa, T, rng=2, within_limits=False)
        assert res.success and res.q is not None
        assert max(pose_error(iiwa.fk(res.q), T)) < TOL


def test_tuning_changes_the_iteration(iiwa: Robot) -> None:
    T = iiwa.fk(np.array([1.0, -1.2, 0.5, 1.5, -2.0, -0.8, 1.0]))
    q0 = np.zeros(7)
    fast = numerical_ik(iiwa, T, rng=0, q0=q0)
    slow = numerical_ik(iiwa, T, rng=0, q0=q0, params=NumIKParams(max_step=0.05))
    assert fast.success and slow.success
    assert slow.iterations > fast.iterations  # 0.05 rad steps need many more iterations


@pytest.mark.parametrize(
    "kwargs",
    [
        {"q0": np.zeros(6)},
        {"q0": np.full(7, np.nan)},
        {"max_restarts": -1},
        {"max_iters": 0},
        {"tol": 0.0},
        {"damping": -1.0},
    ],
)
def test_bad_input(iiwa: Robot, kwargs: dict[str, object]) -> None:
    with pytest.raises(InputError):
        numerical_ik(iiwa, np.eye(4), rng=0, **kwargs)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    "kwargs",
    [{"max_step": 0.0}, {"polish_below": -1.0}, {"stall_iters": 0}, {"stall_ratio": 1.5}],
)
def test_bad_params(kwargs: dict[str, float]) -> None:
    with pytest.raises(InputError):
        NumIKParams(**kwargs)  # type: ignore[arg-type]


def test_bad_pose(iiwa: Robot) -> None:
    with pytest.raises(InputError):
        numerical_ik(iiwa, np.ones((4, 4)), rng=0)
    with pytest.raises(InputError):
        numerical_ik(iiwa, np.eye(3), rng=0)


@settings(deadline=None, max_examples=200)
@given(
    st.lists(st.floats(-20.0, 20.0, allow_nan=False, allow_infinity=False), min_size=7, max_size=7)
)
def test_projection_lands_in_limits_and_keeps_inside_points(vals: list[float]) -> None:
    lo = np.array([-2.97, -2.09, -2.97, -2.09, -2.97, -2.09, -3.05])
    hi = -lo
    hi[3] = 1.0  # an asymmetric one
    bounded = np.ones(7, dtype=bool)
    q = np.array(vals)
    out = q.copy()
    _project(out, lo, hi, bounded)
    assert np.all(out >= lo) and np.all(out <= hi)
    # an angle that is within the limits modulo 2 pi is moved by a multiple of 2 pi only
    w = lo + np.mod(q - lo, 2 * np.pi)
    inside = w <= hi
    k = (out[inside] - q[inside]) / (2 * np.pi)
    np.testing.assert_allclose(k, np.round(k), atol=1e-9)
    # one outside goes to the limit nearer on the circle
    for j in np.flatnonzero(~inside):
        d_lo = (lo[j] - w[j]) % (2 * np.pi)
        d_hi = (w[j] - hi[j]) % (2 * np.pi)
        assert out[j] == (lo[j] if d_lo < d_hi else hi[j])


def test_limit_margin_keeps_solutions_inside(iiwa: Robot) -> None:
    rng = np.random.default_rng(5)
    m = 0.05
    for k in range(20):
        q = rng.uniform(iiwa.lower + m, iiwa.upper - m)
        T = iiwa.fk(q)
        res = numerical_ik(iiwa, T, rng=k, params=NumIKParams(limit_margin=m))
        assert res.success and res.q is not None
        assert np.all(res.q >= iiwa.lower + m - 1e-12) and np.all(res.q <= iiwa.upper - m + 1e-12)
        assert max(pose_error(iiwa.fk(res.q), T)) < 1e-9
    with pytest.raises(InputError, match="limit_margin"):
        NumIKParams(limit_margin=-0.1)
