"""Numerical IK baseline: Pinocchio damped-least-squares CLIK with joint limits and restarts.

An ``accept`` hook serves the caller's rejection loop (paper section VI: "solve the joint
angles, then repeatedly adjust ... avoid obstacles and joint overrun").
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from planner.errors import InputError
from planner.robot.ik import check_pose

if TYPE_CHECKING:
    from planner.robot.model import Robot

log = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

__all__ = ["NumIKParams", "NumIKResult", "numerical_ik"]

TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class NumIKResult:
    """Outcome of `numerical_ik`.

    Attributes:
        q: (7,) joint angles [rad] within the limits, or None if no accepted solution was found.
        success: q reaches the pose to `tol` in position and rotation, lies within the joint
            limits and passed `accept`.
        restarts: attempts after the first one (random restarts), 0 if the first converged.
        iterations: CLIK iterations over all attempts.
        accept_calls: how often the caller's `accept` was called (= converged, in-limit
            solutions found; all but the last were rejected when success is True).
        time_s: wall-clock time of the solve [s].
        pos_error_m: position error of q (or of the best iterate if no success) [m].
        rot_error_rad: rotation error (angle of R^T R_target) of the same [rad].
    """

    q: FloatArray | None
    success: bool
    restarts: int
    iterations: int
    accept_calls: int
    time_s: float
    pos_error_m: float = math.nan
    rot_error_rad: float = math.nan


@dataclass(frozen=True)
class NumIKParams:
    """Tuning of the CLIK iteration besides the damping (see `numerical_ik`).

    Attributes:
        max_step: largest joint change per iteration [rad] (the step is scaled down to it).
        polish_below: error norm below which the steps are undamped Gauss-Newton.
        stall_iters: iterations without improvement after which an attempt is abandoned.
        stall_ratio: an iteration improves if the error norm drops below this times the best.
        limit_margin: keep bounded joints this far inside their limits [rad] (0: on the limits
            is allowed). A joint path through waypoints that sit exactly on a limit overshoots
            it when a spline is fitted for timing; a small margin avoids that.
    """

    max_step: float = 1.0
    polish_below: float = 1e-4
    stall_iters: int = 12
    stall_ratio: float = 0.99
    limit_margin: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.max_step) and self.max_step > 0):
            raise InputError(f"max_step: expected a positive step [rad], got {self.max_step!r}")
        if not (math.isfinite(self.polish_below) and self.polish_below >= 0):
            raise InputError(f"polish_below: expected a value >= 0, got {self.polish_below!r}")
        if not (isinstance(self.stall_iters, int) and self.stall_iters >= 1):
            raise InputError(f"stall_iters: expected an integer >= 1, got {self.stall_iters!r}")
        if not (0 < self.stall_ratio <= 1):
            raise InputError(f"stall_ratio: expected a value in (0, 1], got {self.stall_ratio!r}")
        if not (math.isfinite(self.limit_margin) and 0 <= self.limit_margin < 0.5):
            raise InputError(
                f"limit_margin: expected a margin in [0, 0.5) [rad], got {self.limit_margin!r}"
            )


def _project(q: FloatArray, lo: FloatArray, hi: FloatArray, bounded: NDArray[np.bool_]) -> None:
    """In place: wrap bounded revolute joints into [lo, lo + 2 pi), then onto [lo, hi].

    An angle past the limits goes to the limit that is nearer on the circle, so a joint that
    overshoots pi re-enters from the other side when that is closer (as TRAC-IK's KDL loop
    does for continuous joints). Joints whose range spans the full turn are left alone.
    """
    w = lo + np.mod(q - lo, TWO_PI)
    over = w > hi
    to_lo = (lo + TWO_PI - w) < (w - hi)
    w = np.where(over, np.where(to_lo, lo, hi), w)
    q[:] = np.where(bounded, w, q)


def numerical_ik(
    robot: Robot,
    T: ArrayLike,
    *,
    rng: np.random.Generator | int,
    q0: ArrayLike | None = None,
    max_restarts: int = 50,
    max_iters: int = 200,
    tol: float = 1e-9,
    damping: float = 1e-6,
    within_limits: bool = True,
    accept: Callable[[FloatArray], bool] | None = None,
    params: NumIKParams | None = None,
) -> NumIKResult:
    """Numerical IK of a world tip pose: Pinocchio damped-least-squares CLIK with restarts.

    Each attempt iterates, as in Pinocchio's inverse-kinematics example (tip frame, LOCAL):

        e  = log6(M(q)^-1 M_target)                          (6,) twist, tip frame
        J  = -Jlog6(M_target^-1 M(q)) J_tip,LOCAL(q)          d e / d q
        dq = -J^T (J J^T + damping I)^-1 e                    damped least squares
        dq scaled so max |dq_i| <= max_step [rad]
        q  = project(q + dq)                                  wrap + clamp to the limits

    Near convergence (||e|| < polish_below) the damping is dropped (Gauss-Newton, undamped
    J^T (J J^T)^-1 e), which converges quadratically, so `tol` = 1e-9 is reached in a few more
    steps instead of crawling at the damped linear rate. Joints sitting on a limit whose step
    points outwards are frozen (their Jacobian column removed) and the step is recomputed, an
    active-set projection that lets the other joints keep reducing the error. The attempt ends
    when both position and rotation error are below `tol`, after `max_iters` iterations, or
    when the error norm has not dropped below `stall_ratio` times its best value for
    `stall_iters` iterations (stalled at a limit or a local minimum). A converged in-limit
    solution is passed to `accept`; if rejected, or if the attempt failed, a restart begins
    from a configuration drawn uniformly within the limits.

    Defaults, tuned on the iiwa 14 over tip poses of 3,000 random in-limit joint vectors
    (100 % success to 1e-9 within limits; 11.4 iterations and 0.11 restarts per solve on
    average, at most 8 restarts; about 0.5 ms median per solve in CPython): damping 1e-6,
    max_step 1.0 rad (0.25 and 0.5 rad needed 3x and 1.5x the iterations, 3.0 rad was no
    better), polish_below 1e-4, stall after 12 iterations without a 1 % improvement, 50
    restarts of at most 200 iterations each. Larger damping (1e-2) stalls more often and
    costs restarts; 1e-8 to 1e-4 behave alike.

    Args:
        robot: the arm (its Pinocchio model; the world frame is ``robot.base`` @ URDF root).
        T: (4, 4) target tip pose in the world frame [m].
        rng: random generator (or seed) for the start configurations.
        q0: (7,) first start configuration [rad] (projected into the limits); default random.
        max_restarts: restarts after the first attempt.
        max_iters: iterations per attempt.
        tol: convergence threshold on the position error [m] and the rotation error [rad].
        damping: DLS damping λ added to the diagonal of J J^T (units of J J^T: m^2 / rad^2
            for the linear rows, 1 for the angular rows).
        within_limits: keep q within the URDF joint limits (projection each step), shrunk by
            ``params.limit_margin``.
        accept: callback ``accept(q) -> bool``; a converged solution it rejects (e.g. in
            collision) is discarded and the search restarts.
        params: remaining tuning knobs (`NumIKParams`).

    Returns:
        NumIKResult.

    Raises:
        InputError: T is not a pose, q0 is not 7 finite angles, or a count / tolerance is bad.
    """
    t_start = time.perf_counter()
    p = params or NumIKParams()
    if not (isinstance(max_restarts, int) and max_restarts >= 0):
        raise InputError(f"max_restarts: expected an integer >= 0, got {max_restarts!r}")
    if not (isinstance(max_iters, int) and max_iters >= 1):
        raise InputError(f"max_iters: expected an integer >= 1, got {max_iters!r}")
    if not (math.isfinite(tol) and tol > 0):
        raise InputError(f"tol: expected a positive tolerance, got {tol!r}")
    if not (math.isfinite(damping) and damping >= 0):
        raise InputError(f"damping: expected a finite value >= 0, got {damping!r}")
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    Tw = check_pose(T)
    if Tw.shape != (4, 4):
        raise InputError(f"pose: expected one 4x4 matrix, got shape {Tw.shape}")
    model = robot.model
    data = model.createData()
    fid = model.getFrameId(robot.tip_frame)
    target = pin.SE3(np.linalg.solve(robot.base, Tw))  # in the URDF root frame
    target_inv = target.inverse()
    lo = np.asarray(robot.lower, dtype=float)
    hi = np.asarray(robot.upper, dtype=float)
    bounded = (hi - lo) < TWO_PI if within_limits else np.zeros(7, dtype=bool)
    if p.limit_margin > 0:
        lo = np.where(bounded, lo + p.limit_margin, lo)
        hi = np.where(bounded, hi - p.limit_margin, hi)
    rand_lo = np.where(bounded, lo, -math.pi)
    rand_hi = np.where(bounded, hi, math.pi)
    eye6 = np.eye(6)

    if q0 is not None:
        q_start = np.array(q0, dtype=float)
        if q_start.shape != (7,) or not np.all(np.isfinite(q_start)):
            raise InputError(f"q0: expected 7 finite joint angles, got {np.asarray(q0).tolist()}")
    else:
        q_start = gen.uniform(rand_lo, rand_hi)

    iterations = 0
    accept_calls = 0
    best: tuple[float, float, FloatArray | None] = (math.inf, math.inf, None)
    for attempt in range(max_restarts + 1):
        q = q_start if attempt == 0 else gen.uniform(rand_lo, rand_hi)
        _project(q, lo, hi, bounded)
        best_norm = math.inf
        since_best = 0
        converged = False
        for _ in range(max_iters):
            pin.framesForwardKinematics(model, data, q)
            M = data.oMf[fid]
            iMd = M.actInv(target)
            e = pin.log6(iMd).vector
            pos_err = float(np.linalg.norm(M.translation - target.translation))
            rot_err = float(np.linalg.norm(e[3:]))
            if pos_err < tol and rot_err < tol:
                converged = True
                break
            iterations += 1
            err = float(np.linalg.norm(e))
            if err < p.stall_ratio * best_norm:
                best_norm, since_best = err, 0
            else:
                since_best += 1
                if since_best >= p.stall_iters:
                    break
            J = -pin.Jlog6(target_inv.act(M)) @ pin.computeFrameJacobian(
                model, data, q, fid, pin.LOCAL
            )
            lam = 0.0 if err < p.polish_below else damping
            dq = _dls_step(J, e, lam, eye6)
            if within_limits:
                blocked = bounded & (((q <= lo) & (dq < 0.0)) | ((q >= hi) & (dq > 0.0)))
                if blocked.any():
                    Jf = J.copy()
                    Jf[:, blocked] = 0.0
                    dq = _dls_step(Jf, e, max(lam, 1e-12), eye6)
                    dq[blocked] = 0.0
            big = float(np.max(np.abs(dq)))
            if big > p.max_step:
                dq *= p.max_step / big
            q = q + dq
            if within_limits:
                _project(q, lo, hi, bounded)
        if pos_err + rot_err < best[0] + best[1]:
            best = (pos_err, rot_err, q.copy())
        if not converged:
            continue
        if accept is not None:
            accept_calls += 1
            if not accept(q.copy()):
                continue
        return NumIKResult(
            q=q.copy(),
            success=True,
            restarts=attempt,
            iterations=iterations,
            accept_calls=accept_calls,
            time_s=time.perf_counter() - t_start,
            pos_error_m=pos_err,
            rot_error_rad=rot_err,
        )
    log.debug("numerical_ik: no accepted solution after %d attempts", max_restarts + 1)
    return NumIKResult(
        q=None,
        success=False,
        restarts=max_restarts,
        iterations=iterations,
        accept_calls=accept_calls,
        time_s=time.perf_counter() - t_start,
        pos_error_m=best[0],
        rot_error_rad=best[1],
    )


def _dls_step(J: FloatArray, e: FloatArray, lam: float, eye6: FloatArray) -> FloatArray:
    """dq = -J^T (J J^T + lam I)^-1 e, falling back to a little damping if J J^T is singular."""
    JJt = J @ J.T
    try:
        return -(J.T @ np.linalg.solve(JJt + lam * eye6, e))
    except np.linalg.LinAlgError:
        return -(J.T @ np.linalg.solve(JJt + max(lam, 1e-10) * eye6, e))
