"""Conventional baselines the analytic arm-angle method is compared against.

Sections:
    * Numerical IK: Pinocchio damped-least-squares closed-loop IK (CLIK) with joint limits and
      random restarts, plus an ``accept`` hook for the caller's rejection loop (paper section VI:
      "solve the joint angles, then repeatedly adjust ... avoid obstacles and joint overrun").
    * 7-D joint-space baselines, sharing the scene's collision model and the URDF limits:
      goal configurations by numerical IK with collision rejection (`numerical_goal`), OMPL
      planning in joint space (`plan_joint_motion`), and the two usual ways of following a
      Cartesian path with a numerical IK: a ladder graph of sampled IK solutions searched by
      dynamic programming (Descartes-style, `ladder_graph_path`) and greedy step-by-step IK
      with a jump threshold (MoveIt computeCartesianPath-style, `greedy_cartesian_path`).
      Their arm-angle counterpart for reach tasks, a goal picked from the exact feasible Ψ set
      without a rejection loop (`exact_goal`), is here too so that both sides count their work
      the same way (`GoalResult.adjustments`, `JointPath.adjustments`).
"""

from __future__ import annotations

import gc
import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from planner.core.poses import rotation_distance
from planner.errors import InputError
from planner.robot.ik import GC, check_pose
from planner.sets.feasible import feasible_set

if TYPE_CHECKING:
    from planner.planning.paths import CartesianPath
    from planner.robot.model import Robot

log = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

__all__ = [
    "JOINT_PLANNERS",
    "MOTION_RESOLUTION",
    "GoalResult",
    "GreedyParams",
    "JointPath",
    "JointSpaceChecker",
    "LadderParams",
    "NumIKParams",
    "NumIKResult",
    "densify_joint_path",
    "exact_goal",
    "greedy_cartesian_path",
    "ladder_graph_path",
    "numerical_goal",
    "numerical_ik",
    "plan_joint_motion",
    "pose_error",
    "waypoint_grid",
]


# =============================================================================================
# Numerical IK (damped least squares CLIK with joint limits and random restarts)
# =============================================================================================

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


def pose_error(robot: Robot, q: ArrayLike, T: ArrayLike) -> tuple[float, float]:
    """Position [m] and rotation [rad] error of Pinocchio FK of q against world tip pose T.

    The rotation error is the angle of R_fk^T R_T (``||log3||``); both are frame independent.
    """
    Tq = robot.fk(q)
    T = np.asarray(T, dtype=float)
    dp = float(np.linalg.norm(Tq[:3, 3] - T[:3, 3]))
    dr = float(np.linalg.norm(pin.log3(Tq[:3, :3].T @ T[:3, :3])))
    return dp, dr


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


# =============================================================================================
# 7-D joint-space baselines
# =============================================================================================

#: Largest joint-space step [rad] (Euclidean norm over the seven joints) between configurations
#: checked along a straight joint-space motion: OMPL's validity-checking resolution in
#: `plan_joint_motion` and the step of `JointSpaceChecker.motion_ok`. (MoveIt's default, 0.005
#: of the space's extent, would be 0.07 rad for the iiwa.)
MOTION_RESOLUTION = 0.02

#: OMPL geometric planners `plan_joint_motion` drives. PRM and PRM* are left out: their solve()
#: grows the roadmap in a C++ thread that calls the Python validity checker without the GIL (a
#: dead-lock); FMT and BFMT do not stop at the time limit while they sample.
JOINT_PLANNERS: tuple[str, ...] = (
    "RRTConnect",
    "RRT",
    "BKPIECE1",
    "LBKPIECE1",
    "KPIECE1",
    "RRTstar",
    "BITstar",
)

#: Planners that ask the motion validator for the last valid state of a failed motion (and
#: keep that part); they get OMPL's own discrete validator, one validity callback per state.
_PARTIAL_MOTION_PLANNERS = ("KPIECE1", "BKPIECE1", "LBKPIECE1")

#: Distance [rad] (largest joint difference) below which two IK solutions count as the same.
SAME_SOLUTION_RAD = 1e-3


class JointSpaceChecker:
    """Validity of joint vectors and straight joint-space motions in a scene; counts its work.

    A configuration is valid when it lies within the URDF joint limits and the scene's collision
    model reports it free (``collision.clearance_q(q).free``: obstacle clearance >= the scene's
    margin and self clearance >= self_margin). This is the same model and the same test the
    arm-angle planner's final check uses. A straight motion qa -> qb is valid when the
    configurations along it at most `resolution` apart (Euclidean joint distance) are valid, qb
    included; qa is assumed checked already (as OMPL's discrete motion validator does).

    Args:
        robot: the arm (joint limits).
        collision: the scene's `planner.sets.collision.CollisionModel` (anything with
            ``clearance_q(q (N, 7)) -> .free (N,)``).
        resolution: checking step along motions [rad], > 0.

    Attributes:
        robot, collision, resolution: as given.
        n_checks: configurations checked so far; each counts as one collision check.
    """

    #: Configurations checked per batch along a motion (a collision stops the motion check).
    CHUNK = 32

    def __init__(self, robot: Robot, collision: Any, resolution: float = MOTION_RESOLUTION):
        if not (isinstance(resolution, (int, float)) and math.isfinite(resolution)):
            raise InputError(f"resolution: expected a positive step [rad], got {resolution!r}")
        if resolution <= 0:
            raise InputError(f"resolution: expected a positive step [rad], got {resolution!r}")
        self.robot = robot
        self.collision = collision
        self.resolution = float(resolution)
        self.n_checks = 0
        self._lo = np.asarray(robot.lower, dtype=float)
        self._hi = np.asarray(robot.upper, dtype=float)

    def valid_batch(self, q: ArrayLike) -> NDArray[np.bool_]:
        """(N,) validity of joint vectors q (N, 7) [rad] (a (7,) vector is one configuration)."""
        qa = np.asarray(q, dtype=float)
        if qa.ndim == 1:
            qa = qa[None]
        if qa.ndim != 2 or qa.shape[1] != 7:
            raise InputError(f"q: expected joint vectors of shape (N, 7), got {qa.shape}")
        self.n_checks += qa.shape[0]
        ok = np.all(np.isfinite(qa), axis=1)
        ok[ok] = np.all((qa[ok] >= self._lo) & (qa[ok] <= self._hi), axis=1)
        if ok.any():
            ok[ok] = np.asarray(self.collision.clearance_q(qa[ok]).free, dtype=bool)
        return ok

    def valid(self, q: ArrayLike) -> bool:
        """Validity of one joint vector (7,) [rad]."""
        return bool(self.valid_batch(np.asarray(q, dtype=float).reshape(1, -1))[0])

    def motion_ok(self, qa: ArrayLike, qb: ArrayLike) -> bool:
        """Whether the straight joint-space motion qa -> qb is valid (qb included, qa not)."""
        a = np.asarray(qa, dtype=float)
        b = np.asarray(qb, dtype=float)
        n = max(1, math.ceil(float(np.linalg.norm(b - a)) / self.resolution - 1e-12))
        t = np.arange(1, n + 1, dtype=float) / n
        for k in range(0, n, self.CHUNK):
            tk = t[k : k + self.CHUNK, None]
            if not np.all(self.valid_batch(a + tk * (b - a))):
                return False
        return True

    def path_ok(self, q: ArrayLike) -> bool:
        """Whether the joint polyline q (M, 7) is valid: its first point and every segment."""
        qa = np.asarray(q, dtype=float)
        if qa.ndim != 2 or qa.shape[1] != 7 or qa.shape[0] < 1:
            raise InputError(f"q: expected a joint path of shape (M, 7), got {qa.shape}")
        if not self.valid(qa[0]):
            return False
        return all(self.motion_ok(qa[i], qa[i + 1]) for i in range(qa.shape[0] - 1))


@dataclass(frozen=True)
class GoalResult:
    """A goal configuration for a tool pose, and the work it took.

    Attributes:
        q: (7,) joint angles [rad], or None if none was found.
        success: q is within the limits, reaches the pose and is collision-free.
        method: ``numerical-ik`` (rejection loop) or ``arm-angle`` (exact feasible set).
        ik_solves: numerical-IK attempts (the first one and every restart).
        set_computations: exact feasible-set computations (one per pose and configuration).
        collision_checks: configurations collision-checked.
        time_s: wall-clock time [s].
        reason: why it failed ("" on success).
        gc: configuration of q (arm-angle side; None otherwise).
        psi: arm angle of q [rad] (arm-angle side; NaN otherwise).
    """

    q: FloatArray | None
    success: bool
    method: str
    ik_solves: int
    set_computations: int
    collision_checks: int
    time_s: float
    reason: str = ""
    gc: GC | None = None
    psi: float = math.nan

    @property
    def adjustments(self) -> int:
        """Solve-and-judge operations: IK attempts + set computations + collision checks.

        This is the count of the paper's section VI ("solve the joint angles, then repeatedly
        adjust"): each IK attempt and each collision judgement is one adjustment; an exact
        feasible-set computation is one solve that needs no judging.
        """
        return self.ik_solves + self.set_computations + self.collision_checks


@dataclass(frozen=True)
class JointPath:
    """A joint path produced by a baseline, and the work it took.

    Attributes:
        success: the path is complete and valid (see the producing function).
        s: (M,) parameter of the waypoints, increasing from 0 to 1: the Cartesian path
            parameter for path following, the normalised joint-space arc length for motions.
        q: (M, 7) joint waypoints [rad] (on failure: the part found, possibly empty).
        method: what produced it (OMPL planner name, ``ladder`` or ``greedy``).
        time_s: wall-clock time [s].
        ik_solves: numerical-IK attempts.
        collision_checks: configurations collision-checked (motion checks included).
        reason: why it failed ("" on success).
        fraction: share of the Cartesian path covered (1.0 for a complete path).
        stats: method-specific counters (e.g. rung sizes, repairs, raw waypoint count).
    """

    success: bool
    s: FloatArray
    q: FloatArray
    method: str
    time_s: float
    ik_solves: int = 0
    collision_checks: int = 0
    reason: str = ""
    fraction: float = 1.0
    stats: dict[str, float] = field(default_factory=dict)

    @property
    def adjustments(self) -> int:
        """IK attempts + collision checks (see `GoalResult.adjustments`)."""
        return self.ik_solves + self.collision_checks


def _empty_path(method: str, t0: float, reason: str, **kw: Any) -> JointPath:
    kw.setdefault("fraction", 0.0)
    return JointPath(
        success=False,
        s=np.zeros(0),
        q=np.zeros((0, 7)),
        method=method,
        time_s=time.perf_counter() - t0,
        reason=reason,
        **kw,
    )


def _joints(q: ArrayLike, name: str) -> FloatArray:
    arr = np.array(q, dtype=float)
    if arr.shape != (7,) or not np.all(np.isfinite(arr)):
        raise InputError(f"{name}: expected 7 finite joint angles, got {np.asarray(q).tolist()}")
    return arr


def _positive_int(value: Any, name: str, minimum: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise InputError(f"{name}: expected an integer >= {minimum}, got {value!r}")
    return int(value)


def _positive_float(value: Any, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputError(f"{name}: expected a positive number, got {value!r}")
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise InputError(f"{name}: expected a positive number, got {value!r}")
    return v


# ---------------------------------------------------------------------------------------------
# goal configurations: conventional rejection loop and the exact arm-angle choice


def numerical_goal(
    robot: Robot,
    checker: JointSpaceChecker,
    T: ArrayLike,
    *,
    rng: np.random.Generator | int,
    q_seed: ArrayLike | None = None,
    max_attempts: int = 1000,
    params: NumIKParams | None = None,
) -> GoalResult:
    """The conventional goal configuration: numerical IK, rejected and retried until free.

    The first attempt starts at `q_seed` (e.g. the current configuration, as MoveIt seeds its
    IK with the current state) or at a random configuration; every further attempt restarts
    from a configuration drawn uniformly within the limits (`numerical_ik`). A converged,
    in-limit solution is collision-checked (`checker.valid`) and rejected if it is not free.
    This is the "solve, then repeatedly adjust" loop of the paper's section VI; its adjustments
    are the IK attempts plus the collision checks.

    Args:
        robot: the arm.
        checker: validity of configurations (the scene's collision model).
        T: (4, 4) goal tool pose in the world frame [m].
        rng: random generator (or seed) of the restarts.
        q_seed: (7,) start of the first attempt [rad]; None for random.
        max_attempts: IK attempts before giving up (>= 1).
        params: CLIK tuning (`NumIKParams`); the defaults of `numerical_ik` otherwise.

    Returns:
        GoalResult (method ``numerical-ik``).
    """
    t0 = time.perf_counter()
    max_attempts = _positive_int(max_attempts, "max_attempts")
    seed_q = None if q_seed is None else _joints(q_seed, "q_seed")
    n0 = checker.n_checks
    res = numerical_ik(
        robot,
        T,
        rng=rng,
        q0=seed_q,
        max_restarts=max_attempts - 1,
        accept=checker.valid,
        params=params,
    )
    attempts = res.restarts + 1
    reason = ""
    if not res.success:
        reason = (
            f"no collision-free in-limit IK solution in {attempts} attempts "
            f"({res.accept_calls} converged solutions rejected)"
        )
    return GoalResult(
        q=res.q,
        success=res.success,
        method="numerical-ik",
        ik_solves=attempts,
        set_computations=0,
        collision_checks=checker.n_checks - n0,
        time_s=time.perf_counter() - t0,
        reason=reason,
    )


def exact_goal(
    robot: Robot,
    collision: Any,
    T: ArrayLike,
    *,
    checker: JointSpaceChecker | None = None,
    q_start: ArrayLike | None = None,
    gcs: tuple[GC, ...] | None = None,
) -> GoalResult:
    """The arm-angle goal configuration: picked from the exact feasible set, no rejection loop.

    For each configuration GC in turn (the start configuration's first when `q_start` is
    given, then the others of `gcs`, default `GC.all()`), the exact feasible set of the pose,
    joint-limit set ∩ collision-free set (`planner.sets.feasible.feasible_set`), is computed: one
    set computation. The first non-empty set gives the goal: in its arc nearest to the start's
    arm angle, the arm angle nearest to it within the middle half of the arc (a quarter of the
    arc's width away from either end, for clearance); without a start, the middle of the widest
    arc. q = ``robot.ik(T, Ψ, GC)`` is verified by one collision check (certified sets make a
    rejection impossible unless the sets and the checker disagree; the next GC is then tried).

    Args:
        robot: the arm.
        collision: the scene's `CollisionModel`.
        T: (4, 4) goal tool pose in the world frame [m].
        checker: validity of configurations (default: a new `JointSpaceChecker`).
        q_start: (7,) start configuration [rad] (its GC is tried first, its Ψ is aimed at).
        gcs: configurations allowed (default all eight).

    Returns:
        GoalResult (method ``arm-angle``); when every set is empty, success is False and the
        reason says so: the goal is then provably infeasible (up to the set tolerance).
    """
    t0 = time.perf_counter()
    Tw = check_pose(T)
    chk = checker if checker is not None else JointSpaceChecker(robot, collision)
    n0 = chk.n_checks
    order = list(gcs) if gcs is not None else list(GC.all())
    psi0: float | None = None
    if q_start is not None:
        psi_s, g_s = robot.arm_angle(_joints(q_start, "q_start"))
        psi0 = float(psi_s)
        if g_s in order:
            order.remove(g_s)
            order.insert(0, g_s)
    sets = 0
    rejected = 0
    for g in order:
        sets += 1
        feasible = feasible_set(robot, collision, Tw, g).feasible
        if feasible.is_empty:
            continue
        psi = feasible.arc_midpoint() if psi0 is None else feasible.central_point(psi0)
        q = np.asarray(robot.ik(Tw, psi, g), dtype=float)
        if chk.valid(q):
            return GoalResult(
                q=q,
                success=True,
                method="arm-angle",
                ik_solves=0,
                set_computations=sets,
                collision_checks=chk.n_checks - n0,
                time_s=time.perf_counter() - t0,
                gc=g,
                psi=psi,
            )
        rejected += 1
        log.warning("exact_goal: q at psi %.6f, gc %s from a feasible set is not valid", psi, g)
    reason = f"the feasible arm-angle set is empty for all {sets} configurations tried"
    if rejected:
        reason = f"{rejected} goal(s) from non-empty feasible sets failed the collision check"
    return GoalResult(
        q=None,
        success=False,
        method="arm-angle",
        ik_solves=0,
        set_computations=sets,
        collision_checks=chk.n_checks - n0,
        time_s=time.perf_counter() - t0,
        reason=reason,
    )


# ---------------------------------------------------------------------------------------------
# OMPL planning in the 7-D joint space


def densify_joint_path(q: ArrayLike, max_step: float) -> tuple[FloatArray, FloatArray]:
    """Subdivide a joint polyline so that consecutive points are at most max_step apart.

    Args:
        q: (M, 7) waypoints [rad], M >= 2, not all equal.
        max_step: largest Euclidean joint distance between output points [rad].

    Returns:
        (s, q_dense): s (K,) the normalised arc length (0 to 1) of the points, q_dense (K, 7);
        every input waypoint is kept (repeated waypoints are dropped).
    """
    qa = np.asarray(q, dtype=float)
    step = _positive_float(max_step, "max_step")
    if qa.ndim != 2 or qa.shape[0] < 2 or not np.all(np.isfinite(qa)):
        raise InputError(f"q: expected (M >= 2, dof) finite waypoints, got shape {qa.shape}")
    seg = np.linalg.norm(np.diff(qa, axis=0), axis=1)
    keep = np.concatenate([[True], seg > 0.0])
    qa, seg = qa[keep], seg[seg > 0.0]
    if seg.size == 0:
        raise InputError("q: the joint path does not move (all waypoints equal)")
    n = np.maximum(1, np.ceil(seg / step - 1e-12)).astype(np.int64)
    idx = np.repeat(np.arange(seg.size), n)
    frac = (np.arange(int(n.sum())) - np.repeat(np.cumsum(n) - n, n)) / np.repeat(n, n)
    dense = np.vstack([qa[idx] + frac[:, None] * (qa[idx + 1] - qa[idx]), qa[-1:]])
    length = np.concatenate([[0.0], np.cumsum(seg)])
    s = np.append(length[idx] + frac * seg[idx], length[-1]) / length[-1]
    s[-1] = 1.0
    return s, dense


def plan_joint_motion(
    checker: JointSpaceChecker,
    q_start: ArrayLike,
    q_goal: ArrayLike,
    *,
    algorithm: str = "RRTConnect",
    time_limit: float = 5.0,
    seed: int = 0,
    simplify: bool = True,
    range_: float | None = None,
) -> JointPath:
    """OMPL planning in the 7-D joint space from q_start to q_goal (the usual approach).

    State space ``RealVectorStateSpace(7)`` bounded by the URDF joint limits; validity
    ``checker.valid`` (limits + the scene's coal model); motions are checked every
    ``checker.resolution`` rad (OMPL's validity-checking resolution is set to that over the
    space's maximum extent). The planner runs with its default parameters (e.g. RRTConnect's
    range, 0.2 of the extent) for at most `time_limit`; an approximate solution is a failure.
    The solution is simplified by OMPL's ``PathSimplifier.simplifyMax`` (vertex reduction,
    shortcutting, B-spline smoothing, every change checked) and verified again with `checker`
    (if the simplified path fails, the raw one is used). RRT* and BIT* optimise until the time
    limit.

    Not thread-safe: OMPL's log level and RNG seed are process-global.

    Args:
        checker: validity of configurations and motions.
        q_start, q_goal: (7,) configurations [rad].
        algorithm: one of `JOINT_PLANNERS`.
        time_limit: planner budget [s] (simplification comes on top).
        seed: seed of OMPL's random number generator (same seed, same path, as long as the
            planner finishes before the time limit).
        simplify: run the path simplifier.

    Returns:
        JointPath: s = normalised joint-space arc length of the waypoints, q (M, 7) from
        q_start to q_goal; on failure (invalid start or goal, no path in time) success is False
        with the reason, q empty. ``stats``: raw and simplified waypoint counts.
    """
    t0 = time.perf_counter()
    qs, qg = _joints(q_start, "q_start"), _joints(q_goal, "q_goal")
    if algorithm not in JOINT_PLANNERS:
        raise InputError(
            f"algorithm: expected one of {', '.join(JOINT_PLANNERS)}, got {algorithm!r}"
        )
    limit = _positive_float(time_limit, "time_limit")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise InputError(f"seed: expected an int, got {seed!r}")
    n0 = checker.n_checks
    if not checker.valid(qs):
        return _empty_path(
            algorithm,
            t0,
            "start configuration invalid (collision or limits)",
            collision_checks=checker.n_checks - n0,
        )
    if not checker.valid(qg):
        return _empty_path(
            algorithm,
            t0,
            "goal configuration invalid (collision or limits)",
            collision_checks=checker.n_checks - n0,
        )

    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    errors: list[BaseException] = []

    def is_valid(state: Any) -> bool:
        if errors:
            return False
        try:
            return checker.valid(np.fromiter((state[i] for i in range(7)), dtype=float, count=7))
        except BaseException as exc:  # re-raised after solve(); OMPL cannot carry it
            errors.append(exc)
            return False

    old_level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(1 + (int(seed) * 1_000_003) % (2**31 - 2))
    space = ob.RealVectorStateSpace(7)
    bounds = ob.RealVectorBounds(7)
    for i in range(7):
        bounds.setLow(i, float(checker.robot.lower[i]))
        bounds.setHigh(i, float(checker.robot.upper[i]))
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(is_valid)
    si.setStateValidityCheckingResolution(checker.resolution / space.getMaximumExtent())
    validator = None
    if algorithm not in _PARTIAL_MOTION_PLANNERS:
        validator = _motion_validator_class()(si, checker, errors)
        si.setMotionValidator(validator)
    si.setup()
    pdef = ob.ProblemDefinition(si)
    start, goal = si.allocState(), si.allocState()
    for i in range(7):
        start[i] = float(qs[i])
        goal[i] = float(qg[i])
    pdef.setStartAndGoalStates(start, goal)
    planner = getattr(og, algorithm)(si)
    if range_ is not None and hasattr(planner, "setRange"):
        planner.setRange(float(range_))
    stats: dict[str, float] = {}
    waypoints: FloatArray | None = None
    try:
        planner.setProblemDefinition(pdef)
        planner.setup()
        planner.solve(limit)
        if pdef.hasExactSolution():
            path = pdef.getSolutionPath()
            raw = _states(path)
            stats["raw_waypoints"] = float(raw.shape[0])
            waypoints = raw
            if simplify:
                simp = og.PathSimplifier(si)
                simp.simplifyMax(path)
                smooth = _states(path)
                del simp
                if checker.path_ok(smooth):
                    waypoints = smooth
                else:
                    log.debug("%s: simplified path failed the check; using the raw path", algorithm)
            del path
            stats["waypoints"] = float(waypoints.shape[0])
    finally:
        planner.clear()
        pdef.clearSolutionPaths()
        del planner, pdef, validator, si, space, bounds, start, goal
        gc.collect()
        ou.setLogLevel(old_level)
    if errors:
        raise errors[0]
    checks = checker.n_checks - n0
    if waypoints is None:
        return _empty_path(
            algorithm,
            t0,
            f"no path found by {algorithm} within {limit:g} s",
            collision_checks=checks,
        )
    if waypoints.shape[0] < 2 or np.linalg.norm(waypoints[-1] - waypoints[0]) == 0.0:
        waypoints = np.vstack([qs, qg])
    length = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(waypoints, axis=0), axis=1))])
    s = length / length[-1] if length[-1] > 0 else np.linspace(0.0, 1.0, waypoints.shape[0])
    return JointPath(
        success=True,
        s=s,
        q=waypoints,
        method=algorithm,
        time_s=time.perf_counter() - t0,
        collision_checks=checks,
        stats=stats,
    )


_VALIDATOR: list[Any] = []


def _motion_validator_class() -> Any:
    """An OMPL MotionValidator that checks a whole motion with batched collision queries.

    Same test as OMPL's discrete validator at the same resolution (`JointSpaceChecker.motion_ok`),
    but the interpolated states go to the collision model in batches, which is about twice as
    fast per state as one Python callback per state. Built on first use (importing this module
    does not import OMPL). Overloads with a last-valid-state output (KPIECE family) get a plain
    yes/no answer: they then discard a failed motion instead of keeping its valid part.
    """
    if _VALIDATOR:
        return _VALIDATOR[0]
    from ompl import base as ob

    class BatchMotionValidator(ob.MotionValidator):  # type: ignore[misc, name-defined]
        def __init__(self, si: Any, checker: JointSpaceChecker, errors: list[BaseException]):
            super().__init__(si)
            self.checker = checker
            self.errors = errors

        def checkMotion(self, a: Any, b: Any, *_: Any) -> bool:
            if self.errors:
                return False
            try:
                qa = np.fromiter((a[i] for i in range(7)), dtype=float, count=7)
                qb = np.fromiter((b[i] for i in range(7)), dtype=float, count=7)
                return self.checker.motion_ok(qa, qb)
            except BaseException as exc:  # re-raised after solve()
                self.errors.append(exc)
                return False

    _VALIDATOR.append(BatchMotionValidator)
    return BatchMotionValidator


def _states(path: Any) -> FloatArray:
    return np.array([[st[i] for i in range(7)] for st in path.getStates()], dtype=float)


# ---------------------------------------------------------------------------------------------
# following a Cartesian path with numerical IK


def waypoint_grid(
    path: CartesianPath,
    step_m: float = 0.01,
    step_rad: float = 0.05,
    n_min: int = 11,
    n_max: int = 151,
) -> FloatArray:
    """Uniform grid of the path parameter with tool steps of at most step_m and step_rad.

    The number of points is max(length / step_m, turned angle / step_rad) + 1 (the tool's
    travel and turn measured on 1,001 samples), clipped to [n_min, n_max].

    Returns:
        (N,) s from 0 to 1.
    """
    sm = _positive_float(step_m, "step_m")
    sr = _positive_float(step_rad, "step_rad")
    lo = _positive_int(n_min, "n_min", 2)
    hi = _positive_int(n_max, "n_max", lo)
    s = np.linspace(0.0, 1.0, 1001)
    p = path.position(s)
    R = path.rotation(s)
    travel = float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))
    turn = float(np.sum(rotation_distance(R[:-1], R[1:])))
    n = int(np.clip(math.ceil(max(travel / sm, turn / sr) - 1e-9) + 1, lo, hi))
    return np.linspace(0.0, 1.0, n)


@dataclass(frozen=True)
class LadderParams:
    """Tuning of `ladder_graph_path` (defaults used by the benchmarks).

    Attributes:
        step_m, step_rad, n_min, n_max: rung spacing (see `waypoint_grid`): a rung every 1 cm
            of tool travel or 0.05 rad of tool turn, 11 to 151 rungs.
        random_samples: IK solutions from random starts per rung (the first rung gets
            `rung_size` of them).
        rung_size: largest number of solutions kept per rung.
        fill_attempts: further random IK attempts for a rung that has no valid solution after
            its regular samples (a rejection loop until the first valid one).
        max_joint_step: edges whose largest joint change exceeds this are dropped [rad].
        max_repairs: edges found in collision (lazily, on the shortest path) before giving up.
    """

    step_m: float = 0.01
    step_rad: float = 0.05
    n_min: int = 11
    n_max: int = 151
    random_samples: int = 16
    rung_size: int = 32
    fill_attempts: int = 500
    max_joint_step: float = 0.3
    max_repairs: int = 200

    def __post_init__(self) -> None:
        _positive_int(self.random_samples, "random_samples", 0)
        _positive_int(self.rung_size, "rung_size")
        _positive_int(self.fill_attempts, "fill_attempts", 0)
        _positive_float(self.max_joint_step, "max_joint_step")
        _positive_int(self.max_repairs, "max_repairs", 0)


def _dedupe(cands: list[FloatArray]) -> FloatArray:
    """Drop solutions within SAME_SOLUTION_RAD (largest joint difference) of an earlier one."""
    out: list[FloatArray] = []
    for q in cands:
        if all(float(np.max(np.abs(q - o))) > SAME_SOLUTION_RAD for o in out):
            out.append(q)
    return np.array(out, dtype=float).reshape(-1, 7)


def _rung_edges(a: FloatArray, b: FloatArray, max_step: float) -> FloatArray:
    """(Ka, Kb) Euclidean joint distances, inf where a joint changes by more than max_step."""
    d = b[None, :, :] - a[:, None, :]
    w = np.linalg.norm(d, axis=2)
    w[np.max(np.abs(d), axis=2) > max_step] = np.inf
    return w


def _shortest_through(weights: list[FloatArray]) -> tuple[float, list[int]]:
    """Dynamic programme over the layered graph: (cost, node per rung) of the cheapest chain."""
    cost = np.zeros(weights[0].shape[0])
    back: list[NDArray[np.int64]] = []
    for w in weights:
        total = cost[:, None] + w
        arg = np.argmin(total, axis=0)
        cost = total[arg, np.arange(w.shape[1])]
        back.append(arg)
    end = int(np.argmin(cost))
    best = float(cost[end])
    chain = [end]
    for arg in reversed(back):
        chain.append(int(arg[chain[-1]]))
    chain.reverse()
    return best, chain


def ladder_graph_path(
    robot: Robot,
    checker: JointSpaceChecker,
    path: CartesianPath,
    *,
    rng: np.random.Generator | int,
    params: LadderParams | None = None,
    ik_params: NumIKParams | None = None,
) -> JointPath:
    """Descartes-style path following: sampled IK solutions per waypoint, joined by a DP.

    The path is cut into rungs (`waypoint_grid`). Each rung holds numerical-IK solutions of
    its pose that are within the limits and collision-free (`checker`): `random_samples` from
    random starts, plus one seeded from each solution of the previous rung (cheapest first by
    cost-to-come, up to `rung_size` in all); a rung left empty keeps drawing random starts, up
    to `fill_attempts`, until one solution is valid. For a redundant arm the seeding is what makes
    consecutive rungs connect at all: random samples of the 1-D self-motion manifold of a pose
    lie radians apart. Edges join consecutive rungs with their Euclidean joint distance as cost,
    dropped when a joint changes by more than `max_joint_step`. The cheapest chain from the
    first rung to the last is found by dynamic programming; its edges are then collision-checked
    as straight joint motions (lazily: an edge in collision is removed and the DP re-run). The
    tool is constrained only at the rungs: between them it moves as the joints interpolate.

    Args:
        robot: the arm.
        checker: validity of configurations and motions.
        path: the tool path (world frame).
        rng: random generator (or seed) of the IK starts.
        params: `LadderParams`.
        ik_params: CLIK tuning for `numerical_ik`.

    Returns:
        JointPath (method ``ladder``): s = the rungs' path parameters, q (M, 7). On failure
        (a rung without solutions, rungs that cannot be joined, too many repairs) success is
        False, the reason names the s where it failed and `fraction` is the share of rungs
        built. ``stats``: rungs, mean rung size, repairs.
    """
    t0 = time.perf_counter()
    p = params or LadderParams()
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    s = waypoint_grid(path, p.step_m, p.step_rad, p.n_min, p.n_max)
    poses = path.pose(s)
    n0 = checker.n_checks
    solves = 0
    rungs: list[FloatArray] = []
    weights: list[FloatArray] = []
    cost = np.zeros(0)

    def fail(reason: str, fraction: float) -> JointPath:
        return _empty_path(
            "ladder",
            t0,
            reason,
            ik_solves=solves,
            collision_checks=checker.n_checks - n0,
            fraction=fraction,
        )

    for i, T in enumerate(poses):
        cands: list[FloatArray] = []
        if i > 0:
            n_seed = max(0, p.rung_size - p.random_samples)
            for k in np.argsort(cost, kind="stable")[:n_seed]:
                if not np.isfinite(cost[k]):
                    break
                res = numerical_ik(
                    robot, T, rng=gen, q0=rungs[-1][k], max_restarts=0, params=ik_params
                )
                solves += 1
                if res.success and res.q is not None:
                    cands.append(res.q)
        n_rand = p.random_samples if i > 0 else max(p.random_samples, p.rung_size)
        for _ in range(n_rand):
            res = numerical_ik(robot, T, rng=gen, max_restarts=0, params=ik_params)
            solves += 1
            if res.success and res.q is not None:
                cands.append(res.q)
        rung = _dedupe(cands)
        if rung.shape[0]:
            rung = rung[checker.valid_batch(rung)][: p.rung_size]
        for _ in range(p.fill_attempts if rung.shape[0] == 0 else 0):
            res = numerical_ik(robot, T, rng=gen, max_restarts=0, params=ik_params)
            solves += 1
            if res.success and res.q is not None and checker.valid(res.q):
                rung = res.q[None].copy()
                break
        if rung.shape[0] == 0:
            return fail(f"no collision-free IK solution found at s = {s[i]:.3f}", i / (len(s) - 1))
        if i > 0:
            w = _rung_edges(rungs[-1], rung, p.max_joint_step)
            nxt = np.min(cost[:, None] + w, axis=0)
            if not np.any(np.isfinite(nxt)):
                return fail(
                    f"no IK solutions at s = {s[i - 1]:.3f} and s = {s[i]:.3f} within "
                    f"{p.max_joint_step:g} rad of each other",
                    (i - 1) / (len(s) - 1),
                )
            weights.append(w)
            cost = nxt
        else:
            cost = np.zeros(rung.shape[0])
        rungs.append(rung)

    verified: set[tuple[int, int, int]] = set()
    repairs = 0
    while True:
        total, chain = _shortest_through(weights)
        if not math.isfinite(total):
            return fail("every chain of IK solutions through the rungs collides between rungs", 1.0)
        bad = None
        for i in range(len(weights)):
            key = (i, chain[i], chain[i + 1])
            if key in verified:
                continue
            if checker.motion_ok(rungs[i][chain[i]], rungs[i + 1][chain[i + 1]]):
                verified.add(key)
            else:
                bad = key
                break
        if bad is None:
            break
        repairs += 1
        if repairs > p.max_repairs:
            return fail(f"more than {p.max_repairs} joint motions between rungs collide", 1.0)
        weights[bad[0]][bad[1], bad[2]] = np.inf
    q = np.array([rungs[i][k] for i, k in enumerate(chain)])
    return JointPath(
        success=True,
        s=s,
        q=q,
        method="ladder",
        time_s=time.perf_counter() - t0,
        ik_solves=solves,
        collision_checks=checker.n_checks - n0,
        stats={
            "rungs": float(len(rungs)),
            "mean_rung_size": float(np.mean([r.shape[0] for r in rungs])),
            "repairs": float(repairs),
        },
    )


@dataclass(frozen=True)
class GreedyParams:
    """Tuning of `greedy_cartesian_path` (defaults used by the benchmarks).

    Attributes:
        step_m, step_rad, n_min, n_max: steps along the path (see `waypoint_grid`): 1 cm of
            tool travel or 0.05 rad of tool turn (MoveIt's usual eef_step is 1 cm).
        jump_threshold: a step whose largest joint change exceeds this fails [rad] (MoveIt's
            absolute revolute jump threshold).
        start_attempts: independent tries, each from a new collision-free start solution.
        start_max_attempts: IK attempts allowed for each start solution (`numerical_goal`).
    """

    step_m: float = 0.01
    step_rad: float = 0.05
    n_min: int = 11
    n_max: int = 151
    jump_threshold: float = 0.3
    start_attempts: int = 5
    start_max_attempts: int = 1000

    def __post_init__(self) -> None:
        _positive_float(self.jump_threshold, "jump_threshold")
        _positive_int(self.start_attempts, "start_attempts")
        _positive_int(self.start_max_attempts, "start_max_attempts")


def greedy_cartesian_path(
    robot: Robot,
    checker: JointSpaceChecker,
    path: CartesianPath,
    *,
    rng: np.random.Generator | int,
    params: GreedyParams | None = None,
    ik_params: NumIKParams | None = None,
) -> JointPath:
    """MoveIt computeCartesianPath-style path following: greedy IK steps with a jump threshold.

    A collision-free start solution at s = 0 comes from `numerical_goal` (random restarts);
    then each step solves the next pose by numerical IK seeded with the previous joint vector
    (one attempt, no restart) and is rejected, ending the try, if the IK does not converge, a
    joint changes by more than `jump_threshold` or the configuration collides. As in MoveIt,
    only the steps' configurations are checked, not the motion between them. A failed try is
    repeated from a new start solution, up to `start_attempts` tries.

    Args:
        robot: the arm.
        checker: validity of configurations.
        path: the tool path (world frame).
        rng: random generator (or seed) of the start solutions.
        params: `GreedyParams`.
        ik_params: CLIK tuning for `numerical_ik`.

    Returns:
        JointPath (method ``greedy``): s = the steps' path parameters, q (M, 7); on failure the
        longest partial path found, `fraction` = its share of the path, and the reason of that
        try. ``stats``: tries.
    """
    t0 = time.perf_counter()
    p = params or GreedyParams()
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    s = waypoint_grid(path, p.step_m, p.step_rad, p.n_min, p.n_max)
    poses = path.pose(s)
    n0 = checker.n_checks
    solves = 0
    best: tuple[int, list[FloatArray], str] = (-1, [], "")
    tries = 0
    for _ in range(p.start_attempts):
        tries += 1
        start = numerical_goal(
            robot, checker, poses[0], rng=gen, max_attempts=p.start_max_attempts, params=ik_params
        )
        solves += start.ik_solves
        if not start.success or start.q is None:
            if best[0] < 0:
                best = (0, [], f"no collision-free IK solution at s = 0: {start.reason}")
            break
        qs = [start.q]
        reason = ""
        for k in range(1, len(s)):
            res = numerical_ik(
                robot, poses[k], rng=gen, q0=qs[-1], max_restarts=0, params=ik_params
            )
            solves += 1
            if not res.success or res.q is None:
                reason = f"IK from the previous step did not converge at s = {s[k]:.3f}"
                break
            jump = float(np.max(np.abs(res.q - qs[-1])))
            if jump > p.jump_threshold:
                reason = f"joint jump of {jump:.3f} rad at s = {s[k]:.3f}"
                break
            if not checker.valid(res.q):
                reason = f"collision at s = {s[k]:.3f}"
                break
            qs.append(res.q)
        if len(qs) > best[0]:
            best = (len(qs), qs, reason)
        if len(qs) == len(s):
            break
    n_ok, qs, reason = best
    frac = max(0, n_ok - 1) / (len(s) - 1)
    done = n_ok == len(s)
    return JointPath(
        success=done,
        s=s[: max(n_ok, 0)] if n_ok > 0 else np.zeros(0),
        q=np.array(qs, dtype=float).reshape(-1, 7),
        method="greedy",
        time_s=time.perf_counter() - t0,
        ik_solves=solves,
        collision_checks=checker.n_checks - n0,
        reason="" if done else reason,
        fraction=frac,
        stats={"tries": float(tries)},
    )
