"""Follow one Cartesian path: the objective's strategy, its explicit fallback, the refusal."""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Sequence
from typing import Any

from planner.planning.objectives.objective import Objective
from planner.planning.paths.spec import CartesianPath
from planner.planning.search.types import SearchSettings
from planner.planning.strategies import length
from planner.planning.strategies.feasible import plan as feasible
from planner.planning.strategies.margin import plan as margin
from planner.planning.strategies.problem import Outcome, PathProblem, Refusal, Strategy
from planner.planning.strategies.result import PathFollow, furthest_json, objective_json
from planner.planning.timing.joint_path import JOINT_PATH_DS, MAX_JOINT_STEP, fail_message
from planner.robot.ik import GC
from planner.robot.model import Robot

log = logging.getLogger(__name__)

__all__ = [
    "FALLBACK",
    "JOINT_PATH_DS",
    "MAX_JOINT_STEP",
    "STRATEGIES",
    "PathFollow",
    "fail_message",
    "follow_path",
    "furthest_json",
    "objective_json",
    "plan_path",
]

#: The strategy of each objective type (`Objective.type`).
STRATEGIES: dict[str, Strategy] = {
    "feasible": feasible.plan,
    "length": length.plan,
    "margin": margin.plan,
}
#: The strategy that takes over when one refuses: the feasible objective's continuation
#: falls back to the length strategy's maps and searches (with the feasible objective).
FALLBACK: dict[str, str] = {"feasible": "length"}


def follow_path(
    robot: Robot,
    collision: Any,
    path: CartesianPath,
    settings: SearchSettings,
    *,
    gcs: Sequence[GC] | None = None,
    start_psi: float | None = None,
    objective: Objective | None = None,
    joint_margin: float = 0.0,
) -> PathFollow:
    """Find a configuration and Ψ(s) that follow the path, and the joint path q(s).

    The arguments make a `PathProblem` (see there; one with a progress callback goes to
    `plan_path` directly); `plan_path` plans it.

    Raises:
        BlockedPathError: (a NoPlanError) no configuration's region joins s = 0 to s = 1.
        NoPlanError: the searches found nothing in the time limit.
        InputError: a joint_margin that is negative or closes a joint's range.
    """
    problem = PathProblem(
        robot, collision, path, settings, gcs=tuple(gcs) if gcs is not None else GC.all(),
        objective=objective or Objective(), start_psi=start_psi, joint_margin=joint_margin,
    )  # fmt: skip
    return plan_path(problem)


def plan_path(problem: PathProblem) -> PathFollow:
    """The objective's strategy (`STRATEGIES`), then its fallback (`FALLBACK`) if it refuses.

    margin (planner.planning.strategies.margin.plan): the cheap candidate, then the maps'
    bottleneck race; length (planner.planning.strategies.length): the first joining
    configuration whose corridor search works; feasible (planner.planning.strategies.feasible.
    plan): continuation without maps, falling back to the length strategy's maps. A fallback's
    plan keeps the earlier strategy's outcomes in front of its own, and its stage times add up.

    Raises:
        NoPlanError: the last strategy's refusal (BlockedPathError when nothing joins).
    """
    kind = problem.objective.type
    earlier: Refusal | None = None
    while True:
        got = STRATEGIES[kind](problem)
        if isinstance(got, PathFollow):
            return _after(earlier, got) if earlier is not None else got
        if kind not in FALLBACK:
            raise got.error
        log.info("%s strategy refused (%s); falling back to %s", kind, got.error, FALLBACK[kind])
        earlier, kind = got, FALLBACK[kind]


def _after(earlier: Refusal, follow: PathFollow) -> PathFollow:
    """A fallback's plan with the refused strategy's outcomes and stage times merged in."""
    tried: dict[GC, Outcome] = {}
    for g, why in follow.tried.items():
        before = earlier.tried.get(g)
        by_continuation = before is not None and before.kind.by_continuation
        tried[g] = before.then(why) if before is not None and by_continuation else why
    times = dict(follow.stage_times)
    for stage, seconds in earlier.stage_times.items():
        times[stage] = times.get(stage, 0.0) + seconds
    return dataclasses.replace(follow, tried=tried, stage_times=times)
