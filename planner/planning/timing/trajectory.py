"""Timed joint motion: the sampled trajectory (its time law and exact peak ratios:
`planner.planning.timing.time_law`, whose names are importable from here too)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import CubicSpline

from planner.core.types import FloatArray
from planner.errors import InputError
from planner.planning.timing.inputs import check_limits, positive_scalar
from planner.planning.timing.time_law import (
    MAX_SAMPLES,
    Law,
    TimeLaw,
    frozen,
    peak_ratios,
    quadratic_roots,
    sample_times,
)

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
    "sample_times",
]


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
