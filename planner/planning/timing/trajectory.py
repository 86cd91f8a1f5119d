"""Timed joint motion: the time law s(t), the sampled trajectory, its exact peak ratios."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import CubicSpline

from planner.core.types import FloatArray
from planner.errors import InputError
from planner.planning.timing.inputs import check_limits, positive_scalar

__all__ = [
    "MAX_SAMPLES",
    "Law",
    "TimeLaw",
    "Trajectory",
    "concatenate",
    "frozen",
    "peak_ratios",
    "quadratic_roots",
    "sample_law",
]

#: Most samples one sampling of a trajectory may have (memory bound: each sample holds 22
#: floats per joint set); `planning.timing.parameterize` refuses output rates that would need more.
MAX_SAMPLES = 1_000_000


class Law(Protocol):
    """A rest-to-rest time law s(t): `TimeLaw`, or a jerk-limited one (`jerk_profile.SmoothLaw`)."""

    @property
    def duration(self) -> float:
        """Total time [s]."""
        ...

    def scaled(self, k: float) -> Law:
        """The law slowed down uniformly by ``k``."""
        ...

    def __call__(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(s, ṡ, s̈) at times ``t`` [s]."""
        ...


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

        The stage accelerations and gridpoint times are those of toppra's own
        ``toppra.parametrizer.ParametrizeConstAccel`` (its ``_us`` and ``_ts``, computed in its
        constructor: toppra 0.6.10 has no public accessor for them); the inputs are validated
        here first, so that toppra never divides by a zero speed pair.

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
        from planner.planning.timing.toppra_import import import_toppra

        ParametrizeConstAccel = import_toppra().parametrizer.ParametrizeConstAccel

        # The geometric path is only stored by the parametrizer (for its __call__): not needed.
        ref = ParametrizeConstAccel(None, s_grid, sd)
        sdd = np.asarray(ref._us, dtype=float)
        t_grid = np.asarray(ref._ts, dtype=float)
        return cls(frozen(s_grid), frozen(sd), frozen(sdd), frozen(t_grid))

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
            frozen(self.sd / k),
            frozen(self.sdd / (k * k)),
            frozen(self.t_grid * k),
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
    law: Law | None = field(default=None, repr=False)

    @classmethod
    def from_law(
        cls, path: CubicSpline, law: Law, control_rate: float, time_scale: float = 1.0
    ) -> Trajectory:
        """Sample the motion q(s(t)) of a time law along a joint spline.

        Args:
            path: the joint spline q(s) (e.g. `joint_spline`).
            law: the time law s(t) over the spline's parameter range.
            control_rate: sampling rate [Hz]; samples at 0, dt, 2 dt, ... and at the duration.
            time_scale: recorded in the result (see the attribute).
        """
        dt = 1.0 / positive_scalar(control_rate, "control_rate")
        return sample_law(path, law, sample_times(law.duration, dt), dt, time_scale)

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
        vel = check_limits(vel_limits, dof, "vel_limits")
        acc = check_limits(acc_limits, dof, "acc_limits")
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
        return sample_law(self.path, self.law, times, self.dt, self.time_scale)

    def resample(self, rate: float) -> Trajectory:
        """Evaluate the same motion at another sampling rate [Hz] (last sample at duration)."""
        rate = positive_scalar(rate, "rate")
        if self.path is None or self.law is None:
            raise InputError("trajectory: resample() needs the path and time law it was built from")
        return Trajectory.from_law(self.path, self.law, rate, self.time_scale)

    def peak_ratios(self, vel_limits: ArrayLike, acc_limits: ArrayLike) -> tuple[float, float]:
        """Exact continuous-time maxima of ``|dq_j| / vlim_j`` and ``|ddq_j| / alim_j``.

        Unlike `max_violation` this does not depend on the sampling (see `peak_ratios`).
        """
        if self.path is None or not isinstance(self.law, TimeLaw):
            raise InputError("trajectory: peak_ratios() needs the path and a toppra time law")
        dof = self.q.shape[1]
        return peak_ratios(
            self.path,
            self.law,
            check_limits(vel_limits, dof, "vel_limits"),
            check_limits(acc_limits, dof, "acc_limits"),
        )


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
    r1, r2 = quadratic_roots(a2, a1, a0)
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


def concatenate(parts: Sequence[Trajectory]) -> tuple[Trajectory, NDArray[np.int64]]:
    """One trajectory from rest-to-rest parts played one after the other.

    Each part must start where the previous one ended (same q, both at rest, to 1e-9). The
    first sample of every later part repeats the last one of the part before and is dropped;
    times are shifted so that the parts follow each other. A single part is returned as is.

    Args:
        parts: one or more trajectories with the same control period.

    Returns:
        (trajectory, part): the joined trajectory (no spline or time law: ``path`` and ``law``
        are None unless there is one part) and (N,) the index of the part of each sample.

    Raises:
        InputError: no parts, different control periods, or parts that do not join at rest.
    """
    if not parts:
        raise InputError("parts: expected at least one trajectory, got none")
    if len(parts) == 1:
        return parts[0], np.zeros(parts[0].t.size, dtype=np.int64)
    dt = parts[0].dt
    t, s, q, dq, ddq, idx = [], [], [], [], [], []
    offset = 0.0
    for i, p in enumerate(parts):
        if p.dt != dt:
            raise InputError(f"parts[{i}]: control period {p.dt} differs from {dt}")
        k0 = 0
        if i > 0:
            prev = parts[i - 1]
            gap = float(np.max(np.abs(p.q[0] - prev.q[-1])))
            rest = float(max(np.max(np.abs(p.dq[0])), np.max(np.abs(prev.dq[-1]))))
            if gap > 1e-9 or rest > 1e-9:
                raise InputError(
                    f"parts[{i}]: does not start where parts[{i - 1}] ends at rest "
                    f"(joint gap {gap:.3g} rad, speed {rest:.3g} rad/s)"
                )
            k0 = 1
        t.append(p.t[k0:] + offset)
        s.append(p.s[k0:])
        q.append(p.q[k0:])
        dq.append(p.dq[k0:])
        ddq.append(p.ddq[k0:])
        idx.append(np.full(p.t.size - k0, i, dtype=np.int64))
        offset += p.duration
    joined = Trajectory(
        frozen(np.concatenate(t)),
        frozen(np.concatenate(s)),
        frozen(np.vstack(q)),
        frozen(np.vstack(dq)),
        frozen(np.vstack(ddq)),
        float(dt),
        float(max(p.time_scale for p in parts)),
    )
    return joined, np.concatenate(idx)


def sample_law(path: CubicSpline, law: Law, times: FloatArray, dt: float, k: float) -> Trajectory:
    """The Trajectory of the motion q(s(t)) at ``times`` [s]."""
    s, sd, sdd = law(times)
    d1 = path(s, 1)
    q = path(s)
    dq = d1 * sd[:, None]
    ddq = path(s, 2) * (sd * sd)[:, None] + d1 * sdd[:, None]
    return Trajectory(
        frozen(times.copy()),
        frozen(s),
        frozen(q),
        frozen(dq),
        frozen(ddq),
        float(dt),
        float(k),
        path,
        law,
    )


def sample_times(duration: float, dt: float) -> FloatArray:
    """0, dt, 2 dt, ... strictly below ``duration`` (by > 1e-6 dt), then ``duration`` exactly.

    Raises:
        InputError: more than :data:`MAX_SAMPLES` samples would be needed.
    """
    if not duration / dt < MAX_SAMPLES:
        raise InputError(
            f"control_rate: {duration:.6g} s at {1.0 / dt:.6g} Hz needs more than "
            f"{MAX_SAMPLES:,} samples"
        )
    n = math.floor(duration / dt) + 1
    t = np.arange(n, dtype=float) * dt
    t = t[t < duration - 1e-6 * dt]
    return np.concatenate((t, [duration]))


def quadratic_roots(a: FloatArray, b: FloatArray, c: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Real roots of a x² + b x + c elementwise (NaN where none), stable formula."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        disc = b * b - 4.0 * a * c
        sq = np.sqrt(np.where(disc >= 0.0, disc, np.nan))
        qq = -0.5 * (b + np.where(b >= 0.0, sq, -sq))
        r1 = np.where(a != 0.0, qq / a, np.where(b != 0.0, -c / b, np.nan))
        r2 = np.where(qq != 0.0, c / qq, np.nan)
    return r1, r2


def frozen(a: FloatArray) -> FloatArray:
    """A read-only contiguous float copy (or view) of the array."""
    a = np.ascontiguousarray(a, dtype=float)
    a.setflags(write=False)
    return a
