"""Goal configurations for a pose: the conventional rejection loop and the exact arm-angle choice.

Both sides count their work the same way (`GoalResult.adjustments`).
"""

from __future__ import annotations

import logging
import time
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from bench.joint_space import JointSpaceChecker
from bench.numik import NumIKParams, numerical_ik
from bench.results import GoalResult
from bench.validate import _joints, _positive_int
from planner.robot.ik import GC, check_pose
from planner.sets.feasible import feasible_set

if TYPE_CHECKING:
    from planner.robot.model import Robot

log = logging.getLogger(__name__)

__all__ = ["exact_goal", "numerical_goal"]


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
