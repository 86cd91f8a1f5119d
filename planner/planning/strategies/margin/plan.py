"""The margin objective's strategy: the cheap candidate first, then the maps' bottleneck race."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from planner.planning.strategies.mapped import Found, MapFlow, follow_times
from planner.planning.strategies.problem import (
    Outcome,
    OutcomeKind,
    PathProblem,
    Refusal,
    StageTimer,
)
from planner.planning.strategies.result import PathFollow
from planner.robot.ik import GC

if TYPE_CHECKING:
    from planner.planning.strategies.margin.bottleneck import Bottleneck
    from planner.planning.strategies.margin.candidate import CandidateOutcome

__all__ = ["plan"]


def plan(problem: PathProblem) -> PathFollow | Refusal:
    """Ψ(s) of the margin objective: the worst margin along it as large as the grid allows.

    With a collision model the configurations are ranked by a coarse estimate of their
    optimum (planner.planning.strategies.margin.estimate: 5 deg x 5 % of s, no map) and the
    cheap candidate is tried first (planner.planning.strategies.margin.candidate): the
    map-free lazy programmes in that order, the winner's grid path checked exactly. When it
    fails, the configurations are mapped in the order of their bounds (those whose bound
    cannot beat the best optimum found are skipped), every joining one gets its exact grid
    optimum in its corridor (the bottleneck programme), and they are searched best first.
    Refused when none joins or when the searches run out of time.
    """
    timer = StageTimer()
    flow = MapFlow(problem, timer)
    bounds: dict[GC, float] = {}
    todo = list(flow.order)
    cand: CandidateOutcome | None = None
    if problem.collision is not None:
        cand, bounds = _candidate(problem, flow, timer)
        if cand.found is not None:
            return _candidate_follow(problem, flow, timer, cand, cand.found)
        todo = sorted(bounds, key=lambda g: -bounds[g]) + [g for g in flow.order if g not in bounds]
    dps = _race(problem, flow, timer, todo, bounds, cand)
    if not dps:
        return flow.blocked()
    joined = sorted(dps, key=lambda g: -dps[g].value)
    optimum = max(d.value for d in dps.values())
    for g in joined:
        found = flow.attempt(g, dps[g])
        if found is not None:
            return flow.follow(found, dps, optimum)
        if flow.expired():
            break
    return flow.out_of_time(joined)


def _candidate(
    problem: PathProblem, flow: MapFlow, timer: StageTimer
) -> tuple[CandidateOutcome, dict[GC, float]]:
    """The coarse ranking and the cheap candidate; and the bounds of the configurations the
    limits do not rule out (the programmes' where they ran: exact upper bounds; else the
    estimates)."""
    from planner.planning.strategies.margin.candidate import grid_candidate
    from planner.planning.strategies.margin.estimate import CoarseRanking

    full = [g for g in flow.order if not np.isfinite(flow.screen[g][0])]
    with timer("bottleneck"):
        ranking = CoarseRanking(problem, full)
    cand = grid_candidate(problem, ranking)
    timer.add("bottleneck", cand.dp_time)
    timer.add("search", cand.check_time)
    if cand.found is not None:
        return cand, {}
    with timer("bottleneck"):
        bounds = {g: cand.dps[g].value if g in cand.dps else ranking.exact(g) for g in full}
    return cand, bounds


def _candidate_follow(
    problem: PathProblem,
    flow: MapFlow,
    timer: StageTimer,
    cand: CandidateOutcome,
    found: Found,
) -> PathFollow:
    """The plan of the cheap candidate (no map but the joint-limit one, the plot's background)."""
    g, psi_path, s_dense, q_dense = found
    with timer("limits_map"):
        fmap = problem.background_map(g)
    flow.tried.update(cand.tried)
    for h in flow.order:  # the configurations the joint limits ruled out
        if h not in flow.tried:
            first, why = flow.screen[h]
            msg = f"not mapped: {why} at s = {first:.3f} (limits screen)"
            flow.tried[h] = Outcome(OutcomeKind.LIMITS_SCREEN, msg)
    d = cand.dps[g]
    return PathFollow(
        gc=g, psi_path=psi_path, fmap=fmap, maps={}, tried=flow.tried, s=s_dense, q=q_dense,
        stage_times=follow_times(timer), objective=problem.objective,
        objective_value=problem.value(q_dense), objective_optimum=d.value,
        margin_grid=(d.s, d.grid_psi, d.values),
    )  # fmt: skip


def _race(
    problem: PathProblem,
    flow: MapFlow,
    timer: StageTimer,
    todo: list[GC],
    bounds: dict[GC, float],
    cand: CandidateOutcome | None,
) -> dict[GC, Bottleneck]:
    """Map the configurations in ``todo`` order, skipping those whose bound cannot beat the best
    optimum found; {gc: its exact grid optimum in its corridor} of those that join."""
    from planner.planning.strategies.margin.bottleneck import bottleneck_dp

    dps: dict[GC, Bottleneck] = {}
    best = -math.inf
    for g in todo:
        if g in bounds and bounds[g] <= best:
            msg = (
                f"not mapped: its bound {bounds[g]:.3f} does not exceed the "
                f"optimum {best:.3f} found"
            )
            flow.tried[g] = Outcome(OutcomeKind.NOT_MAPPED, msg)
            continue
        if not flow.analyse(g):
            continue
        run = cand.dps.get(g) if cand is not None else None
        with timer("bottleneck"):
            dps[g] = bottleneck_dp(
                problem, flow.maps[g], flow.components[g],
                prior=run.values if run is not None else None,
                prior_bounds=run.bounds if run is not None else None,
            )  # fmt: skip
        best = max(best, dps[g].value)
    return dps
