"""MoveIt computeCartesianPath-style path following: greedy seeded IK with a jump threshold."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from bench.counting import configs_checked
from bench.goals import numerical_goal
from bench.numik import NumIKParams, numerical_ik
from bench.results import JointPath
from bench.validate import _positive_float, _positive_int
from bench.waypoints import waypoint_grid
from planner.planning.motion.joint_motion import JointSpaceChecker

if TYPE_CHECKING:
    from planner.planning.paths.spec import CartesianPath
    from planner.robot.model import Robot

FloatArray = NDArray[np.float64]

__all__ = ["GreedyParams", "greedy_cartesian_path"]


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
        checker: validity of configurations (collision model wrapped by a
            `bench.counting.CountingCollision`, which counts the collision checks).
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
    n0 = configs_checked(checker)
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
        collision_checks=configs_checked(checker) - n0,
        reason="" if done else reason,
        fraction=frac,
        stats={"tries": float(tries)},
    )
