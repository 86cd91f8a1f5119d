"""Independent final check of a timed plan at every control step: limits, path, clearance."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from planner.core.poses import pose_error
from planner.errors import PlannerError
from planner.planning.paths import CartesianPath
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
) -> tuple[float, tuple[float, float]]:
    """Check every control step: limits, tool on the path, clearance by coal.

    Returns:
        (min clearance [m], (max position error [m], max rotation error [rad])); without a
        path (a free motion) the tool is not checked and its errors are 0.

    Raises:
        PlannerError: a check fails (a bug somewhere upstream: the plan is not returned).
    """
    q, dq, ddq = traj.q, traj.dq, traj.ddq
    tol_q = 1e-9
    if np.any(q < robot.lower - tol_q) or np.any(q > robot.upper + tol_q):
        raise PlannerError("trajectory check: a joint leaves its position limits")
    if np.any(np.abs(dq) > vel * (1 + LIMIT_TOL_REL)):
        raise PlannerError("trajectory check: a joint exceeds its velocity limit")
    if np.any(np.abs(ddq) > acc * (1 + LIMIT_TOL_REL)):
        raise PlannerError("trajectory check: a joint exceeds its acceleration limit")
    path_err = (0.0, 0.0)
    if path is not None:
        pe, re = pose_error(robot.fk_batch(q), path.pose(np.clip(traj.s, 0.0, 1.0)))
        path_err = (float(np.max(pe)), float(np.max(re)))
    if path_err[0] > PATH_TOL_M or path_err[1] > PATH_TOL_RAD:
        raise PlannerError(
            f"trajectory check: the tool leaves the path by {path_err[0]:.2e} m / "
            f"{path_err[1]:.2e} rad"
        )
    c = collision.clearance_q(q)
    min_clear = float(np.min(c.obstacle_distance)) if len(c.distance) else float("inf")
    low = (c.obstacle_distance < collision.margin - 1e-6) | (
        c.self_distance < collision.self_margin - 1e-6
    )
    if np.any(low):
        i = int(np.flatnonzero(low)[0])
        raise PlannerError(
            f"trajectory check: clearance {c.distance[i]:.4f} m below the margin at t = "
            f"{traj.t[i]:.3f} s ({c.pair[i][0]} / {c.pair[i][1]})"
        )
    return min_clear, path_err
