"""The cheap candidate first: Ψ(s) of the margin objective with no feasibility map.

`planner.planning.strategies.follow` tries this before it builds any map: the exact grid optimum of
the margin over the whole (s, Ψ) grid of a configuration (`bottleneck.GridProgramme`, margins
evaluated lazily), its grid path checked exactly state by state along every motion (the IK, the
joint limits and coal, as the corridor search checks) with the margin at least HIGH x the optimum,
then smoothed under the same threshold. No map means no certified sets and no connectivity sweep:
when the candidate fails its check, the caller falls back to the maps, their connectivity analysis
(which alone may refuse a path) and the corridor search.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from planner.core.intervals import IntervalSet
from planner.core.types import FloatArray
from planner.errors import NoPlanError, UnreachableError
from planner.planning.objectives.objective import Objective, margin_at_least, state_margins
from planner.planning.paths.spec import CartesianPath
from planner.planning.search.types import PsiPath
from planner.planning.strategies.corridor import HIGH
from planner.planning.strategies.margin.lazy_dp import Budget
from planner.planning.strategies.problem import Outcome, OutcomeKind, PathProblem
from planner.robot.ik import GC
from planner.robot.model import Robot

if TYPE_CHECKING:
    from planner.planning.strategies.margin.estimate import CoarseRanking

log = logging.getLogger(__name__)

__all__ = [
    "CANDIDATE_BUDGET",
    "CandidateOutcome",
    "MarginOracle",
    "check_candidate",
    "grid_candidate",
]

#: Clearance queries the map-free programmes may make in all before the candidate is given up
#: for the maps (whose corridor programmes reuse the margins found)...
CANDIDATE_BUDGET = 20_000
#: ... and after PROBE queries, when fewer than MIN_FEASIBLE of them were collision-free (a
#: thin feasible region: paper_fig27 has none free among its first 2,000, the shelf 21 %, the
#: other shipped scenes 34-87 %), the map, which rules out whole arcs at once, is cheaper.
PROBE, MIN_FEASIBLE = 2000, 0.3


class MarginOracle:
    """Exact state test without a map: reachable, within the limits, collision-free with the
    margin objective at least `threshold` (planner.planning.search.types.FeasibilityOracle).

    Args:
        robot: the arm with the hard limits (URDF limits less its joint_margin).
        collision: the collision model, or None.
        path: the tool path.
        gc: the configuration.
        objective: the margin scales.
        threshold: smallest accepted margin.
    """

    def __init__(
        self,
        robot: Robot,
        collision: Any,
        path: CartesianPath,
        gc: GC,
        objective: Objective,
        threshold: float,
    ) -> None:
        self.robot, self.collision, self.path, self.gc = robot, collision, path, gc
        self.objective = objective
        self.threshold = float(threshold)

    def _joints(self, s: FloatArray, psi: FloatArray) -> FloatArray:
        s = np.atleast_1d(np.asarray(s, dtype=float))
        psi = np.atleast_1d(np.asarray(psi, dtype=float))
        q: FloatArray = self.robot.ik_batch(self.path.pose(np.clip(s, 0.0, 1.0)), psi, self.gc,
                                            on_unreachable="nan")  # fmt: skip
        return q

    def margins(self, s: FloatArray, psi: FloatArray) -> FloatArray:
        """Margins of states (s_i, Ψ_i) [rad]; -inf where infeasible."""
        q = self._joints(s, psi)
        return state_margins(self.robot, self.collision, q, self.objective)

    def is_valid_batch(self, s: FloatArray, psi: FloatArray) -> NDArray[np.bool_]:
        """Exact test of (N,) states: margin >= threshold (`margin_at_least`, no distances)."""
        q = self._joints(s, psi)
        return margin_at_least(self.robot, self.collision, q, self.objective, self.threshold)

    def is_valid(self, s: float, psi: float) -> bool:
        """Exact test of one state."""
        return bool(self.is_valid_batch(np.array([s]), np.array([psi]))[0])

    def _limits(self, s: float) -> list[tuple[float, float]]:
        try:
            return self.robot.joint_limit_intervals(self.path.pose(s), self.gc).intervals
        except UnreachableError:
            return IntervalSet.empty().intervals

    def start_set(self) -> list[tuple[float, float]]:
        """Joint-limit pieces at s = 0 (a superset of the valid start states)."""
        return self._limits(0.0)

    def goal_set(self) -> list[tuple[float, float]]:
        """Joint-limit pieces at s = 1 (a superset of the valid goal states)."""
        return self._limits(1.0)


def check_candidate(
    problem: PathProblem,
    gc: GC,
    grid_s: FloatArray,
    grid_psi: FloatArray,
    optimum: float,
    *,
    high: float = HIGH,
) -> PsiPath | None:
    """The grid path (grid_s, grid_psi unwrapped) if it passes the exact check with margin >=
    high x optimum (smoothed under that threshold), else None.

    Args:
        problem: the path (`problem.map_robot`: the hard limits; the collision model, the
            objective's scales, the settings' resolutions, dΨ/ds bound and smoothing, the
            start Ψ the polyline is moved onto, or None, and the joint margin).
        gc: the configuration.
        grid_s, grid_psi: the candidate polyline (`Bottleneck.s`, `Bottleneck.psi`).
        optimum: its grid value (> 0, else no candidate).
        high: the fraction of the optimum the path must keep.
    """
    from planner.planning.strategies.corridor import seeded_path

    if not (math.isfinite(optimum) and optimum > 0.0) or grid_psi.size < 2:
        return None
    p = problem
    oracle = MarginOracle(p.map_robot, p.collision, p.path, gc, p.objective, high * optimum)
    got = seeded_path(oracle, p.settings, grid_s, grid_psi, p.start_psi, "grid candidate")
    if got is None:
        log.info("grid candidate of gc %s fails the exact check; mapping", tuple(gc))
    return got


@dataclass(frozen=True, eq=False)
class CandidateOutcome:
    """What `grid_candidate` did.

    Attributes:
        found: (gc, Ψ(s), s (N,), q (N, 7)) of the candidate that passed, or None.
        dps: {gc: Bottleneck} the map-free grid optimum of every configuration evaluated
            (incomplete ones: an upper bound, and the margins evaluated so far).
        tried: {gc: outcome} for the configurations considered (when found).
        dp_time: seconds in the grid programmes; check_time: seconds checking the candidate.
    """

    found: tuple[GC, PsiPath, FloatArray, FloatArray] | None
    dps: dict[GC, Any]
    tried: dict[GC, Outcome]
    dp_time: float
    check_time: float


def grid_candidate(
    problem: PathProblem, ranking: CoarseRanking, *, budget: int | None = None
) -> CandidateOutcome:
    """The best configuration's map-free grid optimum and its grid path, checked exactly.

    The configurations are taken in the order of their coarse estimates (`ranking`, best
    first) as the map flow takes them: each one's lazy programme (`bottleneck.GridProgramme`)
    runs until it is complete or its bound drops to the best optimum found (it cannot win: no
    more clearance is asked for it), and a configuration whose estimate does not beat that
    optimum is not run (nor is its estimate completed). The winner's grid path is checked
    exactly (`check_candidate`) and turned into a joint path. The programmes stop early (no
    candidate; the maps decide) when the states asked exceed `budget`, or when a programme
    has had PROBE states asked and fewer than MIN_FEASIBLE of them were collision-free.

    Args:
        problem: the path (with a collision model): `problem.map_robot` (the hard limits) for
            the programmes and checks, `problem.robot` (URDF limits) for the joint path.
        ranking: the coarse estimates of the configurations (`estimate.CoarseRanking`).
        budget: clearance queries allowed in all (default CANDIDATE_BUDGET).

    Returns:
        The outcome; its `dps` hold the Bottleneck of every configuration run (an upper bound
        of its optimum, exact where complete, and the margins asked so far, for reuse by the
        maps).
    """
    from planner.planning.strategies.margin.bottleneck import GridProgramme
    from planner.planning.timing.joint_path import joint_path

    budget = CANDIDATE_BUDGET if budget is None else budget
    t0 = time.perf_counter()
    progs: dict[GC, Any] = {}
    winner: GC | None = None
    best = -math.inf
    spent = 0
    stopped = False
    order: list[GC] = []
    while (g := ranking.next(set(order), best if winner is not None else None)) is not None:
        order.append(g)
        gp = GridProgramme(problem, g, seed=ranking.witnesses(g))
        progs[g] = p = gp.prog
        n0 = p.n_evaluated
        stopped = p.run(floor=best, budget=Budget(budget - spent + n0, PROBE, MIN_FEASIBLE))
        spent += p.n_evaluated - n0
        if stopped:
            log.info(
                "grid candidate: left to the maps after %d clearance queries (gc %s: %d "
                "asked, %d feasible, bound %.3f)", spent, tuple(g), p.n_evaluated,
                p.n_feasible, p.value,
            )  # fmt: skip
        progs[g] = gp
        if stopped:
            break
        if p.complete and p.value > best:
            winner, best = g, p.value
    dps = {h: gp.bottleneck() for h, gp in progs.items()}
    dp_time = time.perf_counter() - t0
    t0 = time.perf_counter()
    if winner is None or stopped:
        return CandidateOutcome(None, dps, {}, dp_time, 0.0)
    g = winner
    d = dps[g]
    found = None
    psi_path = check_candidate(problem, g, d.s, d.psi, d.value)
    if psi_path is not None:
        try:
            s_dense, q_dense = joint_path(problem.robot, problem.path, g, psi_path)
            found = (g, psi_path, s_dense, q_dense)
        except NoPlanError as exc:
            log.info("grid candidate of gc %s: joint path failed: %s", tuple(g), exc)
    tried: dict[GC, Outcome] = {}
    if found is not None:
        for h in order + [h for h in ranking.gcs if h not in progs]:
            if h == g:
                msg = "planned (grid candidate, without searching a feasibility map)"
                tried[h] = Outcome(OutcomeKind.PLANNED, msg)
            elif h in dps:
                msg = (
                    f"not mapped: its grid bound {dps[h].value:.3f} does not exceed the "
                    f"optimum {d.value:.3f} of gc {tuple(g)}"
                )
                tried[h] = Outcome(OutcomeKind.NOT_MAPPED, msg)
            else:
                exact = "" if ranking.known(h) else "at most "
                msg = (
                    f"not mapped: its coarse margin estimate ({exact}{ranking.upper(h):.3f}) "
                    f"does not exceed the optimum {d.value:.3f} found"
                )
                tried[h] = Outcome(OutcomeKind.NOT_MAPPED, msg)
    return CandidateOutcome(found, dps, tried, dp_time, time.perf_counter() - t0)
