"""Goal configurations for a pose: the conventional rejection loop and the exact arm-angle choice.

Both sides count their work the same way (`GoalResult.adjustments`).
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from bench.counting import as_counting, configs_checked
from bench.numik import NumIKParams, numerical_ik
from bench.results import GoalResult
from bench.validate import _joints, _positive_int
from planner.errors import NoPlanError
from planner.planning.motion.joint_motion import JointSpaceChecker
from planner.planning.motion.reach import gc_order, reach_goal
from planner.robot.ik import GC

if TYPE_CHECKING:
    from planner.robot.model import Robot

__all__ = ["arm_angle_goal", "numerical_goal"]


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
        checker: validity of configurations (the scene's collision model, wrapped by
            `bench.counting.CountingCollision`, which counts the collision checks).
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
    n0 = configs_checked(checker)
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
        collision_checks=configs_checked(checker) - n0,
        time_s=time.perf_counter() - t0,
        reason=reason,
    )


def arm_angle_goal(
    robot: Robot,
    collision: Any,
    T: ArrayLike,
    *,
    q_start: ArrayLike | None = None,
    gcs: tuple[GC, ...] | None = None,
) -> GoalResult:
    """The arm-angle goal configuration (`planner.planning.motion.reach.reach_goal`), with its work.

    One exact feasible-set computation per configuration tried (in `gc_order`, up to the one
    chosen, or all of them when every set is empty); the collision checks and coal queries are
    counted through a `CountingCollision` around `collision` (the one given, if it is one).

    Args:
        robot: the arm.
        collision: the scene's `CollisionModel` (or a `CountingCollision` around it).
        T: (4, 4) goal tool pose in the world frame [m].
        q_start: (7,) start configuration [rad] (its GC is tried first, its Ψ is aimed at).
        gcs: configurations allowed (default all eight).

    Returns:
        GoalResult (method ``arm-angle``); when every set is empty, success is False and the
        reason is that of the `NoPlanError`: the goal is then provably infeasible.
    """
    t0 = time.perf_counter()
    counter = as_counting(collision)
    n0 = counter.configs_checked
    order = gc_order(robot, q_start, gcs)
    try:
        g = reach_goal(robot, counter, T, q_start=q_start, gcs=order)
    except NoPlanError as exc:
        return GoalResult(
            q=None,
            success=False,
            method="arm-angle",
            ik_solves=0,
            set_computations=len(order),
            collision_checks=counter.configs_checked - n0,
            time_s=time.perf_counter() - t0,
            reason=str(exc),
        )
    return GoalResult(
        q=g.q,
        success=True,
        method="arm-angle",
        ik_solves=0,
        set_computations=order.index(g.gc) + 1,
        collision_checks=counter.configs_checked - n0,
        time_s=time.perf_counter() - t0,
        gc=g.gc,
        psi=g.psi,
    )
