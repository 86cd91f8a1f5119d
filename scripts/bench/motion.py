"""The 7-D joint-space motion baseline: `plan_joint_motion` as a benchmarked `JointPath`."""

from __future__ import annotations

import time

from numpy.typing import ArrayLike

from bench.counting import configs_checked
from bench.results import JointPath, _empty_path
from planner.errors import NoPlanError
from planner.planning.motion.joint_motion import JointSpaceChecker, plan_joint_motion

__all__ = ["joint_motion_path"]


def joint_motion_path(
    checker: JointSpaceChecker,
    q_start: ArrayLike,
    q_goal: ArrayLike,
    *,
    algorithm: str = "RRTConnect",
    time_limit: float = 5.0,
    seed: int = 0,
    range_: float | None = 0.5,
) -> JointPath:
    """OMPL planning in the 7-D joint space
    (`planner.planning.motion.joint_motion.plan_joint_motion`).

    Args:
        checker: validity of configurations and motions; its collision model is a
            `bench.counting.CountingCollision`, which counts the collision checks.
        q_start, q_goal: (7,) configurations [rad].
        algorithm: an OMPL planner of `JOINT_PLANNERS`.
        time_limit: planner budget [s].
        seed: OMPL's random seed.
        range_: the planner's range [rad], None for OMPL's default.

    Returns:
        JointPath (method = the planner): s = normalised joint-space arc length, q (M, 7); on
        failure (invalid start or goal, no path in time) success is False with the reason of
        the `NoPlanError`, q empty. ``stats``: raw and simplified waypoint counts.

    Raises:
        InputError: bad configurations, algorithm, time limit or seed.
    """
    t0 = time.perf_counter()
    n0 = configs_checked(checker)
    try:
        m = plan_joint_motion(
            checker,
            q_start,
            q_goal,
            algorithm=algorithm,
            time_limit=time_limit,
            seed=seed,
            range_=range_,
        )
    except NoPlanError as exc:
        return _empty_path(algorithm, t0, str(exc), collision_checks=configs_checked(checker) - n0)
    return JointPath(
        success=True,
        s=m.s,
        q=m.q,
        method=algorithm,
        time_s=time.perf_counter() - t0,
        collision_checks=configs_checked(checker) - n0,
        stats={"raw_waypoints": float(m.raw_waypoints), "waypoints": float(m.q.shape[0])},
    )
