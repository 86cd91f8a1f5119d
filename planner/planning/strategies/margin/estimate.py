"""The coarse-grid estimate that ranks configurations before any exact programme runs.

`estimate_bottleneck` is the bottleneck programme (planner.planning.strategies.margin.bottleneck)
on a coarse grid (5 deg x 5 % of s), solved exactly by the lazy programme
(planner.planning.strategies.margin.lazy_dp: the joint term and the witness bounds as upper bounds,
the clearance asked only where the optimum needs it; the same value as every margin evaluated): it
ranks configurations and is no bound of the fine grid's optimum (a narrow obstacle between coarse
states is missed).

`CoarseRanking` gives the configurations in the order of their estimates without computing every
estimate: each lazy programme's value is an upper bound of its estimate at every round, so the
programme with the highest bound is advanced until the highest one is complete (that configuration
is next, exactly as a sort of all estimates would put it); a configuration whose bound falls to a
floor the caller gives (the best optimum found) is never needed.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from planner.core.types import FloatArray
from planner.planning.strategies.margin.bottleneck import lattice, lazy_programme
from planner.planning.strategies.margin.lazy_dp import LazyProgramme
from planner.planning.strategies.margin.witness import WitnessGrid, WitnessSet
from planner.robot.ik import GC

if TYPE_CHECKING:
    from planner.planning.strategies.problem import PathProblem

__all__ = ["COARSE_REACH", "CoarseRanking", "estimate_bottleneck"]

#: Rows and Ψ cells either side each witness bound reaches on the coarse grid.
COARSE_REACH = (2, 5)
#: The coarse grid: steps in s and Ψ [rad].
COARSE_DS, COARSE_DPSI = 0.05, math.radians(5.0)


class _Coarse(NamedTuple):
    prog: LazyProgramme
    wg: WitnessGrid | None
    s: FloatArray
    grid: FloatArray


def _coarse(problem: PathProblem, gc: GC, ds: float, dpsi: float) -> _Coarse:
    lat = lattice(ds, dpsi, problem.max_dpsi_ds)
    eligible = np.ones((lat.s.size, lat.grid.size), dtype=bool)
    prog, wg = lazy_programme(problem, gc, lat, eligible, reach=COARSE_REACH)
    return _Coarse(prog, wg, lat.s, lat.grid)


def estimate_bottleneck(
    problem: PathProblem, gc: GC, *, ds: float = COARSE_DS, dpsi: float = COARSE_DPSI
) -> float:
    """A cheap estimate of a configuration's optimum: the same programme on a coarse grid.

    No feasibility map and no certified sets: the margin is evaluated at the grid states only
    (lazily, `COARSE_REACH`; the same value as all of them), so a narrow gap between grid
    states can be missed and the estimate is neither a lower nor an upper bound of
    `bottleneck_dp`'s value; it only ranks configurations (`planner.planning.strategies.margin.
    plan`).

    Args:
        problem: the path (`problem.map_robot`: the hard limits; the collision model or None,
            the objective, the dΨ/ds bound, the start Ψ and the joint margin).
        gc: the configuration.
        ds: grid step in s; dpsi: Ψ cell width [rad].

    Returns:
        The best worst-margin over coarse grid paths (-inf if none).
    """
    prog = _coarse(problem, gc, ds, dpsi).prog
    prog.run()
    return float(prog.value)


class CoarseRanking:
    """Configurations in decreasing order of `estimate_bottleneck`, computed best first.

    A single configuration needs no ranking: its estimate is +inf and nothing is evaluated.

    Args:
        problem: as in `estimate_bottleneck`.
        gcs: the configurations, in the order that breaks ties between equal estimates.
    """

    def __init__(self, problem: PathProblem, gcs: Iterable[GC]) -> None:
        self.gcs = list(gcs)
        self._progs: dict[GC, LazyProgramme] = {}
        self._coarse: dict[GC, _Coarse] = {}
        if len(self.gcs) > 1:
            for g in self.gcs:
                self._coarse[g] = _coarse(problem, g, COARSE_DS, COARSE_DPSI)
                self._progs[g] = self._coarse[g].prog

    @property
    def n_evaluated(self) -> int:
        """Coarse states whose clearance was asked so far."""
        return sum(p.n_evaluated for p in self._progs.values())

    def upper(self, g: GC) -> float:
        """An upper bound of g's estimate (the estimate itself once `known(g)`)."""
        return float(self._progs[g].value) if self._progs else math.inf

    def known(self, g: GC) -> bool:
        """Whether g's estimate is exact yet."""
        return not self._progs or self._progs[g].complete

    def exact(self, g: GC) -> float:
        """g's estimate (its programme completed if need be)."""
        if not self._progs:
            return math.inf
        p = self._progs[g]
        p.run()
        return float(p.value)

    def witnesses(self, g: GC) -> WitnessSet | None:
        """The witnesses g's coarse programme has found so far (None if none)."""
        c = self._coarse.get(g)
        if c is None or c.wg is None:
            return None
        return c.wg.witnesses(c.s, c.grid)

    def next(self, taken: set[GC], floor: float | None = None) -> GC | None:
        """The configuration with the highest estimate among those not `taken`, ignoring
        those whose estimate is <= floor (None: none ignored), or None if none is left.

        Ties go to the earlier configuration in `gcs` (as a stable sort of the estimates).
        """
        while True:
            best: GC | None = None
            for g in self.gcs:
                if g in taken or (floor is not None and self.upper(g) <= floor):
                    continue
                if best is None or self.upper(g) > self.upper(best):
                    best = g
            if best is None or self.known(best):
                return best
            self._progs[best].step()
