"""Tests for planning.jerk_profile: the jerk-limited law, its limits at every step, no chatter."""

from __future__ import annotations

import numpy as np
import pytest

from planner.errors import InputError, TrajectoryCheck, VerificationError
from planner.planning.timing.jerk_profile import (
    JERK_RTOL,
    SmoothLaw,
    joint_derivatives,
    sampled_jerk,
)
from planner.planning.timing.parameterize import joint_spline, time_parameterize
from planner.planning.timing.psi_smoothing import smoothed_polyline, smoothed_psi
from planner.planning.timing.trajectory import TimeLaw, Trajectory
from planner.planning.timing.verify import verify_trajectory

VEL = np.array([1.71, 1.71, 1.75, 2.27, 2.44, 3.14, 3.14])
ACC = np.array([8.57, 8.57, 8.74, 11.36, 12.23, 15.72, 15.72])
JERK = ACC / 0.05


def smooth_path(m: int = 200) -> tuple[np.ndarray, np.ndarray]:
    s = np.linspace(0.0, 1.0, m)
    amp = np.array([0.8, 0.5, 1.0, 0.6, 0.9, 0.4, 0.7])
    return s, amp * np.sin(np.pi * s[:, None] * np.array([1, 1, 2, 1, 1, 2, 1]))


def sign_changes(a: np.ndarray, tol: float = 1e-9) -> list[int]:
    out = []
    for j in range(a.shape[1]):
        v = a[:, j][np.abs(a[:, j]) > tol]
        out.append(int(np.sum(np.diff(np.sign(v)) != 0)))
    return out


def test_sampled_jerk_is_the_step_difference_of_ddq() -> None:
    t = np.array([0.0, 0.01, 0.02, 0.025])
    ddq = np.array([[0.0, 1.0], [1.0, 1.0], [3.0, 0.0], [3.5, 0.0]])
    j = sampled_jerk(t, ddq)
    np.testing.assert_allclose(j, [[100.0, 0.0], [200.0, -100.0], [100.0, 0.0]])
    assert sampled_jerk(t[:1], ddq[:1]).shape == (0, 2)


def test_smooth_law_is_rest_to_rest_monotone_and_its_derivatives_agree() -> None:
    law = TimeLaw.from_speeds(np.linspace(0.0, 1.0, 5), [0.0, 1.0, 0.5, 1.2, 0.0])
    sl = SmoothLaw.from_law(law, 0.1, 0.05)
    assert sl.duration == pytest.approx(law.duration + 0.15)
    assert sl.optimal == law.duration
    t = np.linspace(0.0, sl.duration, 20001)
    s, sd, sdd, sddd = sl.derivatives(t)
    assert s[0] == 0.0 and s[-1] == 1.0 and sd[0] == 0.0 and sd[-1] == 0.0
    assert abs(sdd[0]) < 1e-12 and abs(sdd[-1]) < 1e-9
    assert np.all(np.diff(s) >= -1e-12) and np.all(sd >= 0.0)  # monotone to roundoff
    h = t[1] - t[0]
    np.testing.assert_allclose(np.gradient(s, h)[1:-1], sd[1:-1], atol=1e-6)
    np.testing.assert_allclose(np.gradient(sd, h)[1:-1], sdd[1:-1], atol=1e-4)
    assert np.max(np.abs(np.diff(sdd))) < 1e-2  # continuous acceleration: the jerk is bounded
    slow = sl.scaled(2.0)
    s2, sd2, sdd2, sddd2 = slow.derivatives(2.0 * t)
    np.testing.assert_allclose(sd2, sd / 2.0, atol=1e-9)
    np.testing.assert_allclose(sdd2, sdd / 4.0, atol=1e-9)
    np.testing.assert_allclose(s2, s, atol=1e-12)
    np.testing.assert_allclose(sddd2, sddd / 8.0, atol=1e-9)
    with pytest.raises(InputError, match="widths"):
        SmoothLaw.from_law(law, 0.0, 0.1)


def test_jerk_limited_timing_keeps_every_limit_at_every_step() -> None:
    s, q = smooth_path()
    traj = time_parameterize(s, q, VEL, ACC, jerk_limits=JERK)
    opt = time_parameterize(s, q, VEL, ACC)
    j = sampled_jerk(traj.t, traj.ddq)
    assert np.all(np.abs(j) <= JERK * (1 + JERK_RTOL))
    assert np.all(np.abs(traj.dq) <= VEL * (1 + 1e-6))
    assert np.all(np.abs(traj.ddq) <= ACC * (1 + 1e-6))
    np.testing.assert_allclose(traj.q, traj.path(traj.s), atol=1e-12)  # on the joint path
    assert np.all(np.diff(traj.s) >= 0.0) and traj.s[-1] == 1.0
    assert np.max(np.abs(traj.ddq[0])) == 0.0 and np.max(np.abs(traj.ddq[-1])) < 1e-6
    # no chatter: toppra's bang-bang law flips sign many times, the jerk-limited one as the
    # geometry asks (twice per joint here, a few more where two bounds meet)
    assert max(sign_changes(traj.ddq)) <= 6 < max(sign_changes(opt.ddq))
    assert traj.duration < 1.5 * opt.duration
    assert traj.law.optimal == pytest.approx(opt.duration, rel=1e-6)


@pytest.mark.parametrize("limit", [100.0, 20.0])
def test_low_jerk_limit_is_honoured(limit: float) -> None:
    s, q = smooth_path()
    jerk = np.full(7, limit)
    traj = time_parameterize(s, q, VEL, ACC, jerk_limits=jerk, control_rate=250.0)
    assert np.max(np.abs(sampled_jerk(traj.t, traj.ddq))) <= limit * (1 + JERK_RTOL)
    assert np.max(np.abs(sampled_jerk(traj.t, traj.ddq))) > 0.5 * limit  # and it binds


def test_chain_rule_matches_finite_differences() -> None:
    s, q = smooth_path()
    path = joint_spline(s, q)
    law = SmoothLaw.from_law(TimeLaw.from_speeds([0.0, 0.5, 1.0], [0.0, 1.5, 0.0]), 0.2, 0.1)
    t = np.linspace(0.0, law.duration, 40001)
    ss, sd, sdd, sddd = law.derivatives(t)
    dq, ddq, dddq = joint_derivatives(path, ss, sd, sdd, sddd)
    h = t[1] - t[0]
    np.testing.assert_allclose(np.gradient(path(ss), h, axis=0)[1:-1], dq[1:-1], atol=1e-5)
    # q(s)'s third derivative jumps at the knots: compare the jerk's integral with ddq
    from scipy.integrate import cumulative_trapezoid

    ddq_int = ddq[0] + cumulative_trapezoid(dddq, t, axis=0, initial=0.0)
    np.testing.assert_allclose(ddq_int, ddq, atol=1e-3 * np.max(np.abs(ddq)))


def test_bad_jerk_limits_are_refused() -> None:
    s, q = smooth_path()
    with pytest.raises(InputError, match="jerk_limits"):
        time_parameterize(s, q, VEL, ACC, jerk_limits=np.zeros(7))
    with pytest.raises(InputError, match="jerk_limits"):
        time_parameterize(s, q, VEL, ACC, jerk_limits=np.ones(3))


class _NoCollision:
    margin = 0.0
    self_margin = 0.0

    def clearance_q(self, q):  # type: ignore[no-untyped-def]
        class C:
            distance = np.zeros(0)
            obstacle_distance = np.zeros(0)
            self_distance = np.zeros(0)
            pair: tuple[tuple[str, str], ...] = ()

        return C()


def test_verify_fails_a_trajectory_over_its_jerk_limit() -> None:
    from planner.robot.model import load_robot

    robot = load_robot("iiwa14")
    s, q = smooth_path()
    traj = time_parameterize(s, 0.3 * q, VEL, ACC)  # toppra alone: bang-bang, high jerk
    peak = float(np.max(np.abs(sampled_jerk(traj.t, traj.ddq))))
    verify_trajectory(robot, _NoCollision(), None, traj, VEL, ACC)  # no jerk limit: passes
    verify_trajectory(robot, _NoCollision(), None, traj, VEL, ACC, np.full(7, peak * 1.001))
    with pytest.raises(VerificationError, match="jerk limit") as info:
        verify_trajectory(robot, _NoCollision(), None, traj, VEL, ACC, np.full(7, 0.5 * peak))
    assert info.value.check is TrajectoryCheck.JERK_LIMIT
    assert info.value.bound == pytest.approx(0.5 * peak)


def test_hand_built_trajectory_with_a_jerk_spike_fails() -> None:
    from planner.robot.model import load_robot

    robot = load_robot("iiwa14")
    t = np.arange(5) * 0.01
    q = np.zeros((5, 7))
    ddq = np.zeros((5, 7))
    ddq[2, 3] = 2.0  # 200 rad/s^3 in and out
    traj = Trajectory(t, t / t[-1], q, np.zeros((5, 7)), ddq, 0.01)
    with pytest.raises(VerificationError, match="joint 4 jerk limit"):
        verify_trajectory(robot, _NoCollision(), None, traj, VEL, ACC, np.full(7, 150.0))


def test_smoothed_psi_keeps_the_ends_and_rounds_the_corners() -> None:
    vs = np.linspace(0.0, 1.0, 101)
    vpsi = np.where(np.arange(101) % 2 == 0, 0.0, 0.01) + 2.0 * vs  # a zigzag polyline

    def psi_at(x: np.ndarray) -> np.ndarray:
        return np.interp(x, vs, vpsi)

    s = np.linspace(0.0, 1.0, 501)
    out = smoothed_psi(psi_at, s)
    assert out[0] == pytest.approx(vpsi[0], abs=1e-12)
    assert out[-1] == pytest.approx(vpsi[-1], abs=1e-12)
    assert np.max(np.abs(out - psi_at(s))) < 0.01
    curv = np.abs(np.diff(out, 2)) / (s[1] - s[0]) ** 2
    assert np.max(curv) < 0.1 * np.max(np.abs(np.diff(psi_at(s), 2)) / (s[1] - s[0]) ** 2)


def test_smoothed_polyline_keeps_the_ends_and_rounds_the_corner() -> None:
    from planner.planning.motion.joint_motion import densify_joint_path

    corner = np.array([[0.0] * 7, [1.0] + [0.0] * 6, [1.0, 1.0] + [0.0] * 5])
    s, q = densify_joint_path(corner, 0.01)
    out = smoothed_polyline(s, q)
    np.testing.assert_array_equal(out[0], q[0])
    np.testing.assert_array_equal(out[-1], q[-1])
    k = int(np.argmin(np.abs(s - 0.5)))  # the corner
    assert 0.01 < np.linalg.norm(out[k] - q[k]) < 0.3 / 4  # cut by less than width / 4
    away = np.abs(s - 0.5) > 0.3
    np.testing.assert_allclose(out[away], q[away], atol=1e-12)  # straight parts unchanged
