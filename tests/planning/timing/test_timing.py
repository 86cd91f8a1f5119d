"""Tests for planning.timing.parameterize: toppra timing in limits, exact peak checks, inputs."""

from __future__ import annotations

import dataclasses
import logging

import numpy as np
import pytest
import toppra
import toppra.algorithm
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import cumulative_trapezoid
from scipy.interpolate import CubicSpline

from planner.errors import InputError, NoPlanError
from planner.planning.timing import parameterize as timing
from planner.planning.timing.parameterize import (
    Trajectory,
    check_continuity,
    fit_to_limits,
    peak_ratios,
    time_parameterize,
)

# iiwa14-like limits [rad/s], [rad/s²]
VEL = np.array([1.71, 1.71, 1.75, 2.27, 2.44, 3.14, 3.14])
ACC = np.array([8.57, 8.57, 8.74, 11.36, 12.23, 15.72, 15.72])
RTOL = 1e-6


def sinusoid_path(m: int = 300, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    s = np.linspace(0.0, 1.0, m)
    amp = rng.uniform(0.2, 1.0, 7)
    freq = rng.uniform(0.5, 2.0, 7)
    phase = rng.uniform(0.0, 2 * np.pi, 7)
    return s, amp * np.sin(2 * np.pi * freq * s[:, None] + phase)


def line_path(m: int = 200) -> tuple[np.ndarray, np.ndarray]:
    s = np.linspace(0.0, 1.0, m)
    q0 = np.array([0.1, -0.2, 0.3, -1.0, 0.2, 0.5, -0.4])
    delta = np.array([2.0, 0.3, -0.2, 0.4, 0.1, -0.3, 0.2])  # joint 1 dominates
    return s, q0 + np.outer(s, delta)


def corner_path(m: int = 250, width: float = 0.005) -> tuple[np.ndarray, np.ndarray]:
    """Two joint-space lines joined by a corner rounded over ~``width`` of s (log-cosh blend)."""
    s = np.linspace(0.0, 1.0, m)
    x = (s - 0.5) / width
    bend = width * (np.logaddexp(x, -x) - np.log(2.0))  # ≈ |s - 0.5|
    d1 = np.array([1.0, 0.5, -0.3, 0.8, 0.2, -0.6, 0.4])
    d2 = np.array([-0.5, 0.9, 0.4, -0.2, 0.7, 0.3, -0.8])
    return s, np.outer(s, d1) + np.outer(bend, d2)


def scales_path(m: int = 400) -> tuple[np.ndarray, np.ndarray]:
    """Joint excursions from 1e-3 rad to 3 rad, non-uniform s."""
    u = np.linspace(0.0, 1.0, m)
    s = 0.5 * (1 - np.cos(np.pi * u))  # dense near the ends
    scale = np.array([3.0, 1e-3, 0.5, 1e-2, 2.0, 0.1, 1.0])
    shape = np.sin(np.pi * s[:, None] * np.arange(1, 8)) + s[:, None]
    return s, shape * scale


PATHS = {
    "sinusoid": sinusoid_path(),
    "line": line_path(),
    "corner": corner_path(),
    "scales": scales_path(),
}


@pytest.fixture(scope="module")
def timed() -> dict[str, Trajectory]:
    return {name: time_parameterize(s, q, VEL, ACC) for name, (s, q) in PATHS.items()}


def trapezoid_time(distance: float, vmax: float, amax: float) -> float:
    if distance > vmax**2 / amax:
        return distance / vmax + vmax / amax
    return 2.0 * np.sqrt(distance / amax)


# ------------------------------------------------------------------ (1) limits


@pytest.mark.parametrize("name", list(PATHS))
@pytest.mark.parametrize("factor", [1, 10])
def test_sampled_velocity_and_acceleration_within_limits(timed, name, factor):
    traj = timed[name]
    sampled = traj if factor == 1 else traj.resample(100.0 * factor)
    assert sampled.t.size >= factor * (traj.t.size - 2)
    assert np.all(np.abs(sampled.dq) <= VEL * (1 + RTOL))
    assert np.all(np.abs(sampled.ddq) <= ACC * (1 + RTOL))
    viol = sampled.max_violation(VEL, ACC)
    assert viol["velocity"] <= RTOL and viol["acceleration"] <= RTOL
    # time-optimal: some limit is (nearly) saturated
    assert max(viol["velocity_ratio"], viol["acceleration_ratio"]) > 0.98


@pytest.mark.parametrize("name", list(PATHS))
def test_exact_peaks_within_limits(timed, name):
    rv, ra = timed[name].peak_ratios(VEL, ACC)
    assert rv <= 1 + 1e-9 and ra <= 1 + 1e-9


@pytest.mark.parametrize("name", list(PATHS))
def test_derivatives_are_consistent_with_positions(timed, name):
    fine = timed[name].resample(20_000.0)
    q_int = fine.q[0] + cumulative_trapezoid(fine.dq, fine.t, axis=0, initial=0.0)
    dq_int = fine.dq[0] + cumulative_trapezoid(fine.ddq, fine.t, axis=0, initial=0.0)
    assert np.max(np.abs(q_int - fine.q)) < 1e-6
    assert np.max(np.abs(dq_int - fine.dq)) < 1e-3


# ------------------------------------------------------------------ (2) path following


@pytest.mark.parametrize("name", list(PATHS))
def test_positions_follow_the_path_at_s_of_t(timed, name):
    s_wp, q_wp = PATHS[name]
    traj = timed[name]
    ref = CubicSpline(s_wp, q_wp, axis=0, bc_type="not-a-knot")  # independently built
    assert np.max(np.abs(traj.q - ref(traj.s))) < 1e-6
    assert np.all(np.diff(traj.s) >= 0.0) and np.all(np.diff(traj.t) > 0.0)
    # the path passes through every waypoint
    assert np.max(np.abs(traj.path(s_wp) - q_wp)) < 1e-12


@pytest.mark.parametrize("name", list(PATHS))
def test_time_law_is_toppras_const_accel_parametrization(timed, name):
    s_wp, q_wp = PATHS[name]
    traj = timed[name]
    raw = traj.law.scaled(1.0 / traj.time_scale)
    ref = toppra.ParametrizeConstAccel(toppra.SplineInterpolator(s_wp, q_wp), raw.s_grid, raw.sd)
    assert abs(ref.duration - raw.duration) < 1e-9
    t = np.linspace(0.0, raw.duration, 777)
    mine = traj.sample(t * traj.time_scale)
    assert np.max(np.abs(ref(t) - mine.q)) < 1e-9
    assert np.max(np.abs(ref(t, 1) / traj.time_scale - mine.dq)) < 1e-8


@pytest.mark.parametrize("name", list(PATHS))
def test_starts_and_ends_at_waypoints_at_rest(timed, name):
    s_wp, q_wp = PATHS[name]
    traj = timed[name]
    assert traj.t[0] == 0.0 and traj.s[0] == s_wp[0] and traj.s[-1] == s_wp[-1]
    assert np.max(np.abs(traj.q[0] - q_wp[0])) < 1e-12
    assert np.max(np.abs(traj.q[-1] - q_wp[-1])) < 1e-9
    assert np.all(traj.dq[0] == 0.0) and np.max(np.abs(traj.dq[-1])) < 1e-12


def test_samples_at_control_rate_and_final_time_exactly(timed):
    traj = timed["sinusoid"]
    steps = np.diff(traj.t)
    assert traj.dt == pytest.approx(0.01)
    np.testing.assert_allclose(steps[:-1], 0.01, rtol=0, atol=1e-12)
    assert 0.0 < steps[-1] <= 0.01 + 1e-12
    assert traj.t[-1] == traj.duration == traj.law.duration
    traj2 = time_parameterize(*PATHS["sinusoid"], VEL, ACC, control_rate=250.0)
    assert traj2.duration == pytest.approx(traj.duration, abs=1e-12)
    np.testing.assert_allclose(np.diff(traj2.t)[:-1], 0.004, atol=1e-12)


# ------------------------------------------------------------------ (3) near time-optimal


def test_straight_line_duration_near_trapezoid_minimum(timed):
    _, q = PATHS["line"]
    delta = np.abs(q[-1] - q[0])
    sd_max = np.min(VEL / delta)  # path speed bound (s has length 1)
    sdd_max = np.min(ACC / delta)
    t_min = trapezoid_time(1.0, sd_max, sdd_max)
    duration = timed["line"].duration
    assert t_min * (1 - 1e-6) <= duration <= 1.05 * t_min
    assert duration == pytest.approx(t_min, rel=1e-3)  # in fact much closer than 5 %


@pytest.mark.parametrize("length", [1e-4, 1e-2, 6.0])
def test_duration_is_scale_robust(length):
    """Very short and long single-joint moves: still within 5 % of the trapezoid minimum."""
    s = np.linspace(0.0, 1.0, 60)
    q = np.zeros((60, 7))
    q[:, 3] = length * s
    traj = time_parameterize(s, q, VEL, ACC)
    t_min = trapezoid_time(length, VEL[3], ACC[3])
    assert t_min * (1 - 1e-6) <= traj.duration <= 1.05 * t_min


# ------------------------------------------------------------------ (4) overshoot fix


def test_toppra_overshoot_is_detected_and_removed(caplog):
    """toppra only enforces limits at gridpoints: on a coarse grid it overshoots between them."""
    s, q = sinusoid_path(300, seed=3)
    with caplog.at_level(logging.INFO, logger="planner.planning.timing.parameterize"):
        traj = time_parameterize(s, q, VEL, ACC, gridpoints=60)
    raw = traj.law.scaled(1.0 / traj.time_scale)
    rv, ra = peak_ratios(traj.path, raw, VEL, ACC)
    assert max(rv, np.sqrt(ra)) > 1 + 1e-4  # toppra's own law violates the limits
    assert traj.time_scale == pytest.approx(max(rv, np.sqrt(ra)), rel=1e-8)
    assert any("time stretched" in r.getMessage() for r in caplog.records)
    for rate in (100.0, 1000.0, 10_000.0):
        v = traj.resample(rate).max_violation(VEL, ACC)
        assert v["velocity"] <= RTOL and v["acceleration"] <= RTOL
    # the raw overshoot is visible by plain sampling too
    raw_fine = Trajectory.from_law(traj.path, raw, 10_000.0).max_violation(VEL, ACC)
    assert max(raw_fine["velocity"], raw_fine["acceleration"]) > 1e-5


def test_sampling_verification_catches_what_the_exact_check_misses(monkeypatch, caplog):
    """Second line of defence: with the exact peak check disabled, sampling still fixes it."""
    s, q = sinusoid_path(300, seed=3)
    monkeypatch.setattr(timing, "peak_ratios", lambda *args: (0.5, 0.5))
    with caplog.at_level(logging.WARNING, logger="planner.planning.timing.parameterize"):
        traj = time_parameterize(s, q, VEL, ACC, gridpoints=60)
    assert traj.time_scale > 1 + 1e-4
    assert any("sampled trajectory exceeds" in r.getMessage() for r in caplog.records)
    for rate in (100.0, 1000.0):
        v = traj.resample(rate).max_violation(VEL, ACC)
        assert v["velocity"] <= RTOL and v["acceleration"] <= RTOL


def test_fit_to_limits_fixes_a_too_fast_law(timed):
    traj = timed["corner"]
    fast = traj.law.scaled(0.5)  # twice as fast: velocity x2, acceleration x4
    rv, ra = peak_ratios(traj.path, fast, VEL, ACC)
    assert ra > 3.9
    fixed, k = fit_to_limits(traj.path, fast, VEL, ACC)
    assert k == pytest.approx(max(rv, np.sqrt(ra)), rel=1e-8)
    assert fixed.duration == pytest.approx(fast.duration * k, rel=1e-12)
    rv2, ra2 = peak_ratios(traj.path, fixed, VEL, ACC)
    assert rv2 <= 1 + 1e-12 and ra2 <= 1 + 1e-12 and max(rv2, ra2) > 1 - 1e-8
    same, k1 = fit_to_limits(traj.path, traj.law, VEL, ACC)
    assert k1 == 1.0 and same is traj.law


@settings(deadline=None, max_examples=10)
@given(seed=st.integers(0, 2**31 - 1), m=st.integers(5, 400))
def test_random_smooth_paths_respect_limits(seed, m):
    s, q = sinusoid_path(m, seed)
    traj = time_parameterize(s, q, VEL, ACC)
    rv, ra = traj.peak_ratios(VEL, ACC)
    assert rv <= 1 + 1e-9 and ra <= 1 + 1e-9
    assert traj.time_scale < 1.05


# ------------------------------------------------------------------ position limits


def test_spline_overshooting_position_limit_raises():
    s = np.array([0.0, 0.2, 0.45, 0.5, 0.8, 1.0])
    q = np.zeros((6, 7))
    q[:, 2] = [0.0, 0.8, 0.99, 1.0, 0.6, 0.0]  # the spline peaks between 0.5 and 0.8 above 1.0
    lower, upper = -np.ones(7), np.ones(7)
    peak = CubicSpline(s, q[:, 2])(np.linspace(0.5, 0.8, 10_001))
    assert peak.max() > 1.0 + 1e-6  # the premise
    with pytest.raises(NoPlanError) as err:
        time_parameterize(s, q, VEL, ACC, pos_lower=lower, pos_upper=upper)
    assert err.value.reason == "joint limits"
    assert 0.5 < err.value.s < 0.8
    assert "joint 3" in str(err.value)
    traj = time_parameterize(s, q, VEL, ACC, pos_lower=lower, pos_upper=upper + 0.2)
    assert np.all(traj.q <= upper + 0.2)


def test_waypoint_outside_position_limits_raises():
    s, q = line_path(50)
    upper = np.full(7, 10.0)
    upper[0] = q[30, 0]  # joint 1 increases: waypoints after 30 are above
    with pytest.raises(NoPlanError) as err:
        time_parameterize(s, q, VEL, ACC, pos_upper=upper)
    assert err.value.reason == "joint limits"
    assert s[30] <= err.value.s <= s[31]


def test_within_position_limits_passes(timed):
    s, q = PATHS["sinusoid"]
    traj = time_parameterize(s, q, VEL, ACC, pos_lower=np.full(7, -1.01), pos_upper=np.ones(7))
    assert traj.duration == pytest.approx(timed["sinusoid"].duration, rel=1e-12)


# ------------------------------------------------------------------ (6) invalid input


def _bad(**kw):
    s, q = line_path(20)
    args = {"s": s, "q": q, "vel_limits": VEL, "acc_limits": ACC}
    args.update(kw)
    return args


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (_bad(s=np.r_[0.0, 0.2, 0.1, np.linspace(0.3, 1, 17)]), "s: expected strictly increasing"),
        (_bad(s=np.linspace(0, 1, 19)), r"q: expected shape \(19, dof\)"),
        (_bad(s=np.linspace(0, 2, 20)), r"s: expected values in \[0, 1\]"),
        (_bad(s=np.linspace(0, 1, 20)[:, None]), "s: expected a 1-D array"),
        (_bad(q=np.zeros((20, 7, 1))), r"q: expected shape \(20, dof\)"),
        (_bad(q=np.full((20, 7), np.nan)), "q: expected finite"),
        (_bad(s=np.r_[0.0, np.nan, np.linspace(0.1, 1, 18)]), "s: expected finite"),
        (_bad(vel_limits=VEL[:6]), r"vel_limits: expected shape \(7,\)"),
        (_bad(vel_limits=np.r_[VEL[:6], 0.0]), "vel_limits: expected finite values > 0"),
        (_bad(acc_limits=-ACC), "acc_limits: expected finite values > 0"),
        (_bad(acc_limits=np.r_[ACC[:6], np.nan]), "acc_limits: expected finite values > 0"),
        (_bad(control_rate=0.0), "control_rate: expected a finite number > 0"),
        (_bad(control_rate=float("nan")), "control_rate"),
        (_bad(pos_lower=np.ones(7), pos_upper=np.zeros(7)), "expected lower < upper"),
        (_bad(pos_lower=np.zeros(3)), r"pos_lower: expected shape \(7,\)"),
        (_bad(gridpoints=1), "gridpoints: expected at least 2"),
        (_bad(gridpoints=np.linspace(0, 0.9, 50)), "gridpoints: expected to run from"),
        (_bad(gridpoints=np.array([0.0, 0.5, 0.4, 1.0])), "gridpoints: expected strictly"),
        (_bad(q=np.ones((20, 7))), "q: the joint path does not move"),
    ],
)
def test_invalid_input_raises_input_error(kwargs, match):
    with pytest.raises(InputError, match=match) as err:
        time_parameterize(**kwargs)
    assert isinstance(err.value, ValueError)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("max_step", [0.0, -1.0, float("nan")])
def test_check_continuity_rejects_bad_step(max_step):
    s, q = line_path(10)
    with pytest.raises(InputError, match="max_step"):
        check_continuity(s, q, max_step)


def test_max_violation_validates_limits(timed):
    with pytest.raises(InputError, match="acc_limits"):
        timed["line"].max_violation(VEL, ACC[:3])


# ------------------------------------------------------------------ toppra failure & logging


def test_toppra_failure_raises_no_plan(monkeypatch):
    def fail(self, sd_start, sd_end, return_data=False):
        self._problem_data.return_code = toppra.algorithm.ParameterizationReturnCode.ErrUnknown
        return None, None, None

    monkeypatch.setattr(toppra.algorithm.TOPPRA, "compute_parameterization", fail)
    with pytest.raises(NoPlanError) as err:
        time_parameterize(*line_path(), VEL, ACC)
    assert err.value.reason == "time parameterization failed"


def test_toppra_exception_raises_no_plan(monkeypatch):
    def boom(self, sd_start, sd_end, return_data=False):
        raise ValueError("numerical trouble")

    monkeypatch.setattr(toppra.algorithm.TOPPRA, "compute_parameterization", boom)
    with pytest.raises(NoPlanError, match="numerical trouble") as err:
        time_parameterize(*line_path(), VEL, ACC)
    assert err.value.reason == "time parameterization failed"


def test_toppra_logging_is_silenced_and_restored(caplog):
    caplog.set_level(logging.DEBUG, logger="toppra")
    time_parameterize(*sinusoid_path(50), VEL, ACC)
    assert logging.getLogger("toppra").level == logging.DEBUG
    assert not [r for r in caplog.records if r.name.startswith("toppra")]


# ------------------------------------------------------------------ result object & speed


def test_trajectory_is_frozen(timed):
    traj = timed["line"]
    with pytest.raises(dataclasses.FrozenInstanceError):
        traj.dt = 0.5  # type: ignore[misc]
    with pytest.raises(ValueError):
        traj.q[0, 0] = 1.0
    assert traj.q.shape == (traj.t.size, 7) == traj.ddq.shape
    assert traj.s.shape == traj.t.shape
