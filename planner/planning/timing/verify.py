"""Independent final check of a timed plan at every control step: limits, path, clearance."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from planner.core.poses import pose_error
from planner.errors import TrajectoryCheck, VerificationError
from planner.planning.paths.spec import CartesianPath
from planner.robot.model import Robot

__all__ = ["LIMIT_TOL_REL", "PATH_TOL_M", "PATH_TOL_RAD", "verify_trajectory"]

#: Tolerances of the final check of the sampled trajectory: tool position [m] and rotation [rad]
#: off the path, relative excess of a velocity or acceleration limit.
PATH_TOL_M, PATH_TOL_RAD, LIMIT_TOL_REL = 1e-4, 1e-3, 1e-6


def verify_trajectory(
    robot: Robot,
    collision: Any,
    path: CartesianPath | None,
    traj: Any,
    vel: NDArray[np.float64],
    acc: NDArray[np.float64],
    jerk: NDArray[np.float64] | None = None,
) -> tuple[float, tuple[float, float]]:
    """Check every control step: limits, tool on the path, clearance by coal.

    With ``jerk`` (rad/s³), the jerk of every step (`jerk_profile.sampled_jerk`: the difference
    of consecutive accelerations over their time step) is checked too, to `jerk_profile.JERK_RTOL`.

    Returns:
        (min clearance [m], (max position error [m], max rotation error [rad])); without a
        path (a free motion) the tool is not checked and its errors are 0.

    Raises:
        VerificationError: a check fails (an InternalError, exit code 1: the plan was built from
            certified sets, so a failure is a bug upstream; the plan is not returned). Its
            ``check``, ``t``, ``joint``, ``value``, ``bound`` and ``pair`` say what failed.
    """
    q, dq, ddq = traj.q, traj.dq, traj.ddq
    t = np.asarray(traj.t, dtype=float)
    tol_q = 1e-9
    lo, hi = robot.lower - tol_q, robot.upper + tol_q
    bad = (q < lo) | (q > hi)
    if np.any(bad):
        i, j = (int(k) for k in np.argwhere(bad)[0])
        bound = float(lo[j] if q[i, j] < lo[j] else hi[j])
        _fail(TrajectoryCheck.POSITION_LIMIT, t[i], j, float(q[i, j]), bound, "rad")
    for check, x, limit, unit in (
        (TrajectoryCheck.VELOCITY_LIMIT, dq, vel, "rad/s"),
        (TrajectoryCheck.ACCELERATION_LIMIT, ddq, acc, "rad/s^2"),
    ):
        over = np.abs(x) > np.asarray(limit) * (1 + LIMIT_TOL_REL)
        if np.any(over):
            i, j = (int(k) for k in np.argwhere(over)[0])
            _fail(check, t[i], j, float(abs(x[i, j])), float(np.asarray(limit)[j]), unit)
    if jerk is not None:
        from planner.planning.timing.jerk_profile import JERK_RTOL, sampled_jerk

        jk = sampled_jerk(t, ddq)
        over = np.abs(jk) > np.asarray(jerk) * (1 + JERK_RTOL)
        if np.any(over):
            i, j = (int(k) for k in np.argwhere(over)[0])
            bound = float(np.asarray(jerk)[j])
            _fail(TrajectoryCheck.JERK_LIMIT, t[i], j, float(abs(jk[i, j])), bound, "rad/s^3")
    path_err = (0.0, 0.0)
    if path is not None:
        pe, re = pose_error(robot.fk_batch(q), path.pose(np.clip(traj.s, 0.0, 1.0)))
        path_err = (float(np.max(pe)), float(np.max(re)))
        off = (pe > PATH_TOL_M) | (re > PATH_TOL_RAD)
        if np.any(off):
            i = int(np.flatnonzero(off)[0])
            raise VerificationError(
                f"trajectory check: the tool leaves the path by {path_err[0]:.2e} m / "
                f"{path_err[1]:.2e} rad (first at t = {t[i]:.3f} s)",
                TrajectoryCheck.PATH,
                t=float(t[i]),
                value=path_err[0],
                bound=PATH_TOL_M,
            )
    c = collision.clearance_q(q)
    min_clear = float(np.min(c.obstacle_distance)) if len(c.distance) else float("inf")
    low = (c.obstacle_distance < collision.margin - 1e-6) | (
        c.self_distance < collision.self_margin - 1e-6
    )
    if np.any(low):
        i = int(np.flatnonzero(low)[0])
        obstacle = bool(c.obstacle_distance[i] < collision.margin - 1e-6)
        kind = "obstacle" if obstacle else "self"
        value = float(c.obstacle_distance[i] if obstacle else c.self_distance[i])
        bound = float(collision.margin if obstacle else collision.self_margin)
        # the attaining pair is the overall nearest one: name it when it is of this kind
        named = (c.obstacle_distance[i] <= c.self_distance[i]) == obstacle
        pair = (str(c.pair[i][0]), str(c.pair[i][1])) if named else ("", "")
        where = f" ({pair[0]} / {pair[1]})" if named else ""
        raise VerificationError(
            f"trajectory check: {kind} clearance {value:.4f} m below the margin {bound:g} m at "
            f"t = {t[i]:.3f} s{where}",
            TrajectoryCheck.CLEARANCE,
            t=float(t[i]),
            value=value,
            bound=bound,
            pair=pair,
        )
    return min_clear, path_err


def _fail(check: TrajectoryCheck, t: float, j: int, value: float, bound: float, unit: str) -> None:
    """Raise the VerificationError of a joint limit check (joint index ``j`` 0-based)."""
    raise VerificationError(
        f"trajectory check: joint {j + 1} {check.value} violated at t = {t:.3f} s "
        f"({value:.6g} {unit}, bound {bound:.6g})",
        check,
        t=float(t),
        joint=j + 1,
        value=value,
        bound=bound,
    )
