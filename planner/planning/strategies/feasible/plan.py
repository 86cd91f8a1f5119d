"""The feasible objective's plan of one path by continuation, before any feasibility map."""

from __future__ import annotations

import logging
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planner.core.poses import pose_error
from planner.errors import NoPlanError
from planner.planning.maps.feasibility import limits_only_screen
from planner.planning.paths.spec import CartesianPath
from planner.planning.search.types import PsiPath
from planner.planning.strategies.problem import (
    Outcome,
    OutcomeKind,
    PathProblem,
    Refusal,
    StageTimer,
)
from planner.planning.strategies.result import PathFollow
from planner.planning.timing.joint_path import joint_path
from planner.planning.timing.verify import PATH_TOL_M, PATH_TOL_RAD
from planner.robot.ik import GC
from planner.robot.model import Robot

log = logging.getLogger(__name__)

__all__ = ["by_continuation", "plan", "timing_knots"]

#: The spline through the stepping's states must keep the tool this close to the path [m, rad]
#: (a tenth of the final check's tolerance) to be timed instead of the dense samples.
KNOT_TOL_M, KNOT_TOL_RAD = 0.1 * PATH_TOL_M, 0.1 * PATH_TOL_RAD


def plan(problem: PathProblem) -> PathFollow | Refusal:
    """Ψ(s) of the feasible objective by continuation (`by_continuation`); refused, with the
    outcomes, when every configuration runs into a dead end (`follow` falls back to the maps of
    the length strategy then)."""
    timer = StageTimer()
    got, tried = by_continuation(problem, timer)
    if got is not None:
        return got
    error = NoPlanError("no plan: the continuation stopped in every configuration",
                        reason="continuation")  # fmt: skip
    return Refusal(error, tried, {"map": timer["map"], "search": timer["search"]})


def by_continuation(
    problem: PathProblem, timer: StageTimer | None = None
) -> tuple[PathFollow | None, dict[GC, Outcome]]:
    """The feasible objective's plan by continuation
    (planner.planning.strategies.feasible.continuation): the configurations in gcs' order, each
    screened on the joint limits alone when its turn comes (`feasibility.limits_only_screen`),
    the first whose stepping reaches s = 1 and whose joint path is continuous and
    collision-free; None if none does (the maps decide then), and {gc: what happened} for the
    configurations tried. Stage times go to ``timer``: "map" (the screens), "search" (the
    rest), "limits_map" (the plot's background map)."""
    from planner.planning.strategies.feasible.continuation import BUFFER

    p = problem
    timer = timer if timer is not None else StageTimer()
    tried: dict[GC, Outcome] = {}
    retry: list[GC] = []  # stopped where the buffer may be the cause: tried again without it

    def screened(g: GC) -> bool:
        with timer("map"):
            first, why = limits_only_screen(p.map_robot, p.path, (g,))[g]
        if np.isfinite(first):
            msg = f"not tried: {why} at s = {first:.3f} (limits screen)"
            tried[g] = Outcome(OutcomeKind.LIMITS_SCREEN, msg)
            return False
        return True

    def attempts() -> Iterator[tuple[GC, float]]:
        # with a clearance buffer first; then, for passages narrower than it, without
        for g in p.gcs:
            if screened(g):
                yield g, BUFFER
        for g in list(retry):
            yield g, 0.0

    for g, buffer in attempts():
        with timer("search"):
            got = _step(p, g, buffer)
        if isinstance(got, _Stopped):
            tried[g] = got.outcome
            if buffer > 0.0 and got.buffer_may_cause:
                retry.append(g)
            continue
        psi_path, s_dense, q_dense = got
        msg = "planned (continuation, without searching a feasibility map)"
        tried[g] = Outcome(OutcomeKind.PLANNED, msg)
        with timer("limits_map"):
            fmap = p.background_map(g)
        for h in p.gcs:
            msg = "not tried: an earlier configuration planned"
            tried.setdefault(h, Outcome(OutcomeKind.NOT_TRIED, msg))
        return PathFollow(
            gc=g, psi_path=psi_path, fmap=fmap, maps={}, tried=tried, s=s_dense, q=q_dense,
            stage_times={"map": timer["map"], "search": timer["search"],
                         "limits_map": timer["limits_map"]},
            objective=p.objective,  # no margin value: the feasible objective measures none
        ), tried  # fmt: skip
    log.info("continuation failed in every configuration; the maps decide")
    return None, tried


@dataclass(frozen=True)
class _Stopped:
    """A continuation pass that planned nothing: its outcome, and whether the clearance buffer
    may be the cause (a collision or start stop, a joint path that collides between states)."""

    outcome: Outcome
    buffer_may_cause: bool


def _step(
    p: PathProblem, g: GC, buffer: float
) -> tuple[PsiPath, NDArray[np.float64], NDArray[np.float64]] | _Stopped:
    """One continuation pass of configuration g: (Ψ(s), s, q(s)) of the knots to time, or
    what stopped it."""
    from planner.planning.strategies.feasible import continuation

    c = continuation.continue_path(p.map_robot, p.collision, p.path, g, p.settings,
                                   p.objective, start_psi=p.start_psi, buffer=buffer)  # fmt: skip
    note = "" if buffer > 0.0 else " (without the clearance buffer)"
    if c.psi_path is None:
        why = c.reason.value if c.reason is not None else ""
        msg = f"continuation stopped at s = {c.furthest_s:.3f}: {why}{note}"
        bound = c.reason is not None and c.reason.collision_bound
        return _Stopped(Outcome(OutcomeKind.CONTINUATION_STOPPED, msg), bound)
    try:
        s_dense, q_dense = joint_path(p.robot, p.path, g, c.psi_path)
    except NoPlanError as exc:
        msg = f"continuation: joint path failed{note}: {exc}"
        return _Stopped(Outcome(OutcomeKind.CONTINUATION_FAILED, msg), False)
    knots = timing_knots(p.map_robot, p.collision, p.path, g, c.psi_path, s_dense, q_dense,
                         rows=buffer > 0.0)  # fmt: skip
    if knots is None:  # between the checked states (the stepping keeps a buffer)
        msg = f"continuation: the joint path collides{note}"
        return _Stopped(Outcome(OutcomeKind.CONTINUATION_FAILED, msg), True)
    return c.psi_path, *knots


def timing_knots(
    robot: Robot,
    collision: Any,
    path: CartesianPath,
    gc: GC,
    psi_path: PsiPath,
    s_dense: NDArray[np.float64],
    q_dense: NDArray[np.float64],
    *,
    rows: bool = True,
) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """The knots (s, q) of the joint path the timing gets, after checking what it will follow.

    With ``rows``, the polyline's own states (Ψ(s)'s vertices, ~2.5x fewer than the dense
    samples: toppra takes half the time) when the spline through them (`timing.joint_spline`),
    sampled at s_dense, keeps the tool within KNOT_TOL of the path, stays inside the robot's
    limits and is collision-free (C++ check, the model's margins); else the dense samples
    (s_dense, q_dense: exact IK) if they are collision-free; None if they collide.

    Args:
        robot: the arm with the hard limits.
        collision: the collision model, or None.
        path, gc, psi_path: the tool path, the configuration and the planned Ψ(s).
        s_dense, q_dense: the dense joint path (`joint_path.joint_path`).
        rows: whether to try the polyline's states first.
    """
    from planner.planning.timing.parameterize import joint_spline

    def free(q: NDArray[np.float64]) -> bool:
        return collision is None or collision.first_collision_q(q) < 0

    if rows and psi_path.s.size >= 4:
        rs = np.array(psi_path.s, dtype=np.float64)
        rq = robot.ik_batch(path.pose(rs), psi_path.psi, gc)
        q_sp = np.asarray(joint_spline(rs, rq)(s_dense), dtype=np.float64)
        pe, re = pose_error(robot.fk_batch(q_sp), path.pose(s_dense))
        on_path = float(np.max(pe)) <= KNOT_TOL_M and float(np.max(re)) <= KNOT_TOL_RAD
        if on_path and bool(np.all(robot.within_limits(q_sp))) and free(q_sp):
            return rs, rq
    return (s_dense, q_dense) if free(q_dense) else None
