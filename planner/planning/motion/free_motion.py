"""A timed free motion between configurations: OMPL in joint space, smoothed, checked, toppra."""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from planner.core.types import FloatArray
from planner.errors import NoPlanError
from planner.planning.motion.joint_motion import (
    JOINT_PLANNERS,
    JointMotion,
    JointSpaceChecker,
    densify_joint_path,
    plan_joint_motion,
)
from planner.planning.search.types import SearchSettings

if TYPE_CHECKING:
    from planner.planning.timing.trajectory import Trajectory

log = logging.getLogger(__name__)

__all__ = ["DENSIFY_STEPS", "FreeMotion", "MotionLimits", "timed_free_motion"]

#: Joint-space spacing [rad] of the spline knots along the smoothed OMPL path, tried in turn:
#: a finer spacing keeps the spline closer to the checked polyline where a coarse one cuts a
#: corner into an obstacle or over a joint limit.
DENSIFY_STEPS: tuple[float, ...] = (0.05, 0.01)


@dataclass(frozen=True)
class MotionLimits:
    """The timing limits of every part of a task (free motions and paths).

    The OMPL options of free motions (planner, time limit, seed) are the search's
    (`planner.planning.search.types.SearchSettings`), passed to `timed_free_motion`.

    Attributes:
        velocity: (7,) joint velocity limits [rad/s].
        acceleration: (7,) joint acceleration limits [rad/s^2].
        control_rate: sampling rate [Hz].
        jerk: (7,) joint jerk limits [rad/s^3], or None for none (toppra's law as it is).
    """

    velocity: FloatArray
    acceleration: FloatArray
    control_rate: float = 100.0
    jerk: FloatArray | None = None


@dataclass(frozen=True, eq=False)
class FreeMotion:
    """A free motion, planned and timed.

    Attributes:
        motion: the OMPL result (simplified waypoints).
        trajectory: the timed motion; its ``s`` is the progress in [0, 1] (joint arc length).
        plan_time: OMPL planning time [s].
        timing_time: toppra time [s] (all tries).
    """

    motion: JointMotion
    trajectory: Trajectory
    plan_time: float
    timing_time: float


def _spline_valid(checker: JointSpaceChecker, s: FloatArray, q: FloatArray) -> tuple[bool, str]:
    """Whether the timing spline through (s, q) is valid at joint steps <= checker.resolution."""
    from planner.planning.timing.parameterize import joint_spline

    spline = joint_spline(s, q)
    length = float(np.sum(np.linalg.norm(np.diff(q, axis=0), axis=1)))
    n = max(2, math.ceil(2.0 * length / checker.resolution) + 1)
    qs = np.asarray(spline(np.linspace(0.0, 1.0, n)), dtype=float)
    # the spline's own steps can exceed the polyline's near a corner: refine until they do not
    while float(np.max(np.linalg.norm(np.diff(qs, axis=0), axis=1))) > checker.resolution:
        n = 2 * n - 1
        qs = np.asarray(spline(np.linspace(0.0, 1.0, n)), dtype=float)
    ok = checker.valid_batch(qs)
    if bool(np.all(ok)):
        return True, ""
    k = int(np.flatnonzero(~ok)[0])
    return False, checker.why_invalid(qs[k])


def timed_free_motion(
    checker: JointSpaceChecker,
    q_from: ArrayLike,
    q_to: ArrayLike,
    limits: MotionLimits,
    options: SearchSettings,
    *,
    pos_lower: ArrayLike,
    pos_upper: ArrayLike,
) -> FreeMotion:
    """Plan, smooth, check and time a free motion from rest at q_from to rest at q_to.

    OMPL plans in the 7-D joint space with `checker` (`plan_joint_motion`, simplified and
    B-spline smoothed by OMPL's ``simplifyMax``); the polyline is subdivided (`DENSIFY_STEPS`)
    and the not-a-knot spline through it, the path toppra times, is checked again with
    `checker` at joint steps no larger than its resolution. If the spline leaves the free space
    or the joint limits, a finer subdivision is tried. The samples at the ends are set exactly
    to q_from and q_to (the spline passes through them; this removes the last bit of roundoff).

    Args:
        checker: validity of configurations (limits, collision model).
        q_from, q_to: (7,) configurations [rad], both valid.
        limits: the timing limits.
        options: the OMPL options: `algorithm` (RRTConnect when it is not one of
            `JOINT_PLANNERS`), `time_limit` [s] of this motion, `seed`.
        pos_lower, pos_upper: (7,) hard joint limits for the timing spline [rad].

    Raises:
        NoPlanError: no motion found in time, or no smooth version of it stays valid.
    """
    from planner.planning.timing.parameterize import time_parameterize
    from planner.planning.timing.trajectory import Trajectory, frozen

    qa = np.asarray(q_from, dtype=float)
    qb = np.asarray(q_to, dtype=float)
    algorithm = options.algorithm if options.algorithm in JOINT_PLANNERS else "RRTConnect"
    t0 = time.perf_counter()
    motion = plan_joint_motion(
        checker, qa, qb, algorithm=algorithm, time_limit=options.time_limit, seed=options.seed
    )
    plan_time = time.perf_counter() - t0
    timing_time = 0.0
    why = ""
    # with a jerk limit, the polyline's corners rounded first (`smoothed_polyline`), if valid
    smooth = (True, False) if limits.jerk is not None else (False,)
    for step, rounded in ((st, r) for st in DENSIFY_STEPS for r in smooth):
        s, q = densify_joint_path(motion.q, step)
        if rounded:
            from planner.planning.timing.psi_smoothing import smoothed_polyline

            q = smoothed_polyline(s, q)
        ok, why = _spline_valid(checker, s, q)
        if not ok:
            log.debug("free motion: spline at %.3g rad knots invalid (%s)", step, why)
            continue
        t1 = time.perf_counter()
        try:
            traj = time_parameterize(
                s,
                q,
                limits.velocity,
                limits.acceleration,
                control_rate=limits.control_rate,
                pos_lower=pos_lower,
                pos_upper=pos_upper,
                jerk_limits=limits.jerk,
            )
        except NoPlanError as exc:
            timing_time += time.perf_counter() - t1
            why = str(exc)
            log.debug("free motion: timing at %.3g rad knots failed (%s)", step, why)
            continue
        timing_time += time.perf_counter() - t1
        qs = np.array(traj.q)
        qs[0], qs[-1] = qa, qb
        traj = Trajectory(
            traj.t, traj.s, frozen(qs), traj.dq, traj.ddq, traj.dt, traj.time_scale, traj.path,
            traj.law,
        )  # fmt: skip
        return FreeMotion(motion, traj, plan_time, timing_time)
    raise NoPlanError(
        f"the smoothed free motion is not valid ({why})", reason="free motion not smooth"
    )
