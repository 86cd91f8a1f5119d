"""7-D joint-space planning: validity checks of configurations and motions, OMPL, densification."""

from __future__ import annotations

import gc
import logging
import math
import time
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from bench.results import JointPath, _empty_path
from bench.validate import _joints, _positive_float
from planner.errors import InputError

if TYPE_CHECKING:
    from planner.robot.model import Robot

log = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

__all__ = [
    "JOINT_PLANNERS",
    "MOTION_RESOLUTION",
    "JointSpaceChecker",
    "densify_joint_path",
    "plan_joint_motion",
]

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
