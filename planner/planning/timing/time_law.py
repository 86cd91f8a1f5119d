"""The time law s(t) of a timed path: toppra's in closed form (`TimeLaw`), the `Law` protocol
that the jerk-limited law follows too, and the exact peak ratios of a law on a spline."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import CubicSpline

from planner.core.types import FloatArray
from planner.errors import InputError

__all__ = [
    "MAX_SAMPLES",
    "Law",
    "TimeLaw",
    "frozen",
    "peak_ratios",
    "quadratic_roots",
    "sample_times",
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
