"""The feasible objective's plan of one path by continuation, before any feasibility map."""

from __future__ import annotations

import logging
import time
from typing import Any

import numpy as np

from planner.errors import NoPlanError
from planner.planning.feasibility import build_feasibility_map
from planner.planning.follow_types import PathFollow
from planner.planning.joint_path import joint_path
from planner.planning.objective import Objective
from planner.planning.paths import CartesianPath
from planner.planning.search_types import SearchSettings
from planner.robot.ik import GC
from planner.robot.model import Robot

log = logging.getLogger(__name__)

__all__ = ["by_continuation"]


def by_continuation(
    map_robot: Robot,
    robot: Robot,
    collision: Any,
    path: CartesianPath,
    settings: SearchSettings,
    objective: Objective,
    order: list[GC],
    screen: dict[GC, tuple[float, str]],
    start_psi: float | None,
    joint_margin: float,
    t_map: float,
) -> tuple[PathFollow | None, dict[GC, str]]:
    """The feasible objective's plan by continuation (planner.planning.continuation): the
    configurations the limits screen keeps, in its order, the first whose stepping reaches
    s = 1 and whose joint path is continuous; None if none does (the maps decide then), and
    {gc: what happened} for the configurations tried."""
    from planner.planning.continuation import BUFFER, continue_path

    t0 = time.perf_counter()
    tried: dict[GC, str] = {}
    todo = [g for g in order if not np.isfinite(screen[g][0])]
    for g in order:
        if g not in todo:
            tried[g] = f"not tried: {screen[g][1]} at s = {screen[g][0]:.3f} (limits screen)"
    # with a clearance buffer first; then, for passages narrower than it, without
    for g, buffer in [(g, BUFFER) for g in todo] + [(g, 0.0) for g in todo]:
        c = continue_path(map_robot, collision, path, g, settings, objective,
                          start_psi=start_psi, joint_margin=joint_margin,
                          buffer=buffer)  # fmt: skip
        note = "" if buffer > 0.0 else " (without the clearance buffer)"
        if c.psi_path is None:
            tried[g] = f"continuation stopped at s = {c.furthest_s:.3f}: {c.reason}{note}"
            continue
        try:
            s_dense, q_dense = joint_path(robot, path, g, c.psi_path)
        except NoPlanError as exc:
            tried[g] = f"continuation: joint path failed{note}: {exc}"
            continue
        if collision is not None:
            hit = collision.first_collision_q(q_dense)
            if hit >= 0:  # between the checked states (the stepping keeps a buffer)
                tried[g] = f"continuation: the joint path collides at s = {s_dense[hit]:.3f}{note}"
                continue
        if buffer > 0.0:
            # the stepping's states carry the joint path to the timing: the spline through
            # them stays within ~0.01 mm of the path and far inside the buffer (toppra on 2.5x
            # fewer knots: half the time, durations within -8 % / +7 % on the shipped scenes)
            s_dense = np.array(c.psi_path.s)
            q_dense = robot.ik_batch(path.pose(s_dense), c.psi_path.psi, g)
        tried[g] = "planned (continuation, no feasibility map needed)"
        search = time.perf_counter() - t0
        t_lim = time.perf_counter()
        fmap = build_feasibility_map(map_robot, path, g, None)  # the plot's background
        for h in order:
            tried.setdefault(h, "not tried: an earlier configuration planned")
        return PathFollow(
            gc=g, psi_path=c.psi_path, fmap=fmap, maps={}, tried=tried, s=s_dense, q=q_dense,
            stage_times={"map": t0 - t_map, "search": search,
                         "limits_map": time.perf_counter() - t_lim},
            objective=objective,  # no margin value: the feasible objective measures none
        ), tried  # fmt: skip
    log.info("continuation failed in every configuration; the maps decide")
    return None, tried
