"""Follow one Cartesian path: per-GC feasibility maps, the (s, Ψ) search, the joint path q(s)."""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from planner.errors import NoPlanError
from planner.planning.maps.blocking import BlockedPathError
from planner.planning.maps.connectivity import Connectivity, analyse_connectivity
from planner.planning.maps.feasibility import (
    FeasibilityMap,
    Progress,
    build_feasibility_map,
    limits_only_screen,
)
from planner.planning.objectives.objective import Objective, state_margins, with_joint_margin
from planner.planning.paths.spec import CartesianPath
from planner.planning.search.types import PsiPath, SearchSettings
from planner.planning.strategies.result import PathFollow, furthest_json, objective_json
from planner.planning.timing.joint_path import (
    JOINT_PATH_DS,
    MAX_JOINT_STEP,
    fail_message,
    joint_path,
)
from planner.robot.ik import GC, FloatArray
from planner.robot.model import Robot

log = logging.getLogger(__name__)

__all__ = [
    "JOINT_PATH_DS",
    "MAX_JOINT_STEP",
    "PathFollow",
    "fail_message",
    "follow_path",
    "furthest_json",
    "objective_json",
]


def _blocked(
    components: dict[GC, Connectivity], maps: dict[GC, FeasibilityMap], path: CartesianPath
) -> BlockedPathError:
    """The refusal when no configuration's region joins s = 0 to s = 1 (best one named)."""
    best = max(components.values(), key=lambda c: (c.furthest_s, c.band_s))
    s_fail = best.closed_s if np.isfinite(best.closed_s) else 0.0
    tool = path.pose(min(max(float(s_fail), 0.0), 1.0))[:3, 3]
    msg = f"no plan: {best.reason(tool)} (gc {tuple(best.gc)} gets furthest)"
    return BlockedPathError(
        msg,
        components,
        maps,
        s=float(s_fail),
        reason=str(best.blocker) if best.blocker is not None else "blocked",
        gc=best.gc,
        psi=best.blocking_psi,
        blocker=best.blocker,
    )


def _value(
    robot: Robot, collision: Any, q: FloatArray, objective: Objective, joint_margin: float
) -> float:
    """The margin of a joint path: the worst over its samples (robot: the hard limits)."""
    return float(np.min(state_margins(robot, collision, q, objective, joint_margin=joint_margin)))


def follow_path(
    robot: Robot,
    collision: Any,
    path: CartesianPath,
    settings: SearchSettings,
    *,
    gcs: Sequence[GC] | None = None,
    start_psi: float | None = None,
    progress: Progress | None = None,
    objective: Objective | None = None,
    joint_margin: float = 0.0,
) -> PathFollow:
    """Find a configuration and Ψ(s) that follow the path, and the joint path q(s).

    Configurations are screened on the joint limits alone. With the margin objective and a
    collision model the cheap candidate comes first (planner.planning.strategies.margin.candidate):
    each
    configuration's exact grid optimum over the whole (s, Ψ) grid, margins evaluated lazily, no
    map; the best one's grid path, checked exactly along every motion, is the plan when it
    passes. Otherwise (and for the length objective) each one's feasibility map is
    built and swept (planner.planning.maps.connectivity): if no configuration's feasible region
    joins
    s = 0 to s = 1 under the dΨ/ds bound, the path is refused at once (BlockedPathError, which
    says where the band closes, what closes it and where the next band opens). OMPL runs only in
    configurations that join, inside their corridor. With the margin objective every joining
    configuration competes on the exact grid optimum of its worst margin (the bottleneck
    search) and the best is planned first; with the length objective they are tried in order of
    how far their limits allow. The feasible objective steps along the path first
    (planner.planning.strategies.feasible.continuation: no map, no optimisation), configuration by
    configuration,
    and falls back to the length objective's maps and searches only when every configuration
    runs into a dead end.

    Args:
        robot: the arm.
        collision: a collision model (planner.sets.collision.CollisionModel) or None.
        path: the tool path T(s), s in [0, 1].
        settings: search options (time_limit is the budget of all searches together).
        gcs: configurations to try (default: all eight).
        start_psi: Ψ at s = 0 [rad], or None to let the search choose.
        progress: callback (stage label, fraction) for long stages.
        objective: what Ψ(s) optimises (default: the margin objective).
        joint_margin: keep every joint this far inside its limits [rad] (hard constraint).

    Raises:
        BlockedPathError: (a NoPlanError) no configuration's region joins s = 0 to s = 1.
        NoPlanError: the searches found nothing in the time limit.
        InputError: a joint_margin that is negative or closes a joint's range.
    """
    from planner.planning.strategies.corridor import search_corridor
    from planner.planning.strategies.feasible.plan import by_continuation
    from planner.planning.strategies.margin.bottleneck import Bottleneck, bottleneck_dp
    from planner.planning.strategies.margin.candidate import grid_candidate
    from planner.planning.strategies.margin.estimate import CoarseRanking

    objective = objective or Objective()
    map_robot = with_joint_margin(robot, joint_margin)
    gcs = tuple(gcs) if gcs is not None else GC.all()
    t_map = time.perf_counter()
    stepped: dict[GC, str] = {}  # the continuation's outcomes (feasible objective)
    if objective.type == "feasible":
        got, stepped = by_continuation(map_robot, robot, collision, path, settings, objective,
                                        gcs, start_psi, joint_margin)  # fmt: skip
        if got is not None:
            return got
    screen = limits_only_screen(map_robot, path, gcs)
    tried: dict[GC, str] = {}
    order = sorted(gcs, key=lambda g: -screen[g][0])
    maps: dict[GC, FeasibilityMap] = {}
    all_maps: dict[GC, FeasibilityMap] = {}
    components: dict[GC, Connectivity] = {}
    margin = objective.type == "margin"

    def analyse(g: GC) -> bool:
        """Map and sweep configuration g; whether its region joins s = 0 to s = 1."""
        collide = collision if not np.isfinite(screen[g][0]) else None  # limits alone suffice
        fmap = build_feasibility_map(map_robot, path, g, collide, progress=progress)
        con, fmap = analyse_connectivity(fmap, settings.max_dpsi_ds, start_psi=start_psi)
        components[g] = con
        all_maps[g] = fmap  # limits-only maps too: the refusal's plot may need one
        if collide is not None or collision is None:
            maps[g] = fmap
        tried[g] = "joins s = 0 to s = 1" if con.joined else con.reason()
        return con.joined and g in maps

    dps: dict[GC, Bottleneck] = {}
    dp_time = 0.0
    bounds: dict[GC, float] = {}
    todo = list(order)
    deadline = time.perf_counter() + float(settings.time_limit)
    search_time = 0.0
    cand = None
    if margin and collision is not None:
        # Rank the configurations by a coarse estimate of their optimum (5 deg x 5 % of s, no
        # map, computed best first: planner.planning.strategies.margin.estimate), then try the
        # cheap candidate
        # first (planner.planning.strategies.margin.candidate): the map-free lazy programmes in
        # that order, and
        # the winner's grid path checked exactly. Maps only when that fails: in the bounds'
        # order, skipping those whose bound cannot win.
        t_dp = time.perf_counter()
        full = [g for g in order if not np.isfinite(screen[g][0])]
        ranking = CoarseRanking(
            map_robot, collision, path, full, objective, settings.max_dpsi_ds,
            start_psi=start_psi, joint_margin=joint_margin,
        )  # fmt: skip
        dp_time += time.perf_counter() - t_dp
        cand = grid_candidate(
            map_robot, robot, collision, path, settings, objective, ranking,
            start_psi=start_psi, joint_margin=joint_margin,
        )  # fmt: skip
        dp_time += cand.dp_time
        search_time += cand.check_time
        if cand.found is not None:
            g, psi_path, s_dense, q_dense = cand.found
            t_lim = time.perf_counter()
            fmap = build_feasibility_map(map_robot, path, g, None)  # the plot's background
            tried.update(cand.tried)
            for h in order:  # the configurations the joint limits ruled out
                if h not in tried:
                    why = screen[h][1]
                    tried[h] = f"not mapped: {why} at s = {screen[h][0]:.3f} (limits screen)"
            d = cand.dps[g]
            return PathFollow(
                gc=g, psi_path=psi_path, fmap=fmap, maps={}, tried=tried, s=s_dense, q=q_dense,
                stage_times={"map": time.perf_counter() - t_map - dp_time - search_time,
                             "search": dp_time + search_time, "bottleneck": dp_time,
                             "limits_map": time.perf_counter() - t_lim},
                objective=objective,
                objective_value=_value(map_robot, collision, q_dense, objective, joint_margin),
                objective_optimum=d.value,
                margin_grid=(d.s, d.grid_psi, d.values),
            )  # fmt: skip
        # the programmes' bounds where they ran (exact upper bounds), else the estimates
        t_dp = time.perf_counter()
        bounds = {g: cand.dps[g].value if g in cand.dps else ranking.exact(g) for g in full}
        dp_time += time.perf_counter() - t_dp
        todo = sorted(bounds, key=lambda g: -bounds[g]) + [g for g in order if g not in bounds]

    def attempt(g: GC) -> tuple[PsiPath, FloatArray, FloatArray] | None:
        """Search configuration g's corridor; (Ψ(s), s, q(s)) or None (reason in `tried`)."""
        nonlocal search_time
        t0 = time.perf_counter()
        try:
            if progress is not None:
                progress(f"search gc {tuple(g)}", 0.0)
            dp = dps.get(g)
            try:
                psi_path = search_corridor(
                    maps[g],
                    components[g],
                    settings,
                    objective,
                    start_psi=start_psi,
                    joint_margin=joint_margin,
                    optimum=dp.value if dp is not None else float("nan"),
                    seed_path=PsiPath(dp.s, dp.psi) if dp is not None and dp.psi.size else None,
                    deadline=deadline,
                )
            except NoPlanError as exc:
                tried[g] = f"search failed: {exc}"
                return None
            if progress is not None:
                progress(f"search gc {tuple(g)}", 1.0)
            try:
                s_dense, q_dense = joint_path(robot, path, g, psi_path)
            except NoPlanError as exc:
                tried[g] = f"joint path failed: {exc}"
                return None
            tried[g] = "planned"
            return psi_path, s_dense, q_dense
        finally:
            search_time += time.perf_counter() - t0

    joined: list[GC] = []
    best = -math.inf
    chosen: tuple[GC, PsiPath, FloatArray, FloatArray] | None = None
    for g in todo:
        if g in bounds and bounds[g] <= best:
            tried[g] = (
                f"not mapped: its bound {bounds[g]:.3f} does not exceed the "
                f"optimum {best:.3f} found"
            )
            continue
        if not analyse(g):
            continue
        joined.append(g)
        if margin:
            t_dp = time.perf_counter()
            run = cand.dps.get(g) if cand is not None else None
            dps[g] = bottleneck_dp(
                maps[g], components[g], objective, start_psi=start_psi,
                joint_margin=joint_margin, prior=run.values if run is not None else None,
                prior_bounds=run.bounds if run is not None else None,
            )  # fmt: skip
            dp_time += time.perf_counter() - t_dp
            best = max(best, dps[g].value)
            continue
        # the length objective: the first joining configuration (in order) whose search works
        found = attempt(g)
        if found is not None:
            chosen = (g, *found)
            break
        if time.perf_counter() >= deadline:
            break
    if not joined:
        for g in order:  # a refusal explains every configuration
            if g not in components:
                analyse(g)
        raise _blocked(components, all_maps, path)
    if margin:
        joined.sort(key=lambda g: -dps[g].value)
        for g in joined:
            found = attempt(g)
            if found is not None:
                chosen = (g, *found)
                break
            if time.perf_counter() >= deadline:
                break
    optimum = max((d.value for d in dps.values()), default=float("nan"))
    map_time = time.perf_counter() - t_map - dp_time - search_time
    if chosen is None:
        names = ", ".join(str(tuple(g)) for g in joined)
        raise NoPlanError(
            f"no plan: no path found within the {settings.time_limit:g} s time limit (the "
            f"feasible arm angles join s = 0 to s = 1 for gc {names})",
            reason="time limit",
            gc=joined[0],
        )
    g, psi_path, s_dense, q_dense = chosen
    fmap = maps[g]
    for h, why in stepped.items():
        if h in tried and why.startswith("continuation"):
            tried[h] = f"{why}; then {tried[h]}"

    value = _value(map_robot, collision, q_dense, objective, joint_margin)
    return PathFollow(
        gc=g,
        psi_path=psi_path,
        fmap=fmap,
        maps=maps,
        tried=tried,
        s=s_dense,
        q=q_dense,
        stage_times={"map": map_time, "search": dp_time + search_time, "bottleneck": dp_time},
        components=components,
        objective=objective,
        objective_value=value,
        objective_optimum=optimum,
        margin_grid=(dps[g].s, dps[g].grid_psi, dps[g].values) if g in dps else None,
    )
