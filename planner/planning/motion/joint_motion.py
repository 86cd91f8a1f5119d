"""Free motions in the 7-D joint space: validity of configurations and motions, OMPL planning.

The checker and the motion-checking contract (`MOTION_RESOLUTION`) live in
`planner.planning.motion.joint_checker`; they are re-exported here.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from planner.core.types import FloatArray
from planner.errors import InputError, NoPlanError
from planner.planning.motion.joint_checker import (
    MOTION_RESOLUTION,
    JointSpaceChecker,
    joint_vector,
    positive_number,
)

log = logging.getLogger(__name__)

__all__ = [
    "JOINT_PLANNERS",
    "MOTION_RESOLUTION",
    "JointMotion",
    "JointSpaceChecker",
    "densify_joint_path",
    "plan_joint_motion",
]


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


@dataclass(frozen=True)
class JointMotion:
    """A collision-free joint path from a start to a goal configuration.

    Attributes:
        s: (M,) normalised joint-space arc length of the waypoints, 0 to 1.
        q: (M, 7) joint waypoints [rad], q[0] the start and q[-1] the goal.
        algorithm: the OMPL planner that found it.
        raw_waypoints: waypoints of the planner's path before simplification.
    """

    s: FloatArray
    q: FloatArray
    algorithm: str
    raw_waypoints: int


def densify_joint_path(q: ArrayLike, max_step: float) -> tuple[FloatArray, FloatArray]:
    """Subdivide a joint polyline so that consecutive points are at most max_step apart.

    Args:
        q: (M, 7) waypoints [rad], M >= 2, not all equal.
        max_step: largest Euclidean joint distance between output points [rad].

    Returns:
        (s, q_dense): s (K,) the normalised arc length (0 to 1) of the points, q_dense (K, 7);
        every input waypoint is kept (repeated waypoints are dropped).

    Raises:
        InputError: bad waypoints or step, or a path that does not move.
    """
    qa = np.asarray(q, dtype=float)
    step = positive_number(max_step, "max_step", "rad")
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
    range_: float | None = 0.5,
    simplify: bool = True,
) -> JointMotion:
    """OMPL planning of a free motion in the 7-D joint space from q_start to q_goal.

    State space ``RealVectorStateSpace(7)`` bounded by the checker's joint limits; validity
    ``checker.valid`` (limits + the scene's coal model); motions are checked every
    ``checker.resolution`` rad (OMPL's validity-checking resolution is set to that over the
    space's maximum extent), in batches for every planner but the KPIECE family. The planner
    runs for at most `time_limit`; an approximate solution is a failure. The solution is
    simplified by OMPL's ``PathSimplifier.simplifyMax`` (vertex reduction, shortcutting,
    B-spline smoothing, every change checked) and verified again with `checker` (if the
    simplified path fails, the raw one is used). RRT* and BIT* optimise until the time limit.
    OMPL is imported here, not when this module is.

    Not thread-safe: OMPL's log level and RNG seed are process-global.

    Args:
        checker: validity of configurations and motions.
        q_start, q_goal: (7,) configurations [rad].
        algorithm: one of `JOINT_PLANNERS`.
        time_limit: planner budget [s] (simplification comes on top).
        seed: seed of OMPL's random number generator (same seed, same path, as long as the
            planner finishes before the time limit).
        range_: the planner's range [rad] (longest motion added at once) where it has one;
            None for OMPL's default (0.2 of the space's extent).
        simplify: run the path simplifier.

    Returns:
        JointMotion from q_start to q_goal.

    Raises:
        InputError: bad configurations, algorithm, time limit or seed.
        NoPlanError: the start or the goal is invalid (says why), or no path was found in time.
    """
    qs, qg = joint_vector(q_start, "q_start"), joint_vector(q_goal, "q_goal")
    if algorithm not in JOINT_PLANNERS:
        raise InputError(
            f"algorithm: expected one of {', '.join(JOINT_PLANNERS)}, got {algorithm!r}"
        )
    limit = positive_number(time_limit, "time_limit", "s")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise InputError(f"seed: expected an int, got {seed!r}")
    if range_ is not None:
        range_ = positive_number(range_, "range_", "rad")
    for name, q in (("start", qs), ("goal", qg)):
        if not checker.valid(q):
            raise NoPlanError(
                f"joint motion: {name} configuration invalid ({checker.why_invalid(q)})",
                reason=f"{name} configuration invalid",
            )
    raw, waypoints = _solve(checker, qs, qg, algorithm, limit, int(seed), range_, simplify)
    if waypoints is None:
        raise NoPlanError(
            f"joint motion: no path found by {algorithm} within {limit:g} s",
            reason="no path found",
        )
    if waypoints.shape[0] < 2 or np.linalg.norm(waypoints[-1] - waypoints[0]) == 0.0:
        waypoints = np.vstack([qs, qg])
    length = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(waypoints, axis=0), axis=1))])
    s = length / length[-1] if length[-1] > 0 else np.linspace(0.0, 1.0, waypoints.shape[0])
    return JointMotion(s=s, q=waypoints, algorithm=algorithm, raw_waypoints=raw)


def _solve(
    checker: JointSpaceChecker,
    qs: FloatArray,
    qg: FloatArray,
    algorithm: str,
    limit: float,
    seed: int,
    range_: float | None,
    simplify: bool,
) -> tuple[int, FloatArray | None]:
    """Run the OMPL planner: (raw waypoint count, waypoints (M, 7) or None if none found)."""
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
    ou.RNG.setSeed(1 + (seed * 1_000_003) % (2**31 - 2))
    space = ob.RealVectorStateSpace(7)
    bounds = ob.RealVectorBounds(7)
    for i in range(7):
        bounds.setLow(i, float(checker.lower[i]))
        bounds.setHigh(i, float(checker.upper[i]))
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
    raw_count = 0
    waypoints: FloatArray | None = None
    try:
        planner.setProblemDefinition(pdef)
        planner.setup()
        planner.solve(limit)
        if pdef.hasExactSolution():
            path = pdef.getSolutionPath()
            raw = _states(path)
            raw_count = int(raw.shape[0])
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
    finally:
        planner.clear()
        pdef.clearSolutionPaths()
        del planner, pdef, validator, si, space, bounds, start, goal
        ou.setLogLevel(old_level)
    if errors:
        raise errors[0]
    return raw_count, waypoints


_VALIDATOR: list[Any] = []


def _motion_validator_class() -> Any:
    """An OMPL MotionValidator that checks a whole motion with one batched collision query.

    Same test as OMPL's discrete validator at the same resolution (`JointSpaceChecker.motion_ok`),
    but the interpolated states go to the collision model in one C++ batch (coarse to fine,
    stopping at the first collision) instead of one Python callback per state. Built on first
    use (importing this module does not import OMPL). Overloads with a last-valid-state output
    (KPIECE family) get a plain yes/no answer: they then discard a failed motion instead of
    keeping its valid part.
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
    """(M, 7) joint vectors of an OMPL geometric path."""
    return np.array([[st[i] for i in range(7)] for st in path.getStates()], dtype=float)
