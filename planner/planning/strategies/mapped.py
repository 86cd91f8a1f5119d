"""The map flow the length and margin strategies share: screen, map and sweep, search, refuse."""

from __future__ import annotations

import logging
import time
from typing import TYPE_CHECKING

import numpy as np

from planner.core.types import FloatArray
from planner.errors import NoPlanError
from planner.planning.maps.blocking import BlockedPathError
from planner.planning.maps.connectivity import Connectivity, analyse_connectivity
from planner.planning.maps.feasibility import (
    FeasibilityMap,
    build_feasibility_map,
    limits_only_screen,
)
from planner.planning.search.types import PsiPath
from planner.planning.strategies import corridor
from planner.planning.strategies.problem import (
    Outcome,
    OutcomeKind,
    PathProblem,
    Refusal,
    StageTimer,
)
from planner.planning.strategies.result import PathFollow
from planner.planning.timing.joint_path import joint_path
from planner.robot.ik import GC

if TYPE_CHECKING:
    from planner.planning.strategies.margin.bottleneck import Bottleneck

log = logging.getLogger(__name__)

__all__ = ["Found", "MapFlow", "follow_times"]

#: A planned configuration: (gc, Ψ(s), s (N,), q(s) (N, 7) [rad]).
Found = tuple[GC, PsiPath, FloatArray, FloatArray]


def follow_times(timer: StageTimer) -> dict[str, float]:
    """`PathFollow.stage_times` from a strategy's timer: "map" (screens, maps and sweeps, the
    joint-limit background map), "search" (programmes and searches), "bottleneck" (the
    programmes alone) and "limits_map" where a background map was built [s]."""
    out = {
        "map": timer["map"] + timer["limits_map"],
        "search": timer["bottleneck"] + timer["search"],
        "bottleneck": timer["bottleneck"],
    }
    if "limits_map" in timer.seconds:
        out["limits_map"] = timer["limits_map"]
    return out


class MapFlow:
    """One path's configurations through the maps: the joint-limit screen, each configuration's
    feasibility map and connectivity sweep, the corridor search, and the refusals.

    Args:
        problem: the path to follow.
        timer: where the stage times go.

    Attributes:
        screen: {gc: (first s where the joint limits alone close every Ψ (inf: never), why)}.
        order: the configurations by how far their limits allow, furthest first.
        tried: {gc: outcome} so far.
        maps: {gc: map} of the configurations mapped with collisions (or without a model).
        all_maps: {gc: map} of every configuration mapped (limits-only maps too).
        components: {gc: connectivity} of every configuration swept.
        deadline: `time.perf_counter()` value by which the searches stop.
    """

    def __init__(self, problem: PathProblem, timer: StageTimer) -> None:
        self.problem, self.timer = problem, timer
        with timer("map"):
            self.screen = limits_only_screen(problem.map_robot, problem.path, problem.gcs)
        self.order = sorted(problem.gcs, key=lambda g: -self.screen[g][0])
        self.tried: dict[GC, Outcome] = {}
        self.maps: dict[GC, FeasibilityMap] = {}
        self.all_maps: dict[GC, FeasibilityMap] = {}
        self.components: dict[GC, Connectivity] = {}
        self.deadline = time.perf_counter() + float(problem.settings.time_limit)

    def expired(self) -> bool:
        """Whether the search budget is spent."""
        return time.perf_counter() >= self.deadline

    def analyse(self, g: GC) -> bool:
        """Map and sweep configuration g; whether its region joins s = 0 to s = 1."""
        p = self.problem
        with self.timer("map"):
            # limits-only map where the limits alone already close every Ψ
            collide = p.collision if not np.isfinite(self.screen[g][0]) else None
            fmap = build_feasibility_map(p.map_robot, p.path, g, collide, progress=p.progress)
            con, fmap = analyse_connectivity(fmap, p.max_dpsi_ds, start_psi=p.start_psi)
        self.components[g] = con
        self.all_maps[g] = fmap  # limits-only maps too: the refusal's plot may need one
        if collide is not None or p.collision is None:
            self.maps[g] = fmap
        if con.joined:
            self.tried[g] = Outcome(OutcomeKind.JOINS, "joins s = 0 to s = 1")
        else:
            self.tried[g] = Outcome(OutcomeKind.BLOCKED, con.reason())
        return con.joined and g in self.maps

    def attempt(self, g: GC, dp: Bottleneck | None = None) -> Found | None:
        """Search configuration g's corridor (seeded by its bottleneck programme, if any);
        the plan or None (the reason in `tried`)."""
        p = self.problem
        with self.timer("search"):
            p.report(f"search gc {tuple(g)}", 0.0)
            try:
                psi_path = corridor.search_corridor(
                    self.maps[g],
                    self.components[g],
                    p.settings,
                    p.objective,
                    start_psi=p.start_psi,
                    optimum=dp.value if dp is not None else float("nan"),
                    seed_path=PsiPath(dp.s, dp.psi) if dp is not None and dp.psi.size else None,
                    deadline=self.deadline,
                )
            except NoPlanError as exc:
                self.tried[g] = Outcome(OutcomeKind.SEARCH_FAILED, f"search failed: {exc}")
                return None
            p.report(f"search gc {tuple(g)}", 1.0)
            try:
                s_dense, q_dense = joint_path(p.robot, p.path, g, psi_path)
            except NoPlanError as exc:
                msg = f"joint path failed: {exc}"
                self.tried[g] = Outcome(OutcomeKind.JOINT_PATH_FAILED, msg)
                return None
            self.tried[g] = Outcome(OutcomeKind.PLANNED, "planned")
            return g, psi_path, s_dense, q_dense

    def blocked(self) -> Refusal:
        """The refusal when no configuration's region joins s = 0 to s = 1: every configuration
        is analysed first (the refusal explains them all), the one that gets furthest named."""
        for g in self.order:
            if g not in self.components:
                self.analyse(g)
        best = max(self.components.values(), key=lambda c: (c.furthest_s, c.band_s))
        s_fail = best.closed_s if np.isfinite(best.closed_s) else 0.0
        tool = self.problem.path.pose(min(max(float(s_fail), 0.0), 1.0))[:3, 3]
        msg = f"no plan: {best.reason(tool)} (gc {tuple(best.gc)} gets furthest)"
        error = BlockedPathError(
            msg,
            self.components,
            self.all_maps,
            s=float(s_fail),
            reason=str(best.blocker) if best.blocker is not None else "blocked",
            gc=best.gc,
            psi=best.blocking_psi,
            blocker=best.blocker,
        )
        return Refusal(error, self.tried, follow_times(self.timer))

    def out_of_time(self, joined: list[GC]) -> Refusal:
        """The refusal when configurations join but no search found a path in the time limit."""
        names = ", ".join(str(tuple(g)) for g in joined)
        error = NoPlanError(
            f"no plan: no path found within the {self.problem.settings.time_limit:g} s time "
            f"limit (the feasible arm angles join s = 0 to s = 1 for gc {names})",
            reason="time limit",
            gc=joined[0],
        )
        return Refusal(error, self.tried, follow_times(self.timer))

    def follow(
        self, found: Found, dps: dict[GC, Bottleneck], optimum: float = float("nan")
    ) -> PathFollow:
        """The plan of a configuration that was mapped, searched and turned into q(s)."""
        g, psi_path, s_dense, q_dense = found
        d = dps.get(g)
        return PathFollow(
            gc=g,
            psi_path=psi_path,
            fmap=self.maps[g],
            maps=self.maps,
            tried=self.tried,
            s=s_dense,
            q=q_dense,
            stage_times=follow_times(self.timer),
            components=self.components,
            objective=self.problem.objective,
            objective_value=self.problem.value(q_dense),
            objective_optimum=optimum,
            margin_grid=(d.s, d.grid_psi, d.values) if d is not None else None,
        )
