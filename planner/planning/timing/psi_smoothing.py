"""Polylines rounded before timing: Ψ(s) of a path, the joints of a free motion (kept if valid)."""

from __future__ import annotations

import dataclasses
import logging
from typing import Any

import numpy as np

from planner.core.types import FloatArray
from planner.planning.timing.joint_path import JOINT_PATH_DS, MAX_JOINT_STEP

__all__ = [
    "FREE_SMOOTHING_RAD",
    "PSI_SMOOTHING_WIDTH",
    "smooth_follow",
    "smoothed_polyline",
    "smoothed_psi",
]

_LOG = logging.getLogger(__name__)


#: Width in s of the first of the two moving averages applied to the Ψ(s) polyline (the second
#: is half as wide): two vertices of the search's 0.01 grid, enough to round each corner.
PSI_SMOOTHING_WIDTH = 0.02
#: Width [rad of joint-space arc length] of the first moving average of a free motion's joint
#: polyline (at most 0.3 of its length).
FREE_SMOOTHING_RAD = 0.3
#: Points per moving-average window (midpoint rule on the piecewise-linear Ψ).
_WINDOW_POINTS = 41
#: Clearance [m] and joint-limit [rad] slack the smoothed path must keep beyond the margins.
_CLEARANCE_SLACK, _LIMIT_SLACK = 1e-4, 1e-6


def smoothed_psi(psi_at: Any, s: FloatArray, width: float = PSI_SMOOTHING_WIDTH) -> FloatArray:
    """Ψ(s) averaged over a box of ``width`` then one of ``width / 2``, at ``s`` in [0, 1].

    The polyline's corners (every vertex of the search's grid) make q'(s) a staircase and q''(s)
    a train of spikes: the sawtooth of the joint velocities. Two moving averages make Ψ C¹ with
    a bounded Ψ''. Beyond the ends Ψ is continued by point reflection (Ψ(-x) = 2 Ψ(0) - Ψ(x)), so
    the ends and their slopes are kept and no curvature is added there.

    Args:
        psi_at: Ψ(s) of the polyline (``PsiPath.psi_at``), for s in [0, 1].
        s: (N,) increasing parameters in [0, 1].
        width: width of the first box in s (> 0).
    """
    p0, p1 = float(psi_at(0.0)), float(psi_at(1.0))

    def ext(x: FloatArray) -> FloatArray:
        lo, hi = x < 0.0, x > 1.0
        y = np.clip(np.where(lo, -x, np.where(hi, 2.0 - x, x)), 0.0, 1.0)
        v: FloatArray = np.asarray(psi_at(y), dtype=float)
        return np.where(lo, 2.0 * p0 - v, np.where(hi, 2.0 * p1 - v, v))

    u = (np.arange(_WINDOW_POINTS) + 0.5) / _WINDOW_POINTS - 0.5
    u1, u2 = u * width, u * (0.5 * width)
    x = np.asarray(s, dtype=float)[:, None, None] + u1[None, :, None] + u2[None, None, :]
    return np.asarray(np.mean(ext(x), axis=(1, 2)), dtype=float)


def smoothed_polyline(
    s: FloatArray, q: FloatArray, width: float = FREE_SMOOTHING_RAD
) -> FloatArray:
    """A joint polyline q(s) with its corners rounded: each joint filtered like `smoothed_psi`.

    Args:
        s: (K,) the normalised arc length of the points, 0 to 1.
        q: (K, dof) the points [rad].
        width: width of the first box [rad of arc length]; at most 0.3 of the path.

    Returns:
        (K, dof) the rounded path at ``s``; the end points are kept (to roundoff). The caller
        checks it (a rounded corner can cut into an obstacle).
    """
    s = np.asarray(s, dtype=float)
    q = np.asarray(q, dtype=float)
    length = float(np.sum(np.linalg.norm(np.diff(q, axis=0), axis=1)))
    w = min(width / length, 0.3) if length > 0.0 else 0.3
    cols = [smoothed_psi(lambda x, j=j: np.interp(x, s, q[:, j]), s, w) for j in range(q.shape[1])]
    out = np.column_stack(cols)
    out[0], out[-1] = q[0], q[-1]
    return out


def smooth_follow(
    robot: Any, collision: Any, path: Any, fol: Any, joint_margin: float = 0.0
) -> Any:
    """The path-following plan with Ψ(s) smoothed (`smoothed_psi`), or ``fol`` itself.

    The tool stays on the path whatever Ψ is (exact IK); what can change is the joints and the
    clearance. The smoothed plan is kept only if, at every sample of its joint path (every
    `JOINT_PATH_DS`), the IK exists in the same configuration, the joints stay inside their
    limits less ``joint_margin``, no joint steps by more than `MAX_JOINT_STEP`, and the obstacle
    and self clearances keep their margins (the final check of the trajectory repeats the
    clearance at every control step).

    Args:
        robot: the arm.
        collision: the collision model (its ``clearance_q``, ``margin``, ``self_margin``).
        path: the Cartesian path.
        fol: the `PathFollow` of the search.
        joint_margin: the scene's ``limits.joint_margin`` [rad].
    """
    from planner.planning.search.types import PsiPath

    s = np.asarray(fol.s, dtype=float)
    if s.size < 3 or np.max(np.diff(s)) > 2.0 * JOINT_PATH_DS:
        return fol
    psi = smoothed_psi(fol.psi_path.psi_at, s)
    q = robot.ik_batch(path.pose(s), psi, fol.gc, on_unreachable="nan")
    why = _invalid(robot, collision, q, joint_margin)
    if why:
        _LOG.info("smoothed Ψ(s) not used: %s", why)
        return fol
    old = fol.psi_path
    new_psi = PsiPath(s, psi, old.planner_name, old.planning_time_s, old.states_checked)
    dev = float(np.max(np.abs(psi - old.psi_at(s))))
    _LOG.debug("Ψ(s) smoothed: at most %.4f rad from the polyline", dev)
    return dataclasses.replace(fol, psi_path=new_psi, q=np.asarray(q, dtype=float))


def _invalid(robot: Any, collision: Any, q: FloatArray, joint_margin: float) -> str:
    """Why the joint path q is not acceptable ("" if it is)."""
    if not np.all(np.isfinite(q)):
        return "unreachable in the configuration"
    lo = robot.lower + joint_margin - _LIMIT_SLACK
    hi = robot.upper - joint_margin + _LIMIT_SLACK
    if np.any(q < lo) or np.any(q > hi):
        return "joint limits"
    if np.max(np.abs(np.diff(q, axis=0))) > MAX_JOINT_STEP:
        return "joint step"
    c = collision.clearance_q(q)
    if len(c.distance) and (
        np.any(c.obstacle_distance < collision.margin + _CLEARANCE_SLACK)
        or np.any(c.self_distance < collision.self_margin + _CLEARANCE_SLACK)
    ):
        return "clearance"
    return ""
