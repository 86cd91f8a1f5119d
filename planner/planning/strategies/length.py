"""The length objective: the first joining configuration (by how far its limits allow) whose
corridor search works."""

from __future__ import annotations

from planner.planning.strategies.mapped import MapFlow
from planner.planning.strategies.problem import PathProblem, Refusal, StageTimer
from planner.planning.strategies.result import PathFollow
from planner.robot.ik import GC

__all__ = ["plan"]


def plan(problem: PathProblem) -> PathFollow | Refusal:
    """Ψ(s) of the length objective (and of the feasible one when its continuation fails).

    The configurations are mapped and swept in the order of the joint-limit screen (furthest
    first); the first one that joins s = 0 to s = 1 and whose corridor search and joint path
    work is the plan. Refused when none joins (`MapFlow.blocked`) or when the searches run out
    of time (`MapFlow.out_of_time`).
    """
    flow = MapFlow(problem, StageTimer())
    joined: list[GC] = []
    for g in flow.order:
        if not flow.analyse(g):
            continue
        joined.append(g)
        found = flow.attempt(g)
        if found is not None:
            return flow.follow(found, {})
        if flow.expired():
            break
    if not joined:
        return flow.blocked()
    return flow.out_of_time(joined)
