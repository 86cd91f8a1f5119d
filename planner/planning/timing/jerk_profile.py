"""Jerk-limited re-timing of a time-optimal law s(t): box-filtered, stretched to the limits."""

from __future__ import annotations

import itertools
import logging
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import CubicSpline, PPoly

from planner.core.types import FloatArray
from planner.errors import InputError, NoPlanError
from planner.planning.timing.trajectory import TimeLaw

__all__ = [
    "JERK_RAMP_S",
    "JERK_RTOL",
    "SmoothLaw",
    "jerk_limited_law",
    "jerk_summary",
    "joint_derivatives",
    "sampled_jerk",
]

_LOG = logging.getLogger(__name__)


#: Ramp time [s] of the default jerk limit: each joint may go from rest to its full acceleration
#: limit in this time (jerk = acceleration / ramp; see docs/trajectories.md).
JERK_RAMP_S = 0.05
#: Relative tolerance on the jerk limit of the sampled trajectory (`sampled_jerk`).
JERK_RTOL = 1e-9
#: Margin the profile keeps below every limit, so that roundoff cannot push a sample over.
_MARGIN = 1e-6
#: Widths of the second box filter relative to the first.
_SECOND_BOX = 0.5
#: First-box widths tried, relative to the time the jerk limit needs to swing the acceleration
#: from one limit to the other (the shortest duration wins).
_WIDTH_FACTORS = (0.35, 0.5, 0.7, 1.0, 1.4, 2.0, 2.8)
#: Samples per second of the dense check that sets the stretch (besides the control steps).
_DENSE_RATE = 2000.0
_TRIES = 4


def sampled_jerk(t: ArrayLike, ddq: ArrayLike) -> FloatArray:
    """The jerk of a sampled trajectory: the finite difference of ddq between control steps.

    ``jerk[k] = (ddq[k + 1] - ddq[k]) / (t[k + 1] - t[k])``: the definition that the limit, the
    final check and summary.json use, and that anyone can recompute from trajectory.csv.

    Args:
        t: (N,) increasing sample times [s].
        ddq: (N, dof) joint accelerations [rad/s²].

    Returns:
        (N - 1, dof) jerk [rad/s³] of each step (empty for N < 2).
    """
    tt = np.asarray(t, dtype=float)
    a = np.asarray(ddq, dtype=float)
    if a.shape[0] < 2:
        return np.zeros((0, a.shape[1] if a.ndim == 2 else 0))
    out: FloatArray = np.diff(a, axis=0) / np.diff(tt)[:, None]
    return out


def joint_derivatives(
    path: CubicSpline, s: FloatArray, sd: FloatArray, sdd: FloatArray, sddd: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Joint velocity, acceleration and jerk of q(s(t)) by the chain rule.

    dq = q' ṡ, ddq = q'' ṡ² + q' s̈, dddq = q''' ṡ³ + 3 q'' ṡ s̈ + q' s⃛.

    Args:
        path: the joint spline q(s).
        s, sd, sdd, sddd: (N,) s and its first three time derivatives [1, 1/s, 1/s², 1/s³].

    Returns:
        (dq, ddq, dddq), each (N, dof) [rad/s, rad/s², rad/s³].
    """
    d1, d2, d3 = path(s, 1), path(s, 2), path(s, 3)
    v, a, j = sd[:, None], sdd[:, None], sddd[:, None]
    return d1 * v, d2 * v * v + d1 * a, d3 * v**3 + 3.0 * d2 * v * a + d1 * j


@dataclass(frozen=True, eq=False)
class SmoothLaw:
    """A time law s(t) with bounded jerk: a time-optimal law filtered by two boxes, stretched.

    With s*(τ) the time-optimal law (held at its ends outside [0, T*]) and boxes of widths
    w1, w2, the base law is σ(τ) = (s* ∗ box_w1 ∗ box_w2)(τ), τ in [0, T* + w1 + w2]: monotone,
    at rest with zero acceleration at both ends, its jerk σ⃛ = (box_w2 ∗ ṡ*)-differences / (w1 w2)
    continuous and piecewise linear. Time is then stretched by k: s(t) = σ(t / k).

    σ and its derivatives are exact: σ⁽ⁿ⁾(τ) = Σ ± B⁽ⁿ⁾(τ - c) / (w1 w2) over the four corners
    c in {0, w1, w2, w1 + w2}, with B the second antiderivative of s* (a piecewise quartic).

    Attributes:
        base: B as a PPoly over [0, T* + w1 + w2 + 1] (zero at 0).
        widths: (w1, w2) [s] in base time.
        s_range: (s at the start, s at the end).
        k: time stretch (>= 1 in practice).
        optimal: duration of the time-optimal law it was made from [s].
    """

    base: PPoly
    widths: tuple[float, float]
    s_range: tuple[float, float]
    k: float = 1.0
    optimal: float = math.nan

    @classmethod
    def from_law(cls, law: TimeLaw, w1: float, w2: float) -> SmoothLaw:
        """The base law (k = 1) of a constant-acceleration law filtered by boxes w1, w2 [s]."""
        if not (w1 > 0.0 and w2 > 0.0 and math.isfinite(w1 + w2)):
            raise InputError(f"widths: expected two finite widths > 0, got {w1}, {w2}")
        s0, s1 = float(law.s_grid[0]), float(law.s_grid[-1])
        t = np.asarray(law.t_grid, dtype=float)
        keep = np.concatenate(([True], np.diff(t) > 0.0))  # zero-length stages carry nothing
        idx = np.flatnonzero(keep[:-1])
        brk = np.concatenate((t[keep], [t[-1] + w1 + w2 + 1.0]))
        c = np.zeros((3, brk.size - 1))
        c[0, : idx.size] = 0.5 * law.sdd[idx]
        c[1, : idx.size] = law.sd[idx]
        c[2, : idx.size] = law.s_grid[idx] - s0
        c[2, -1] = s1 - s0  # held at the end
        base = PPoly(c, brk).antiderivative(2)
        return cls(base, (float(w1), float(w2)), (s0, s1), 1.0, law.duration)

    @property
    def duration(self) -> float:
        """Total time [s]."""
        return self.k * (float(self.base.x[-1]) - 1.0)

    def scaled(self, k: float) -> SmoothLaw:
        """The law slowed down by ``k`` > 0 (speeds / k, accelerations / k², jerk / k³)."""
        if not (math.isfinite(k) and k > 0.0):
            raise InputError(f"k: expected a finite time scale > 0, got {k}")
        return SmoothLaw(self.base, self.widths, self.s_range, self.k * k, self.optimal)

    def derivatives(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """s, ṡ, s̈, s⃛ at times ``t`` [s] (clipped to [0, duration]), each shaped like ``t``."""
        tt = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        tau = tt / self.k
        w1, w2 = self.widths
        out = []
        for n in range(4):
            acc = np.zeros_like(tau)
            for (a, sa), (b, sb) in itertools.product(((0.0, 1), (w1, -1)), ((0.0, 1), (w2, -1))):
                x = tau - (a + b)
                inside = x > 0.0
                acc += sa * sb * np.where(inside, self.base(np.maximum(x, 0.0), n), 0.0)
            out.append(acc / (w1 * w2) / self.k**n)
        s0, s1 = self.s_range
        s = np.clip(s0 + out[0], s0, s1)
        end = tt >= self.duration  # land exactly on the end, at rest
        s = np.where(end, s1, s)
        sd = np.where(end, 0.0, np.maximum(out[1], 0.0))
        return s, sd, out[2], out[3]

    def __call__(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(s, ṡ, s̈) at times ``t`` [s]: the interface of `TimeLaw.__call__`."""
        s, sd, sdd, _ = self.derivatives(t)
        return s, sd, sdd


def jerk_limited_law(
    path: CubicSpline,
    law: TimeLaw,
    vel: FloatArray,
    acc: FloatArray,
    jerk: FloatArray,
    rate: float,
) -> SmoothLaw:
    """The shortest `SmoothLaw` of a time-optimal law that keeps every limit, jerk included.

    For each tried first-box width w1 (`_WIDTH_FACTORS` times the time 2 A / J the jerk limit
    needs to swing a joint's acceleration between its limits; w2 = w1 / 2), the filtered law's
    peak ratios of velocity, acceleration and jerk are measured on a dense sampling and at the
    control steps, and time is stretched by k = max(1, r_v, √r_a, ∛r_j) (exact for the
    continuous motion: the stretch scales them by 1/k, 1/k², 1/k³). The shortest result wins.

    Args:
        path: the joint spline q(s).
        law: the time-optimal law (toppra's, within the velocity and acceleration limits).
        vel, acc, jerk: (dof,) limits [rad/s, rad/s², rad/s³], > 0.
        rate: control rate [Hz].

    Raises:
        NoPlanError: ``reason="time parameterization failed"`` if no width gives a finite stretch.
    """
    swing = float(np.max(2.0 * acc / jerk))
    best: SmoothLaw | None = None
    for f in _WIDTH_FACTORS:
        w1 = f * swing
        base = SmoothLaw.from_law(law, w1, _SECOND_BOX * w1)
        k = _stretch(path, base, vel, acc, jerk, rate)
        if not math.isfinite(k):
            continue
        cand = base.scaled(k)
        if best is None or cand.duration < best.duration:
            best = cand
    if best is None:
        raise NoPlanError(
            "the jerk-limited timing found no finite time stretch",
            reason="time parameterization failed",
        )
    _LOG.debug(
        "jerk-limited law: widths %.4f + %.4f s, stretch %.4f, duration %.4f s (optimal %.4f s)",
        best.widths[0],
        best.widths[1],
        best.k,
        best.duration,
        law.duration,
    )
    return best


def limit_ratios(
    path: CubicSpline,
    law: SmoothLaw,
    times: FloatArray,
    vel: FloatArray,
    acc: FloatArray,
    jerk: FloatArray,
) -> tuple[float, float, float]:
    """Largest |dq|/vel, |ddq|/acc and |dddq|/jerk at ``times`` (jerk: continuous, chain rule)."""
    s, sd, sdd, sddd = law.derivatives(times)
    dq, ddq, dddq = joint_derivatives(path, s, sd, sdd, sddd)
    return (
        float(np.max(np.abs(dq) / vel)),
        float(np.max(np.abs(ddq) / acc)),
        float(np.max(np.abs(dddq) / jerk)),
    )


def _stretch(
    path: CubicSpline,
    base: SmoothLaw,
    vel: FloatArray,
    acc: FloatArray,
    jerk: FloatArray,
    rate: float,
) -> float:
    """Time stretch k that brings the base law within the limits at the control steps.

    Velocity and acceleration are bounded on a dense sampling too (their continuous peaks
    scale exactly by 1/k and 1/k²); the jerk is the finite difference of the sampled
    accelerations (`sampled_jerk`), whose samples move with k: k is refined until they pass.
    """
    n = max(math.ceil(base.duration * _DENSE_RATE), 16) + 1
    rv, ra = _dense_ratios(path, base, np.linspace(0.0, base.duration, n), vel, acc)
    k = max(1e-3, rv, math.sqrt(ra))
    for _ in range(_TRIES + 4):
        rj = _jerk_ratio(path, base.scaled(k), rate, jerk)
        if not math.isfinite(rj):
            return math.inf
        if rj <= 1.0 - _MARGIN:
            return k
        k *= rj ** (1.0 / 3.0) * (1.0 + 10.0 * _MARGIN)
    return math.inf


def _dense_ratios(
    path: CubicSpline, law: SmoothLaw, times: FloatArray, vel: FloatArray, acc: FloatArray
) -> tuple[float, float]:
    """Largest |dq|/vel and |ddq|/acc of the law at ``times``."""
    s, sd, sdd = law(times)
    d1 = path(s, 1)
    dq = d1 * sd[:, None]
    ddq = path(s, 2) * (sd * sd)[:, None] + d1 * sdd[:, None]
    return float(np.max(np.abs(dq) / vel)), float(np.max(np.abs(ddq) / acc))


def _jerk_ratio(path: CubicSpline, law: SmoothLaw, rate: float, jerk: FloatArray) -> float:
    """Largest |sampled jerk| / limit at the control steps of the law."""
    from planner.planning.timing.trajectory import sample_times

    t = sample_times(law.duration, 1.0 / rate)
    s, sd, sdd = law(t)
    ddq = path(s, 2) * (sd * sd)[:, None] + path(s, 1) * sdd[:, None]
    j = sampled_jerk(t, ddq)
    return float(np.max(np.abs(j) / jerk)) if j.size else 0.0


def jerk_summary(traj: Any, jerk: ArrayLike, pieces: Any = ()) -> dict[str, Any]:
    """summary.json's jerk entries of a sampled trajectory.

    Args:
        traj: the whole trajectory (t [s], ddq [rad/s²]).
        jerk: (7,) the jerk limits used [rad/s³].
        pieces: the task's pieces (each with a ``trajectory``), for the time-optimal duration.

    Returns:
        ``jerk_limit_rad_s3`` (the limits), ``max_jerk_rad_s3`` (largest `sampled_jerk` per
        joint) and ``time_optimal_duration_s`` (the sum over the pieces of their time-optimal
        duration under the velocity and acceleration limits alone, toppra's).
    """
    j = sampled_jerk(traj.t, traj.ddq)
    peak = np.max(np.abs(j), axis=0) if j.size else np.zeros(np.shape(traj.ddq)[1])
    optimal = 0.0
    for p in pieces:
        law = getattr(p.trajectory, "law", None)
        optimal += float(getattr(law, "optimal", p.trajectory.duration))
    return {
        "jerk_limit_rad_s3": [float(v) for v in np.asarray(jerk, dtype=float)],
        "max_jerk_rad_s3": [round(float(v), 6) for v in peak],
        "time_optimal_duration_s": round(optimal, 6),
    }
