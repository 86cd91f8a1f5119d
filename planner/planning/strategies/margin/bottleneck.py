"""Exact bottleneck search over an (s, Ψ) grid: the path that maximises its worst margin.

On a uniform grid (s_k = k h, Ψ cells of width c) with s increasing and at most w =
floor(max_dpsi_ds h / c) cells of Ψ per step (so every grid path respects the bound), the best
worst-margin to each cell is

    V_0(i) = m(s_0, Ψ_i),   V_{k+1}(i) = min(m(s_{k+1}, Ψ_i), max_{|j - i| <= w} V_k(j)),

a dynamic programme solved exactly in O(K N w); the optimum is max_i V_K(i) and the path is read
back from the argmax of each window (the compiled kernel of
planner.planning.strategies.margin.lazy_dp). Margins are those of `objective.state_margins` at the
grid states (inside the connectivity corridor for `bottleneck_dp`), evaluated lazily: the joint
term bounds the margin from above, lowered around every evaluated state by its witness points
(planner.planning.strategies.margin.witness), and the clearance is asked only at the states the
programme needs to certify its optimum.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import NDArray

from planner.core.angles import wrap_angle
from planner.core.types import FloatArray
from planner.errors import InternalError
from planner.planning.maps.connectivity import Connectivity
from planner.planning.maps.feasibility import FeasibilityMap
from planner.planning.objectives.objective import joint_margins
from planner.planning.paths.spec import CartesianPath
from planner.planning.strategies.margin import witness
from planner.planning.strategies.margin.lazy_dp import (
    UNLIMITED,
    Budget,
    LazyProgramme,
    LazyResult,
)
from planner.planning.strategies.margin.witness import WitnessGrid, WitnessSet
from planner.robot.ik import GC
from planner.robot.model import Robot

if TYPE_CHECKING:
    from planner.planning.strategies.problem import PathProblem

log = logging.getLogger(__name__)

__all__ = [
    "Bottleneck",
    "GridProgramme",
    "Lattice",
    "bottleneck_dp",
    "grid_bottleneck",
    "grid_joints",
    "lattice",
    "lazy_programme",
    "start_cell",
    "window_max",
]


@dataclass(frozen=True, eq=False)
class Bottleneck:
    """The grid optimum of one configuration.

    Attributes:
        gc: the configuration.
        value: the best worst-margin over grid paths (-inf if no grid path exists).
        s: (K+1,) grid path parameters.
        psi: (K+1,) the optimal grid path's Ψ [rad], unwrapped (empty if none).
        n_states: grid states whose clearance was asked (the lazy programme's evaluations).
        grid_psi: (N,) Ψ cell centres [rad].
        values: (K+1, N) margin at the grid states: exact where evaluated, -inf outside the
            corridor or infeasible, nan where the programme did not need it.
        complete: False when the evaluation budget ran out: `value` is then an upper bound
            of the optimum and `psi` is empty.
        bounds: (K+1, N) upper bounds of the margins at the grid states (exact where `values`
            is not nan; the joint term lowered by witness bounds elsewhere), or None: a
            `prior_bounds` for another programme on the same grid.
    """

    gc: GC
    value: float
    s: FloatArray
    psi: FloatArray
    n_states: int
    grid_psi: FloatArray
    values: FloatArray
    complete: bool = True
    bounds: FloatArray | None = None


def window_max(v: FloatArray, w: int) -> tuple[FloatArray, NDArray[np.int64]]:
    """Circular sliding maximum over i-w..i+w and the index attaining it (nearest on ties)."""
    n = v.size
    if w <= 0:
        return v.copy(), np.arange(n)
    w = min(w, n // 2)
    shifts = np.array([0, *[x for r in range(1, w + 1) for x in (r, -r)]])
    stack = np.stack([np.roll(v, -r) for r in shifts])  # stack[t, i] = v[i + shifts[t]]
    t = np.argmax(stack, axis=0)
    best = stack[t, np.arange(n)]
    return best, (np.arange(n) + shifts[t]) % n


class Lattice(NamedTuple):
    """The (s, Ψ) grid of a programme.

    Attributes:
        s: (K+1,) path parameters, 0 to 1.
        grid: (N,) Ψ cell centres [rad].
        cell: the cell width [rad].
        w: cells of Ψ per s step the dΨ/ds bound allows.
    """

    s: FloatArray
    grid: FloatArray
    cell: float
    w: int


def lattice(ds: float, dpsi: float, max_dpsi_ds: float) -> Lattice:
    """The grid of steps ``ds`` in s and about ``dpsi`` [rad] in Ψ under the |dΨ/ds| bound
    ``max_dpsi_ds`` [rad per unit s]."""
    k_n = max(2, math.ceil(1.0 / ds - 1e-9))
    s = np.linspace(0.0, 1.0, k_n + 1)
    n = max(8, round(2 * math.pi / dpsi))
    cell = 2 * math.pi / n
    grid = np.asarray(-math.pi + (np.arange(n) + 0.5) * cell, dtype=np.float64)
    return Lattice(s, grid, cell, math.floor(max_dpsi_ds * (1.0 / k_n) / cell + 1e-9))


def start_cell(grid: FloatArray, start_psi: float | None) -> int:
    """Index of the Ψ cell nearest ``start_psi`` [rad] on the circle, or -1 for a free start."""
    if start_psi is None:
        return -1
    return int(np.argmin(np.abs(wrap_angle(grid - start_psi))))


def lazy_programme(
    problem: PathProblem,
    gc: GC,
    lat: Lattice,
    eligible: NDArray[np.bool_],
    *,
    prior: FloatArray | None = None,
    reach: tuple[int, int] | None = None,
    prior_bounds: FloatArray | None = None,
    seed: WitnessSet | None = None,
) -> tuple[LazyProgramme, WitnessGrid | None]:
    """The lazy programme over the eligible states of an (s, Ψ) grid
    (planner.planning.strategies.margin.lazy_dp).

    One batch IK of the eligible states (`problem.map_robot`: the hard limits), their joint
    term as the upper bound, lowered by the witness bounds of the states evaluated
    (planner.planning.strategies.margin.witness), the clearance asked only where the programme
    needs it.

    Args:
        problem: the path, the collision model (None: the joint term is the margin), the
            objective, the start Ψ and the joint margin.
        gc: the configuration.
        lat: the grid; eligible: (K+1, N) the states the programme may use.
        prior: (K+1, N) margins known already (nan where not), reused at eligible states.
        reach: rows and cells each witness reaches (default: `witness.FINE_REACH`).
        prior_bounds: (K+1, N) upper bounds known already (`Bottleneck.bounds`).
        seed: witnesses of another grid of this path and configuration, applied first.

    Returns:
        The programme and its witness grid (None without collision model).
    """
    p = problem
    robot, collision, objective = p.map_robot, p.collision, p.objective
    k_n, n = eligible.shape
    rows, cells = np.nonzero(eligible)
    q = grid_joints(robot, p.path, gc, lat.s, lat.grid, eligible)
    flat = rows * n + cells
    upper = np.full(k_n * n, -np.inf)
    upper[flat] = joint_margins(robot, q[flat], objective)
    upper = upper.reshape(k_n, n)
    start = start_cell(lat.grid, p.start_psi)
    if collision is None:  # the joint term is the margin: every value is known
        known_all = np.ones((k_n, n), dtype=bool)
        return LazyProgramme(upper, _never, lat.w, start=start, known=known_all), None
    known = None
    if prior_bounds is not None:
        upper = np.where(eligible, np.minimum(upper, prior_bounds), upper)
    if prior is not None:
        known = eligible & ~np.isnan(prior)
        upper[known] = prior[known]
    rr, rc = witness.FINE_REACH if reach is None else reach
    wg = WitnessGrid(robot, collision, objective, q, (k_n, n), reach_rows=rr, reach_cells=rc)
    if seed is not None:
        done = np.isneginf(upper) if known is None else known | np.isneginf(upper)
        wg.seed(seed, lat.s, lat.grid, upper, done)
        known = done
    prog = LazyProgramme(upper, wg.exact, lat.w, start=start, known=known, tighten=wg.tighten)
    return prog, wg


def grid_joints(
    robot: Robot,
    path: CartesianPath,
    gc: GC,
    s: FloatArray,
    grid: FloatArray,
    eligible: NDArray[np.bool_],
) -> FloatArray:
    """Joint angles (K * N, 7) of the grid states (s_k, Ψ_i), row-major; NaN where not
    eligible or unreachable (one batch IK, each row's pose prepared once)."""
    k_n, n = eligible.shape
    q = np.full((k_n, n, 7), np.nan)
    rows = np.flatnonzero(eligible.any(axis=1))
    if rows.size:
        poses = path.pose(s[rows])
        psi = np.broadcast_to(grid, (rows.size, n))
        q[rows] = robot.ik_batch(poses, psi, gc, on_unreachable="nan")
        q[~eligible] = np.nan
    return q.reshape(k_n * n, 7)


class GridProgramme:
    """The map-free lazy programme of one configuration, advanced a round at a time (so that
    several configurations can be advanced best first,
    `planner.planning.strategies.margin.candidate`);
    `seed`: witnesses found on another grid of the path and configuration (e.g. the coarse
    estimate's, `estimate.CoarseRanking.witnesses`), applied before the first round.

    Attributes:
        gc: the configuration.
        prog: the lazy programme (`prog.value`: an upper bound of the optimum, exact once
            `prog.complete`).
    """

    def __init__(
        self,
        problem: PathProblem,
        gc: GC,
        *,
        ds: float = 0.01,
        dpsi: float = math.radians(1.0),
        seed: WitnessSet | None = None,
    ) -> None:
        self.gc = gc
        lat = lattice(ds, dpsi, problem.max_dpsi_ds)
        self.s, self.grid, self.cell = lat.s, lat.grid, lat.cell
        eligible = np.ones((self.s.size, self.grid.size), dtype=bool)
        self.prog, _ = lazy_programme(problem, gc, lat, eligible, seed=seed)

    def bottleneck(self) -> Bottleneck:
        """The result so far (`Bottleneck.complete` False while the programme is not)."""
        res = self.prog.result()
        return _result(self.gc, res, self.s, self.grid, self.cell, res.values)


def _never(r: NDArray[np.int64], c: NDArray[np.int64]) -> FloatArray:  # pragma: no cover
    raise InternalError("lazy grid: a value was asked although every value is known")


def _result(
    gc: GC, res: LazyResult, s: FloatArray, grid: FloatArray, cell: float, values: FloatArray
) -> Bottleneck:
    n = grid.size
    if not res.complete:
        return Bottleneck(gc, res.value, s, np.zeros(0), res.n_evaluated, grid, values, False,
                          res.bounds)  # fmt: skip
    if not math.isfinite(res.value):
        return Bottleneck(gc, -math.inf, s, np.zeros(0), res.n_evaluated, grid, values, True,
                          res.bounds)  # fmt: skip
    cells = res.cells
    steps = (np.diff(cells) + n // 2) % n - n // 2  # shortest step in cells (|step| <= w)
    psi = grid[cells[0]] + cell * np.concatenate([[0], np.cumsum(steps)])
    log.info("bottleneck gc %s: value %.4f (%d states)", tuple(gc), res.value, res.n_evaluated)
    return Bottleneck(gc, res.value, s, psi, res.n_evaluated, grid, values, True, res.bounds)


def bottleneck_dp(
    problem: PathProblem,
    fmap: FeasibilityMap,
    con: Connectivity,
    *,
    ds: float = 0.01,
    dpsi: float = math.radians(1.0),
    prior: FloatArray | None = None,
    prior_bounds: FloatArray | None = None,
) -> Bottleneck:
    """The exact grid optimum of the margin objective inside the corridor (module docstring).

    The margins are evaluated lazily (planner.planning.strategies.margin.lazy_dp): the result is
    that of the programme over every corridor state, with the clearance asked only where it
    matters.

    Args:
        problem: the path: its objective (the margin scales), start Ψ (the start cell is the
            nearest one; None: free) and joint margin; the map's robot, collision model and
            path are the problem's.
        fmap: the configuration's map.
        con: its connectivity (only corridor states are evaluated; must be joined).
        ds: grid step in s.
        dpsi: Ψ cell width [rad].
        prior: (K+1, N) margins known already on this grid (nan where not), e.g. the
            `values` of an incomplete `grid_bottleneck`: not asked again.
        prior_bounds: (K+1, N) upper bounds of the margins known already on this grid (e.g.
            that programme's `bounds`), or None.
    """
    lat = lattice(ds, dpsi, con.max_dpsi_ds)
    s, grid, cell = lat.s, lat.grid, lat.cell
    n = grid.size
    if not con.joined:
        return Bottleneck(
            fmap.gc, -math.inf, s, np.zeros(0), 0, grid, np.full((s.size, n), -np.inf)
        )
    inside = con.in_corridor(np.repeat(s, n), np.tile(grid, s.size)).reshape(s.size, n)
    prog, _ = lazy_programme(problem, fmap.gc, lat, inside, prior=prior,
                             prior_bounds=prior_bounds)  # fmt: skip
    prog.run()
    res = prog.result()
    return _result(fmap.gc, res, s, grid, cell, res.values)


def grid_bottleneck(
    problem: PathProblem,
    gc: GC,
    *,
    ds: float = 0.01,
    dpsi: float = math.radians(1.0),
    budget: Budget = UNLIMITED,
) -> Bottleneck:
    """The exact grid optimum of the margin objective over the whole grid, with no map.

    The same programme as `bottleneck_dp` without the corridor: every grid state is eligible
    (so the value is at least the corridor's), the margins evaluated lazily. Its path is a
    candidate only: grid states are feasible, the motions between them are not checked here.

    Args:
        problem: the path: `problem.map_robot` (the hard limits), the collision model (or
            None), the objective, the dΨ/ds bound, the start Ψ (the nearest cell; None:
            free) and the joint margin.
        gc: the configuration.
        ds: grid step in s; dpsi: Ψ cell width [rad].
        budget: clearance queries allowed (`lazy_dp.Budget`); when it stops the programme the
            result is incomplete (`Bottleneck.complete` False, its value an upper bound).
    """
    lat = lattice(ds, dpsi, problem.max_dpsi_ds)
    eligible = np.ones((lat.s.size, lat.grid.size), dtype=bool)
    prog, _ = lazy_programme(problem, gc, lat, eligible)
    prog.run(budget=budget)
    res = prog.result()
    return _result(gc, res, lat.s, lat.grid, lat.cell, res.values)
