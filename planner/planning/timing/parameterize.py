"""Time parameterisation of joint paths with toppra, with exact velocity and acceleration checks."""

from __future__ import annotations

import dataclasses
import logging
import math
import time

import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import CubicSpline

from planner.core.types import FloatArray
from planner.errors import InputError, NoPlanError
from planner.planning.timing.inputs import (
    MAX_STAGES,
    MIN_STAGES,
    check_bounds,
    check_continuity,
    check_gridpoints,
    check_limits,
    check_waypoints,
    default_gridpoints,
    positive_scalar,
)
from planner.planning.timing.toppra_run import (
    POSITION_TOL,
    check_position_limits,
    duration_estimate,
    run_toppra,
)
from planner.planning.timing.trajectory import (
    MAX_SAMPLES,
    Law,
    TimeLaw,
    Trajectory,
    peak_ratios,
)

__all__ = [
    "LIMIT_RTOL",
    "MAX_STAGES",
    "MIN_STAGES",
    "POSITION_TOL",
    "VERIFY_OVERSAMPLING",
    "TimeLaw",
    "Trajectory",
    "check_continuity",
    "default_gridpoints",
    "fit_to_limits",
    "joint_spline",
    "peak_ratios",
    "time_parameterize",
]

_LOG = logging.getLogger(__name__)

#: Relative tolerance on the limits (the brief's contract: nothing exceeds a limit by more).
LIMIT_RTOL = 1e-6
#: The result is verified by sampling at the control rate and this many times faster.
VERIFY_OVERSAMPLING = 10
_VERIFY_TRIES = 3
#: Extra stretch applied on top of the measured overshoot so that roundoff cannot push a peak
#: back over its limit.
_SCALE_MARGIN = 1e-9
#: A stretch above this is logged as a warning (more gridpoints would give a faster motion).
_WARN_SCALE = 1.05
#: Velocity-limit fractions of the further toppra laws filtered into jerk-limited ones.
_JERK_VELOCITY_FACTORS = (0.7,)


def fit_to_limits(
    path: CubicSpline, law: TimeLaw, vel_limits: ArrayLike, acc_limits: ArrayLike
) -> tuple[TimeLaw, float]:
    """Stretch a time law uniformly so that no velocity or acceleration exceeds its limit.

    Slowing time by k divides every joint velocity by k and every joint acceleration by k², so
    k = max(1, r_v, √r_a) with the exact peak ratios of `peak_ratios` makes both peaks <= 1 (a
    1e-9 relative margin absorbs roundoff). The path is unchanged.

    Args:
        path: the joint spline q(s).
        law: the time law to check.
        vel_limits: (dof,) positive velocity limits [rad/s].
        acc_limits: (dof,) positive acceleration limits [rad/s²].

    Returns:
        (law, k): the (possibly) stretched law and the factor applied (1.0 if none needed).
    """
    dof = int(np.shape(path.c)[2])
    vel = check_limits(vel_limits, dof, "vel_limits")
    acc = check_limits(acc_limits, dof, "acc_limits")
    rv, ra = peak_ratios(path, law, vel, acc)
    k = max(1.0, rv, math.sqrt(ra))
    if k <= 1.0:
        return law, 1.0
    k *= 1.0 + _SCALE_MARGIN
    _LOG.log(
        logging.WARNING if k > _WARN_SCALE else logging.INFO,
        "toppra overshoots the limits (velocity x%.6f, acceleration x%.6f): time stretched by "
        "%.6f (duration %.4f s -> %.4f s)",
        rv,
        ra,
        k,
        law.duration,
        law.duration * k,
    )
    return law.scaled(k), k


def joint_spline(s: ArrayLike, q: ArrayLike) -> CubicSpline:
    """The joint path q(s) through the waypoints: a not-a-knot cubic spline per joint.

    Not-a-knot rather than natural: a natural spline forces q''=0 at both ends, which the true
    joint path (from exact IK) does not satisfy, and costs O(h²) accuracy near the ends; not-a-knot
    is O(h⁴) everywhere (it reproduces any cubic exactly, in particular straight lines), is C²
    (so toppra sees continuous q', q'') and passes through every waypoint exactly. Its faithfulness
    between waypoints is what keeps the tool on its Cartesian path: sample densely.

    Args:
        s: (M,) strictly increasing path parameters, M >= 2.
        q: (M, dof) joint waypoints [rad].
    """
    s_arr, q_arr = check_waypoints(s, q)
    return CubicSpline(s_arr, q_arr, axis=0, bc_type="not-a-knot")


def time_parameterize(
    s: ArrayLike,
    q: ArrayLike,
    vel_limits: ArrayLike,
    acc_limits: ArrayLike,
    *,
    control_rate: float = 100.0,
    pos_lower: ArrayLike | None = None,
    pos_upper: ArrayLike | None = None,
    gridpoints: int | ArrayLike | None = None,
    jerk_limits: ArrayLike | None = None,
) -> Trajectory:
    """Time-optimal rest-to-rest timing of a joint path within velocity and acceleration limits.

    The path is the not-a-knot cubic spline through the waypoints (`joint_spline`). toppra (TOPP-RA,
    seidel solver, joint velocity constraint plus joint acceleration constraint with the
    interpolation discretisation) computes the path speeds at the gridpoints; the result is the
    constant-path-acceleration law between gridpoints (toppra's ``ParametrizeConstAccel``). toppra
    only enforces the limits at gridpoints, so the exact peaks of the continuous trajectory are
    then computed (`peak_ratios`) and, if any limit is exceeded, time is stretched uniformly
    (`fit_to_limits`, logged at INFO). Finally the motion is sampled at ``control_rate`` and the
    samples, and a 10x finer sampling, are verified against the limits (`LIMIT_RTOL`).

    Internally toppra runs on the parameter σ = c (s - s[0]) / (s[-1] - s[0]), with c an estimate
    of the duration, so that its absolute tolerances see a path speed of order one whatever the
    path's length.

    Args:
        s: (M,) strictly increasing path parameters in [0, 1] of the waypoints, M >= 2.
        q: (M, dof) joint waypoints [rad] (dof = 7 for the arm).
        vel_limits: (dof,) symmetric joint velocity limits [rad/s], > 0.
        acc_limits: (dof,) symmetric joint acceleration limits [rad/s²], > 0.
        control_rate: sampling rate of the output [Hz], > 0.
        pos_lower: (dof,) lower joint limits [rad]; the spline must stay above them.
        pos_upper: (dof,) upper joint limits [rad]; the spline must stay below them.
        gridpoints: toppra gridpoints: None for `default_gridpoints`, an int for that many
            uniformly spaced points, or an explicit strictly increasing array from s[0] to s[-1].
        jerk_limits: (dof,) symmetric joint jerk limits [rad/s³], > 0, or None for none. When
            given, toppra's law is the bound of a jerk-limited law (`jerk_profile`): the jerk of
            the samples (`jerk_profile.sampled_jerk`) stays within them, and the accelerations
            do not chatter.

    Returns:
        The sampled Trajectory (t = 0, dt, 2 dt, ..., duration), starting and ending at rest at
        the first and last waypoints.

    Raises:
        InputError: malformed input (shapes, NaN, non-monotone s, non-positive limits, ...), or
            a trajectory needing more than MAX_SAMPLES / VERIFY_OVERSAMPLING samples.
        NoPlanError: ``reason="joint limits"`` if the spline leaves [pos_lower, pos_upper] by more
            than 1e-9 rad (``s`` where it first does); ``reason="time parameterization failed"`` if
            toppra finds no parameterisation.
    """
    s_arr, q_arr = check_waypoints(s, q)
    if s_arr[0] < 0.0 or s_arr[-1] > 1.0:
        raise InputError(f"s: expected values in [0, 1], got [{s_arr[0]:.6g}, {s_arr[-1]:.6g}]")
    dof = q_arr.shape[1]
    vel = check_limits(vel_limits, dof, "vel_limits")
    acc = check_limits(acc_limits, dof, "acc_limits")
    rate = positive_scalar(control_rate, "control_rate")
    grid = check_gridpoints(gridpoints, s_arr)
    jerk = None if jerk_limits is None else check_limits(jerk_limits, dof, "jerk_limits")
    variation = np.sum(np.abs(np.diff(q_arr, axis=0)), axis=0)
    if not np.any(variation > 0.0):
        raise InputError("q: the joint path does not move (all waypoints equal); nothing to time")

    path = CubicSpline(s_arr, q_arr, axis=0, bc_type="not-a-knot")
    if pos_lower is not None or pos_upper is not None:
        lo = check_bounds(pos_lower, dof, "pos_lower", -np.inf)
        hi = check_bounds(pos_upper, dof, "pos_upper", np.inf)
        if np.any(lo >= hi):
            j = int(np.argmax(lo >= hi))
            raise InputError(
                f"pos_lower, pos_upper: expected lower < upper, joint {j + 1} has "
                f"[{lo[j]}, {hi[j]}]"
            )
        check_position_limits(path, lo, hi)

    t0 = time.perf_counter()
    law = run_toppra(path, grid, vel, acc, duration_estimate(variation, vel, acc))
    t1 = time.perf_counter()
    law, k = fit_to_limits(path, law, vel, acc)
    n, bound = law.duration * rate, MAX_SAMPLES // VERIFY_OVERSAMPLING
    if not n < bound:  # the check below samples VERIFY_OVERSAMPLING times finer
        raise InputError(
            f"control_rate: the trajectory lasts {law.duration:.6g} s, {n:.3g} samples at "
            f"{rate:g} Hz, more than the bound of {bound:,} (lower the control rate or raise "
            "the velocity or acceleration limits)"
        )
    smooth: Law = law
    if jerk is not None:
        from planner.planning.timing.jerk_profile import jerk_limited_law

        smooth = jerk_limited_law(path, law, vel, acc, jerk, rate)
        for f in _JERK_VELOCITY_FACTORS:  # a gentler bound can filter into a shorter law
            est = duration_estimate(variation, f * vel, acc)
            slow, _ = fit_to_limits(path, run_toppra(path, grid, f * vel, acc, est), vel, acc)
            cand = jerk_limited_law(path, slow, vel, acc, jerk, rate)
            if cand.duration < smooth.duration:
                smooth = dataclasses.replace(cand, optimal=law.duration)
        if not smooth.duration * rate < bound:
            raise InputError(
                f"control_rate: the jerk-limited trajectory lasts {smooth.duration:.6g} s, more "
                f"than {bound:,} samples at {rate:g} Hz (lower the control rate or raise the "
                "limits)"
            )
    traj = _verified(path, smooth, k, rate, vel, acc, jerk)
    _LOG.debug(
        "timed %d waypoints on %d gridpoints: toppra %.1f ms, total %.1f ms, duration %.4f s",
        s_arr.size,
        grid.size,
        1e3 * (t1 - t0),
        1e3 * (time.perf_counter() - t0),
        traj.duration,
    )
    return traj


def _verified(
    path: CubicSpline,
    law: Law,
    k: float,
    rate: float,
    vel: FloatArray,
    acc: FloatArray,
    jerk: FloatArray | None = None,
) -> Trajectory:
    """Sample at ``rate`` and check the samples, and a `VERIFY_OVERSAMPLING` times finer sampling,
    against the limits (relative tolerance `LIMIT_RTOL`); with ``jerk``, also the jerk of the
    control steps (`jerk_profile.sampled_jerk`, relative tolerance `jerk_profile.JERK_RTOL`).

    The exact peaks of `fit_to_limits` already bound every sample, so this is a second line of
    defence: a violation is logged as a warning and removed by a further uniform stretch
    (at most `_VERIFY_TRIES` times) before giving up with NoPlanError.
    """
    for _ in range(_VERIFY_TRIES):
        traj = Trajectory.from_law(path, law, rate, k)
        fine = Trajectory.from_law(path, law, rate * VERIFY_OVERSAMPLING, k)
        worst = 1.0
        for sampled in (traj, fine):
            v = sampled.max_violation(vel, acc)
            worst = max(worst, v["velocity_ratio"], math.sqrt(v["acceleration_ratio"]))
        jerk_ok = True
        if jerk is not None:
            from planner.planning.timing.jerk_profile import JERK_RTOL, sampled_jerk

            rj = float(np.max(np.abs(sampled_jerk(traj.t, traj.ddq)) / jerk, initial=0.0))
            jerk_ok = rj <= 1.0 + JERK_RTOL
            if not jerk_ok:
                worst = max(worst, rj ** (1.0 / 3.0) * (1.0 + LIMIT_RTOL))
        if jerk_ok and worst <= 1.0 + LIMIT_RTOL:
            return traj
        _LOG.warning(
            "sampled trajectory exceeds the limits by %.3g (relative): time stretched by %.9f",
            worst - 1.0,
            worst,
        )
        law = law.scaled(worst * (1.0 + _SCALE_MARGIN))
        k *= worst * (1.0 + _SCALE_MARGIN)
    raise NoPlanError(
        "time parameterization failed: the sampled trajectory keeps exceeding the limits",
        reason="time parameterization failed",
    )
