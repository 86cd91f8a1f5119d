"""Time parameterisation of joint paths with toppra, with exact velocity and acceleration checks."""

from __future__ import annotations

import contextlib
import logging
import math
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import CubicSpline

from planner.errors import InputError, NoPlanError

_LOG = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

#: Relative tolerance on the limits (the brief's contract: nothing exceeds a limit by more).
LIMIT_RTOL = 1e-6
#: The result is verified by sampling at the control rate and this many times faster.
VERIFY_OVERSAMPLING = 10
_VERIFY_TRIES = 3
#: Tolerance [rad] on the spline staying inside the position limits.
POSITION_TOL = 1e-9
#: Default toppra stage counts (number of gridpoints minus one), see `default_gridpoints`.
MIN_STAGES = 400
MAX_STAGES = 2000
#: Extra stretch applied on top of the measured overshoot so that roundoff cannot push a peak
#: back over its limit.
_SCALE_MARGIN = 1e-9
#: A stretch above this is logged as a warning (more gridpoints would give a faster motion).
_WARN_SCALE = 1.05
#: Level the ``toppra`` logger is held at while toppra runs (it logs every call at INFO/WARNING).
_TOPPRA_LOG_LEVEL = logging.ERROR


# --------------------------------------------------------------------------- time law


@dataclass(frozen=True, eq=False)
class TimeLaw:
    """Rest-to-rest time law s(t) with constant path acceleration between gridpoints.

    This is toppra's ``ParametrizeConstAccel`` output in closed form: on stage i (between
    gridpoints ``s_grid[i]`` and ``s_grid[i + 1]``) the path acceleration is ``sdd[i]``, so the
    squared path speed is linear in s and s(t) is quadratic in t.

    Attributes:
        s_grid: (G,) gridpoints in path-parameter units, strictly increasing.
        sd: (G,) path speed ds/dt at the gridpoints [1/s], non-negative.
        sdd: (G-1,) path acceleration d²s/dt² on each stage [1/s²].
        t_grid: (G,) time at each gridpoint [s], ``t_grid[0] == 0``.
    """

    s_grid: FloatArray
    sd: FloatArray
    sdd: FloatArray
    t_grid: FloatArray

    @classmethod
    def from_speeds(cls, s_grid: ArrayLike, sd: ArrayLike) -> TimeLaw:
        """Build the law from path speeds at the gridpoints (toppra's ``sd_vec``).

        Args:
            s_grid: (G,) strictly increasing gridpoints.
            sd: (G,) non-negative path speeds [1/s]; no two consecutive ones may both be zero.

        Raises:
            InputError: on bad shapes, non-finite values, negative speeds or a stall.
        """
        s_grid = np.array(s_grid, dtype=float)
        sd = np.array(sd, dtype=float)
        if s_grid.ndim != 1 or s_grid.shape != sd.shape or s_grid.size < 2:
            raise InputError(
                f"s_grid, sd: expected two 1-D arrays of the same length >= 2, got shapes "
                f"{s_grid.shape} and {sd.shape}"
            )
        if not (np.all(np.isfinite(s_grid)) and np.all(np.isfinite(sd))):
            raise InputError("s_grid, sd: expected finite values, got NaN or inf")
        ds = np.diff(s_grid)
        if np.any(ds <= 0.0):
            raise InputError("s_grid: expected strictly increasing gridpoints")
        if np.any(sd < 0.0):
            raise InputError(f"sd: expected non-negative path speeds, min is {sd.min()}")
        pair = sd[:-1] + sd[1:]
        if np.any(pair <= 0.0):
            i = int(np.argmax(pair <= 0.0))
            raise InputError(f"sd: path speed is zero at two consecutive gridpoints (stage {i})")
        sdd = (sd[1:] ** 2 - sd[:-1] ** 2) / (2.0 * ds)
        t_grid = np.concatenate(([0.0], np.cumsum(2.0 * ds / pair)))
        return cls(_frozen(s_grid), _frozen(sd), _frozen(sdd), _frozen(t_grid))

    @property
    def duration(self) -> float:
        """Total time [s]."""
        return float(self.t_grid[-1])

    def scaled(self, k: float) -> TimeLaw:
        """Return the law slowed down uniformly by ``k`` (t -> k t: speeds / k, accelerations / k²).

        Args:
            k: time stretch factor, > 0.
        """
        if not (math.isfinite(k) and k > 0.0):
            raise InputError(f"k: expected a finite time scale > 0, got {k}")
        return TimeLaw(
            self.s_grid,
            _frozen(self.sd / k),
            _frozen(self.sdd / (k * k)),
            _frozen(self.t_grid * k),
        )

    def __call__(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Evaluate the law at times ``t`` [s] (clipped to [0, duration]).

        Returns:
            (s, sd, sdd): path parameter, path speed [1/s] and path acceleration [1/s²], each
            shaped like ``t``. At a gridpoint the acceleration of the stage that starts there is
            returned (the last gridpoint takes the last stage's).
        """
        tt: FloatArray = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        i = np.clip(np.searchsorted(self.t_grid, tt, side="right") - 1, 0, self.sdd.size - 1)
        tau = tt - self.t_grid[i]
        u = self.sdd[i]
        sd = np.maximum(self.sd[i] + u * tau, 0.0)
        s = self.s_grid[i] + self.sd[i] * tau + 0.5 * u * tau * tau
        s = np.clip(s, self.s_grid[i], self.s_grid[i + 1])
        end = tt >= self.t_grid[-1]  # land exactly on the last gridpoint, not 1 ulp short
        s = np.where(end, self.s_grid[-1], s)
        sd = np.where(end, self.sd[-1], sd)
        return s, sd, u


# --------------------------------------------------------------------------- trajectory


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A joint trajectory sampled at a fixed control period (the last step may be shorter).

    Arrays are read-only. ``eq=False``: trajectories compare by identity.

    Attributes:
        t: (N,) sample times [s], ``t[0] == 0``, ``t[-1] == duration`` exactly.
        s: (N,) path parameter at each sample (the parameter of the input waypoints).
        q: (N, dof) joint positions [rad]; ``q[k] == path(s[k])``.
        dq: (N, dof) joint velocities [rad/s].
        ddq: (N, dof) joint accelerations [rad/s²].
        dt: control period [s].
        time_scale: factor by which toppra's time law was stretched to remove its overshoot of
            the limits (1.0 when none was needed).
        path: the joint spline q(s) the trajectory follows (None for a hand-built trajectory).
        law: the time law s(t) (None for a hand-built trajectory).
    """

    t: FloatArray
    s: FloatArray
    q: FloatArray
    dq: FloatArray
    ddq: FloatArray
    dt: float
    time_scale: float = 1.0
    path: CubicSpline | None = field(default=None, repr=False)
    law: TimeLaw | None = field(default=None, repr=False)

    @classmethod
    def from_law(
        cls, path: CubicSpline, law: TimeLaw, control_rate: float, time_scale: float = 1.0
    ) -> Trajectory:
        """Sample the motion q(s(t)) of a time law along a joint spline.

        Args:
            path: the joint spline q(s) (e.g. `joint_spline`).
            law: the time law s(t) over the spline's parameter range.
            control_rate: sampling rate [Hz]; samples at 0, dt, 2 dt, ... and at the duration.
            time_scale: recorded in the result (see the attribute).
        """
        dt = 1.0 / _positive_scalar(control_rate, "control_rate")
        return _sample(path, law, _sample_times(law.duration, dt), dt, time_scale)

    @property
    def duration(self) -> float:
        """Total duration [s]."""
        return float(self.t[-1] - self.t[0])

    def max_violation(self, vel_limits: ArrayLike, acc_limits: ArrayLike) -> dict[str, float]:
        """Largest use of the velocity and acceleration limits over the samples.

        Args:
            vel_limits: (dof,) symmetric joint velocity limits [rad/s], > 0.
            acc_limits: (dof,) symmetric joint acceleration limits [rad/s²], > 0.

        Returns:
            ``velocity`` / ``acceleration``: relative excess ``max |x| / limit - 1`` clipped at 0
            (0.0 means within limits); ``velocity_ratio`` / ``acceleration_ratio``: the unclipped
            ``max |x| / limit``; ``velocity_joint`` / ``acceleration_joint``: 0-based index of the
            joint where that maximum occurs.
        """
        dof = self.q.shape[1]
        vel = _limits(vel_limits, dof, "vel_limits")
        acc = _limits(acc_limits, dof, "acc_limits")
        rv = np.max(np.abs(self.dq), axis=0) / vel
        ra = np.max(np.abs(self.ddq), axis=0) / acc
        jv, ja = int(np.argmax(rv)), int(np.argmax(ra))
        return {
            "velocity": max(0.0, float(rv[jv]) - 1.0),
            "acceleration": max(0.0, float(ra[ja]) - 1.0),
            "velocity_ratio": float(rv[jv]),
            "acceleration_ratio": float(ra[ja]),
            "velocity_joint": jv,
            "acceleration_joint": ja,
        }

    def sample(self, times: ArrayLike) -> Trajectory:
        """Evaluate the same motion at other times [s] (needs ``path`` and ``law``).

        Args:
            times: 1-D increasing times within [0, duration].

        Returns:
            A Trajectory with those samples (``dt`` unchanged).
        """
        if self.path is None or self.law is None:
            raise InputError("trajectory: sample() needs the path and time law it was built from")
        times = np.asarray(times, dtype=float)
        if times.ndim != 1 or times.size == 0 or not np.all(np.isfinite(times)):
            raise InputError("times: expected a non-empty 1-D array of finite times")
        return _sample(self.path, self.law, times, self.dt, self.time_scale)

    def resample(self, rate: float) -> Trajectory:
        """Evaluate the same motion at another sampling rate [Hz] (last sample at duration)."""
        rate = _positive_scalar(rate, "rate")
        if self.path is None or self.law is None:
            raise InputError("trajectory: resample() needs the path and time law it was built from")
        return Trajectory.from_law(self.path, self.law, rate, self.time_scale)

    def peak_ratios(self, vel_limits: ArrayLike, acc_limits: ArrayLike) -> tuple[float, float]:
        """Exact continuous-time maxima of ``|dq_j| / vlim_j`` and ``|ddq_j| / alim_j``.

        Unlike `max_violation` this does not depend on the sampling (see `peak_ratios`).
        """
        if self.path is None or self.law is None:
            raise InputError("trajectory: peak_ratios() needs the path and time law")
        dof = self.q.shape[1]
        return peak_ratios(
            self.path,
            self.law,
            _limits(vel_limits, dof, "vel_limits"),
            _limits(acc_limits, dof, "acc_limits"),
        )


# --------------------------------------------------------------------------- exact checks


def peak_ratios(
    path: CubicSpline, law: TimeLaw, vel_limits: FloatArray, acc_limits: FloatArray
) -> tuple[float, float]:
    """Exact supremum over time of ``|dq_j(t)| / vlim_j`` and ``|ddq_j(t)| / alim_j``.

    On every piece between consecutive breakpoints (spline knots ∪ gridpoints) the joint
    derivative q'(s) is quadratic, q''(s) linear and the squared path speed x(s) = ṡ² linear, so
    q̈_j = q''_j x + q'_j s̈ is a quadratic in s: its maximum modulus lies at an end of the piece
    or at its vertex, and q̇_j = q'_j √x is extremal only at the ends or where q̈_j = 0 (the roots of
    that quadratic). Evaluating these candidates gives the true maxima, independent of sampling.

    Args:
        path: not-a-knot (or any) cubic spline q(s), axis 0 along s.
        law: time law over the same s range.
        vel_limits: (dof,) positive velocity limits [rad/s].
        acc_limits: (dof,) positive acceleration limits [rad/s²].

    Returns:
        (velocity ratio, acceleration ratio); a value > 1 means the limit is exceeded.
    """
    g = law.s_grid
    knots = path.x[(path.x > g[0]) & (path.x < g[-1])]
    b = np.union1d(g, knots)
    a, h = b[:-1], np.diff(b)
    stage = np.clip(np.searchsorted(g, a + 0.5 * h, side="right") - 1, 0, law.sdd.size - 1)
    u = law.sdd[stage][:, None]
    x0 = (law.sd[stage] ** 2 + 2.0 * law.sdd[stage] * (a - g[stage]))[:, None]
    d1 = path(a, 1)
    d2 = path(a, 2)
    d3 = path(a + 0.5 * h, 3)
    hh = h[:, None]
    # q̈(σ) = A0 + A1 σ + A2 σ², σ = s - a in [0, h]
    a0 = d2 * x0 + u * d1
    a1 = d3 * x0 + 3.0 * u * d2
    a2 = 2.5 * u * d3
    with np.errstate(divide="ignore", invalid="ignore"):
        vertex = np.where(a2 != 0.0, -a1 / (2.0 * a2), 0.0)
    r1, r2 = _quadratic_roots(a2, a1, a0)
    zero = np.zeros_like(a0)
    cand = [zero, np.broadcast_to(hh, a0.shape), vertex, r1, r2]
    vmax = np.zeros(d1.shape[1])
    amax = np.zeros(d1.shape[1])
    for k, sig in enumerate(cand):
        sig = np.clip(np.nan_to_num(sig, nan=0.0, posinf=0.0, neginf=0.0), 0.0, hh)
        x = np.maximum(x0 + 2.0 * u * sig, 0.0)
        dq = (d1 + d2 * sig + 0.5 * d3 * sig * sig) * np.sqrt(x)
        vmax = np.maximum(vmax, np.max(np.abs(dq), axis=0))
        if k <= 2:
            ddq = a0 + a1 * sig + a2 * sig * sig
            amax = np.maximum(amax, np.max(np.abs(ddq), axis=0))
    return float(np.max(vmax / vel_limits)), float(np.max(amax / acc_limits))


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
    vel = _limits(vel_limits, dof, "vel_limits")
    acc = _limits(acc_limits, dof, "acc_limits")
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


# --------------------------------------------------------------------------- public API


def check_continuity(s: ArrayLike, q: ArrayLike, max_step: float) -> None:
    """Check that no joint jumps by more than ``max_step`` between consecutive waypoints.

    Catches IK branch flips before timing.

    Args:
        s: (M,) path parameter of the waypoints, strictly increasing.
        q: (M, dof) joint waypoints [rad].
        max_step: largest allowed change of any joint between consecutive waypoints [rad], > 0.

    Raises:
        InputError: on malformed input.
        NoPlanError: ``reason="joint jump"``, ``s`` = the parameter of the first waypoint that
            jumps away from its predecessor (``s[i + 1]`` for the step i -> i+1).
    """
    s_arr, q_arr = _waypoints(s, q)
    max_step = _positive_scalar(max_step, "max_step")
    step = np.abs(np.diff(q_arr, axis=0))
    bad = np.any(step > max_step, axis=1)
    if np.any(bad):
        i = int(np.argmax(bad))
        j = int(np.argmax(step[i]))
        raise NoPlanError(
            f"joint {j + 1} jumps by {step[i, j]:.4g} rad (max_step {max_step:.4g}) between "
            f"s={s_arr[i]:.6g} and s={s_arr[i + 1]:.6g}",
            s=float(s_arr[i + 1]),
            reason="joint jump",
        )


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
    s_arr, q_arr = _waypoints(s, q)
    return CubicSpline(s_arr, q_arr, axis=0, bc_type="not-a-knot")


def default_gridpoints(s: ArrayLike) -> FloatArray:
    """Default toppra gridpoints for waypoints at parameters ``s``.

    Each waypoint interval is split into equal sub-steps (at least 2, more for short waypoint lists
    so that there are >= `MIN_STAGES` stages), capped at `MAX_STAGES` stages; beyond that cap a
    subset of the waypoints is used. Gridpoints follow the waypoint density (dense IK sampling
    where the path is hard) and always include the end points.
    """
    s_arr = np.asarray(s, dtype=float)
    n = s_arr.size - 1
    if n >= MAX_STAGES:
        idx = np.unique(np.round(np.linspace(0, n, MAX_STAGES + 1)).astype(int))
        return s_arr[idx].copy()
    sub = int(np.clip(MAX_STAGES // n, 1, max(2, math.ceil(MIN_STAGES / n))))
    frac = np.arange(sub) / sub
    grid = (s_arr[:-1, None] + np.diff(s_arr)[:, None] * frac).ravel()
    return np.concatenate((grid, s_arr[-1:]))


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

    Returns:
        The sampled Trajectory (t = 0, dt, 2 dt, ..., duration), starting and ending at rest at
        the first and last waypoints.

    Raises:
        InputError: malformed input (shapes, NaN, non-monotone s, non-positive limits, ...).
        NoPlanError: ``reason="joint limits"`` if the spline leaves [pos_lower, pos_upper] by more
            than 1e-9 rad (``s`` where it first does); ``reason="time parameterization failed"`` if
            toppra finds no parameterisation.
    """
    s_arr, q_arr = _waypoints(s, q)
    if s_arr[0] < 0.0 or s_arr[-1] > 1.0:
        raise InputError(f"s: expected values in [0, 1], got [{s_arr[0]:.6g}, {s_arr[-1]:.6g}]")
    dof = q_arr.shape[1]
    vel = _limits(vel_limits, dof, "vel_limits")
    acc = _limits(acc_limits, dof, "acc_limits")
    rate = _positive_scalar(control_rate, "control_rate")
    grid = _gridpoints(gridpoints, s_arr)
    variation = np.sum(np.abs(np.diff(q_arr, axis=0)), axis=0)
    if not np.any(variation > 0.0):
        raise InputError("q: the joint path does not move (all waypoints equal); nothing to time")

    path = CubicSpline(s_arr, q_arr, axis=0, bc_type="not-a-knot")
    if pos_lower is not None or pos_upper is not None:
        lo = _bounds(pos_lower, dof, "pos_lower", -np.inf)
        hi = _bounds(pos_upper, dof, "pos_upper", np.inf)
        if np.any(lo >= hi):
            j = int(np.argmax(lo >= hi))
            raise InputError(
                f"pos_lower, pos_upper: expected lower < upper, joint {j + 1} has "
                f"[{lo[j]}, {hi[j]}]"
            )
        _check_position_limits(path, lo, hi)

    t0 = time.perf_counter()
    law = _run_toppra(path, grid, vel, acc, _duration_estimate(variation, vel, acc))
    t1 = time.perf_counter()
    law, k = fit_to_limits(path, law, vel, acc)
    traj = _verified(path, law, k, rate, vel, acc)
    _LOG.debug(
        "timed %d waypoints on %d gridpoints: toppra %.1f ms, total %.1f ms, duration %.4f s",
        s_arr.size,
        grid.size,
        1e3 * (t1 - t0),
        1e3 * (time.perf_counter() - t0),
        traj.duration,
    )
    return traj


# --------------------------------------------------------------------------- internals


class _ScaledPath:
    """toppra geometric path q(σ) = spline(s0 + σ / c) on σ in [0, c (s1 - s0)] (chain rule)."""

    def __init__(self, spline: CubicSpline, s0: float, c: float, sigma_end: float) -> None:
        self._spline = spline
        self._s0 = s0
        self._c = c
        self._end = sigma_end

    def __call__(self, sigma: Any, order: int = 0) -> FloatArray:
        s = self._s0 + np.asarray(sigma, dtype=float) / self._c
        out: FloatArray = self._spline(s, order) * self._c ** (-order)
        return out

    @property
    def dof(self) -> int:
        return int(self._spline.c.shape[2])

    @property
    def path_interval(self) -> FloatArray:
        return np.array([0.0, self._end])

    @property
    def waypoints(self) -> None:
        return None


@contextlib.contextmanager
def _quiet_toppra() -> Iterator[None]:
    """Hold the ``toppra`` logger at ERROR while toppra runs, then restore its level."""
    logger = logging.getLogger("toppra")
    old = logger.level
    logger.setLevel(_TOPPRA_LOG_LEVEL)
    try:
        yield
    finally:
        logger.setLevel(old)


def _run_toppra(
    path: CubicSpline, grid: FloatArray, vel: FloatArray, acc: FloatArray, c: float
) -> TimeLaw:
    """Run TOPP-RA on the spline over ``grid`` and return the time law in s units."""
    import toppra  # local: toppra imports matplotlib.pyplot, slow for users who never time paths
    import toppra.algorithm
    import toppra.constraint

    s0, s1 = float(grid[0]), float(grid[-1])
    scale = c / (s1 - s0)
    sigma = (grid - s0) * scale
    sigma[-1] = c  # exact: toppra compares the last gridpoint with path_interval[1]
    tpath = _ScaledPath(path, s0, scale, c)
    constraints = [
        toppra.constraint.JointVelocityConstraint(np.column_stack((-vel, vel))),
        toppra.constraint.JointAccelerationConstraint(
            np.column_stack((-acc, acc)),
            discretization_scheme=toppra.constraint.DiscretizationType.Interpolation,
        ),
    ]
    try:
        with _quiet_toppra():
            algo = toppra.algorithm.TOPPRA(
                constraints,
                tpath,
                gridpoints=sigma,
                solver_wrapper="seidel",
                parametrizer="ParametrizeConstAccel",
            )
            _, sd_vec, _ = algo.compute_parameterization(0.0, 0.0)
            code = algo.problem_data.return_code
    except Exception as exc:  # toppra raises assorted ValueError/AssertionError/ToppraError
        raise NoPlanError(
            f"toppra failed: {type(exc).__name__}: {exc}", reason="time parameterization failed"
        ) from exc
    ok = code == toppra.algorithm.ParameterizationReturnCode.Ok
    if not ok or sd_vec is None or not np.all(np.isfinite(sd_vec)):
        raise NoPlanError(
            f"toppra found no time parameterization ({code})",
            reason="time parameterization failed",
        )
    sd = np.asarray(sd_vec, dtype=float) / scale
    sd[0] = sd[-1] = 0.0  # rest to rest (toppra returns these up to its 1e-8 tolerances)
    try:
        return TimeLaw.from_speeds(grid, sd)
    except InputError as exc:
        raise NoPlanError(
            f"toppra returned an unusable profile: {exc}", reason="time parameterization failed"
        ) from exc


def _sample(path: CubicSpline, law: TimeLaw, times: FloatArray, dt: float, k: float) -> Trajectory:
    s, sd, sdd = law(times)
    d1 = path(s, 1)
    q = path(s)
    dq = d1 * sd[:, None]
    ddq = path(s, 2) * (sd * sd)[:, None] + d1 * sdd[:, None]
    return Trajectory(
        _frozen(times.copy()),
        _frozen(s),
        _frozen(q),
        _frozen(dq),
        _frozen(ddq),
        float(dt),
        float(k),
        path,
        law,
    )


def _verified(
    path: CubicSpline, law: TimeLaw, k: float, rate: float, vel: FloatArray, acc: FloatArray
) -> Trajectory:
    """Sample at ``rate`` and check the samples, and a `VERIFY_OVERSAMPLING` times finer sampling,
    against the limits (relative tolerance `LIMIT_RTOL`).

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
        if worst <= 1.0 + LIMIT_RTOL:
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


def _sample_times(duration: float, dt: float) -> FloatArray:
    """0, dt, 2 dt, ... strictly below ``duration`` (by > 1e-6 dt), then ``duration`` exactly."""
    n = math.floor(duration / dt) + 1
    t = np.arange(n, dtype=float) * dt
    t = t[t < duration - 1e-6 * dt]
    return np.concatenate((t, [duration]))


def _duration_estimate(variation: FloatArray, vel: FloatArray, acc: FloatArray) -> float:
    """Slowest joint's trapezoid time over its total variation [s] (a lower bound, > 0)."""
    d = variation
    trap = np.where(d > vel * vel / acc, d / vel + vel / acc, 2.0 * np.sqrt(d / acc))
    return float(np.max(trap))


def _check_position_limits(path: CubicSpline, lo: FloatArray, hi: FloatArray) -> None:
    """Raise NoPlanError if the spline leaves [lo, hi] by more than `POSITION_TOL` anywhere."""
    x = path.x
    h = np.diff(x)[:, None]
    c3, c2, c1 = path.c[0], path.c[1], path.c[2]
    r1, r2 = _quadratic_roots(3.0 * c3, 2.0 * c2, c1)
    sig = [np.zeros_like(c1), np.broadcast_to(h, c1.shape), r1, r2]
    worst = np.full(c1.shape, -np.inf)
    where = np.zeros(c1.shape)
    for sg in sig:
        sg = np.clip(np.nan_to_num(sg, nan=0.0, posinf=0.0, neginf=0.0), 0.0, h)
        val = path.c[3] + sg * (c1 + sg * (c2 + sg * c3))
        excess = np.maximum(lo - val, val - hi)
        better = excess > worst
        worst = np.where(better, excess, worst)
        where = np.where(better, x[:-1, None] + sg, where)
    bad = worst > POSITION_TOL
    if np.any(bad):
        seg_bad = np.any(bad, axis=1)
        i = int(np.argmax(seg_bad))
        j = int(np.argmax(np.where(bad[i], worst[i], -np.inf)))
        s_bad = float(where[i, j])
        raise NoPlanError(
            f"joint {j + 1} leaves its limits [{lo[j]:.6g}, {hi[j]:.6g}] by {worst[i, j]:.3g} rad "
            f"at s={s_bad:.6g} (the spline through the waypoints overshoots)",
            s=s_bad,
            reason="joint limits",
        )


def _quadratic_roots(a: FloatArray, b: FloatArray, c: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Real roots of a x² + b x + c elementwise (NaN where none), stable formula."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        disc = b * b - 4.0 * a * c
        sq = np.sqrt(np.where(disc >= 0.0, disc, np.nan))
        qq = -0.5 * (b + np.where(b >= 0.0, sq, -sq))
        r1 = np.where(a != 0.0, qq / a, np.where(b != 0.0, -c / b, np.nan))
        r2 = np.where(qq != 0.0, c / qq, np.nan)
    return r1, r2


def _frozen(a: FloatArray) -> FloatArray:
    a = np.ascontiguousarray(a, dtype=float)
    a.setflags(write=False)
    return a


def _positive_scalar(value: Any, name: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected a positive number, got {value!r}") from None
    if not (math.isfinite(v) and v > 0.0):
        raise InputError(f"{name}: expected a finite number > 0, got {value!r}")
    return v


def _array(value: Any, name: str) -> FloatArray:
    try:
        return np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected a numeric array, got {type(value).__name__}") from None


def _waypoints(s: ArrayLike, q: ArrayLike) -> tuple[FloatArray, FloatArray]:
    s_arr = _array(s, "s")
    q_arr = _array(q, "q")
    if s_arr.ndim != 1 or s_arr.size < 2:
        raise InputError(
            f"s: expected a 1-D array of >= 2 path parameters, got shape {s_arr.shape}"
        )
    if q_arr.ndim != 2 or q_arr.shape[0] != s_arr.size or q_arr.shape[1] < 1:
        raise InputError(
            f"q: expected shape ({s_arr.size}, dof) to match s, got shape {q_arr.shape}"
        )
    if not np.all(np.isfinite(s_arr)):
        raise InputError("s: expected finite values, got NaN or inf")
    if not np.all(np.isfinite(q_arr)):
        i = int(np.argmax(~np.all(np.isfinite(q_arr), axis=1)))
        raise InputError(f"q: expected finite joint values, row {i} has NaN or inf")
    ds = np.diff(s_arr)
    if np.any(ds <= 0.0):
        i = int(np.argmax(ds <= 0.0))
        raise InputError(
            f"s: expected strictly increasing values, s[{i}]={s_arr[i]:.9g} >= "
            f"s[{i + 1}]={s_arr[i + 1]:.9g}"
        )
    return s_arr, q_arr


def _limits(value: ArrayLike, dof: int, name: str) -> FloatArray:
    arr = _array(value, name)
    if arr.shape != (dof,):
        raise InputError(f"{name}: expected shape ({dof},), got {arr.shape}")
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0.0):
        raise InputError(f"{name}: expected finite values > 0, got {arr.tolist()}")
    return arr


def _bounds(value: ArrayLike | None, dof: int, name: str, default: float) -> FloatArray:
    if value is None:
        return np.full(dof, default)
    arr = _array(value, name)
    if arr.shape != (dof,):
        raise InputError(f"{name}: expected shape ({dof},), got {arr.shape}")
    if np.any(np.isnan(arr)):
        raise InputError(f"{name}: expected numbers, got NaN in {arr.tolist()}")
    return arr


def _gridpoints(value: int | ArrayLike | None, s: FloatArray) -> FloatArray:
    if value is None:
        return default_gridpoints(s)
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        n = int(value)
        if n < 2:
            raise InputError(f"gridpoints: expected at least 2 points, got {n}")
        grid = np.linspace(s[0], s[-1], n)
        grid[-1] = s[-1]
        return grid
    grid = _array(value, "gridpoints")
    if grid.ndim != 1 or grid.size < 2 or not np.all(np.isfinite(grid)):
        raise InputError(f"gridpoints: expected a finite 1-D array of >= 2 points, got {grid!r}")
    if np.any(np.diff(grid) <= 0.0):
        raise InputError("gridpoints: expected strictly increasing values")
    if grid[0] != s[0] or grid[-1] != s[-1]:
        raise InputError(
            f"gridpoints: expected to run from s[0]={s[0]:.9g} to s[-1]={s[-1]:.9g}, got "
            f"[{grid[0]:.9g}, {grid[-1]:.9g}]"
        )
    return grid
