"""The bottleneck programme on a grid with lazily evaluated state values: exact, fewer queries.

The bottleneck programme (planner.planning.strategies.margin.bottleneck) needs the margin of every
grid state, and the margin's clearance term costs a collision query. But the programme's optimum
only depends on the states that can still lie on a better path. With a cheap upper bound U(x) >=
m(x) at every state (the joint term of the margin: m = min(joint term, clearance term)), the
optimum is found lazily (LazySP applied to the bottleneck objective):

    values = exact m where evaluated, U elsewhere
    repeat: solve the programme on `values`; if every state of its optimal path is evaluated,
            stop; else evaluate them (and their row neighbours where a state fell below the
            path's value), then solve again.

When it stops, the path's value is exact and no grid path does better even with every unknown state
at its upper bound, so it is the exact grid optimum (the same value as evaluating every state).
Each round evaluates at least one new state, so it terminates.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from planner.core.types import FloatArray
from planner.errors import InternalError

log = logging.getLogger(__name__)

__all__ = ["UNLIMITED", "Budget", "LazyProgramme", "LazyResult", "dp_solve", "lazy_bottleneck"]

IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

_MAX_ROUNDS = 10_000  # safety net only: each round evaluates at least one new state


@njit(cache=True)
def _forward(m: FloatArray, w: int, start: int) -> FloatArray:  # pragma: no cover
    """V (K, N) of the recurrence V_{k+1}(i) = min(m[k+1, i], max_{|j-i|<=w} V_k(j)) on the
    circle of cells; the window maximum by van Herk's blocks (O(N) per row, any w)."""
    k_n, n = m.shape
    ww = min(w, n // 2) if w > 0 else 0
    big = 2 * ww + 1
    ext_n = n + 2 * ww
    v = np.empty((k_n, n))
    for i in range(n):
        v[0, i] = m[0, i] if start < 0 or i == start else -np.inf
    ext = np.empty(ext_n)
    pre = np.empty(ext_n)
    suf = np.empty(ext_n)
    for k in range(1, k_n):
        for j in range(ext_n):
            ext[j] = v[k - 1, (j - ww) % n]
        for j in range(ext_n):
            if j % big == 0 or ext[j] > pre[j - 1]:
                pre[j] = ext[j]
            else:
                pre[j] = pre[j - 1]
        for j in range(ext_n - 1, -1, -1):
            if j == ext_n - 1 or (j + 1) % big == 0 or ext[j] > suf[j + 1]:
                suf[j] = ext[j]
            else:
                suf[j] = suf[j + 1]
        for i in range(n):  # the window of cell i is ext[i .. i + 2 ww]
            a = suf[i]
            b = pre[i + 2 * ww]
            best = a if a > b else b
            mk = m[k, i]
            v[k, i] = mk if mk < best else best
    return v


@njit(cache=True)
def _back(v: FloatArray, w: int, end: int) -> IntArray:  # pragma: no cover
    """The optimal path's cells read back from V: in each window the best cell, the nearest
    on ties (offsets tried as 0, +1, -1, +2, -2, ...)."""
    k_n, n = v.shape
    ww = min(w, n // 2) if w > 0 else 0
    cells = np.zeros(k_n, dtype=np.int64)
    cells[k_n - 1] = end
    for k in range(k_n - 1, 0, -1):
        i = cells[k]
        best = v[k - 1, i]
        arg = i
        for r in range(1, ww + 1):
            j = (i + r) % n
            if v[k - 1, j] > best:
                best = v[k - 1, j]
                arg = j
            j = (i - r) % n
            if v[k - 1, j] > best:
                best = v[k - 1, j]
                arg = j
        cells[k - 1] = arg
    return cells


def dp_solve(m: FloatArray, w: int, start: int = -1) -> tuple[float, IntArray]:
    """The grid optimum of values m (K, N) and its path (K,) of cells (empty if -inf).

    Ties in a window go to the nearest cell, as in
    `planner.planning.strategies.margin.bottleneck.window_max`.

    Args:
        m: (K, N) state values, -inf where infeasible.
        w: cells of Ψ one step of s may move (circular).
        start: the only allowed start cell, or -1 for any.
    """
    v = _forward(np.ascontiguousarray(m, dtype=np.float64), int(w), int(start))
    end = int(np.argmax(v[-1]))
    value = float(v[-1, end])
    if value == -math.inf:
        return -math.inf, np.zeros(0, dtype=np.int64)
    return value, _back(v, int(w), end)


@dataclass(frozen=True)
class Budget:
    """When a lazy programme stops before it is complete (incomplete, with an upper bound).

    Attributes:
        max_evaluations: stop once more states than this would have been evaluated in all;
            None: no limit.
        probe, min_feasible: stop once `probe` (> 0) states were evaluated if fewer than the
            fraction `min_feasible` of them had a finite value (a region mostly in collision,
            which a map rules out more cheaply); probe 0: never.
    """

    max_evaluations: int | None = None
    probe: int = 0
    min_feasible: float = 0.0


#: No budget: run to completion.
UNLIMITED = Budget()


@dataclass(frozen=True, eq=False)
class LazyResult:
    """Outcome of `lazy_bottleneck`.

    Attributes:
        value: the exact grid optimum (-inf if no grid path has a finite value).
        cells: (K,) the optimal path's cell per row (empty if none).
        values: (K, N) exact values where evaluated (or known from the bound: -inf), nan where
            never evaluated.
        n_evaluated: states whose exact value was asked for.
        rounds: programme solves.
        complete: False when the evaluation budget ran out first: then `value` is an upper
            bound of the optimum (the last solve's, with unknown states at their bound) and
            `cells` is empty.
        bounds: (K, N) the final upper bounds (exact where `values` is not nan), or None.
    """

    value: float
    cells: IntArray
    values: FloatArray
    n_evaluated: int
    rounds: int
    complete: bool = True
    bounds: FloatArray | None = None


class LazyProgramme:
    """The lazy programme of one grid, one round at a time (module docstring).

    After construction and after each `step`, `value` is the optimum of the programme with
    every unknown state at its upper bound: an upper bound of the exact optimum, equal to it
    once `complete`. Several programmes (one per configuration) can so be advanced best
    first: the one with the highest bound, until the highest is complete.

    Args:
        upper: (K, N) upper bounds of the state values (-inf: known infeasible; where `known`
            is set, the exact value itself).
        exact: exact values of the states (rows (M,), cells (M,)); must not exceed `upper`.
        w: cells one row step may move.
        start: the only allowed start cell in row 0, or -1.
        known: (K, N) states whose `upper` is already exact (default: those at -inf).
        tighten: called after each evaluation as tighten(rows, cells, vals, done): may lower
            the bounds `vals` (K, N) of states not `done` (never below their exact values)
            and mark states done whose exact value it knows (-inf), in place; e.g. the
            witness bounds of planner.planning.strategies.margin.witness.
    """

    def __init__(
        self,
        upper: FloatArray,
        exact: Callable[[IntArray, IntArray], FloatArray],
        w: int,
        *,
        start: int = -1,
        known: BoolArray | None = None,
        tighten: Callable[[IntArray, IntArray, FloatArray, BoolArray], None] | None = None,
    ) -> None:
        self.vals = np.array(upper, dtype=np.float64)
        self.done = np.isneginf(self.vals)
        if known is not None:
            self.done |= np.asarray(known, dtype=bool)
        self.exact, self.w, self.start = exact, int(w), int(start)
        self.tighten = tighten
        self.n_evaluated = self.n_feasible = 0
        self.rounds = 0
        self._wide = -1  # the row where the last path was cut (a newly met low state)
        self._solve()

    def _solve(self) -> None:
        self.rounds += 1
        self.value, self.cells = dp_solve(self.vals, self.w, self.start)
        rows = np.arange(self.vals.shape[0])
        self.complete = self.cells.size == 0 or bool(self.done[rows, self.cells].all())

    def pending(self) -> int:
        """States the next `step` would evaluate."""
        return int(self._pick().sum()) if not self.complete else 0

    def _pick(self) -> BoolArray:
        # the path's unknown states, and the unknown row neighbours (within w) of the state
        # that cut the previous round's path: obstacles are contiguous, so a wall found at
        # one state is evaluated along its row in one batch, not one path per state
        k_n, n = self.vals.shape
        rows = np.arange(k_n)
        pick = np.zeros((k_n, n), dtype=bool)
        pick[rows, self.cells] = True
        if self._wide >= 0:
            k = self._wide
            pick[k, (self.cells[k] + np.arange(-self.w, self.w + 1)) % n] = True
        return pick & ~self.done

    def step(self) -> None:
        """Evaluate the states the current path needs and solve again.

        Raises:
            InternalError: `exact` returned values above the bound (the bound is wrong).
        """
        if self.complete:
            return
        pick = self._pick()
        self._ask(*np.nonzero(pick))
        rows = np.arange(self.vals.shape[0])
        on_path = self.vals[rows, self.cells]
        low = int(np.argmin(on_path))
        cut = bool(pick[low, self.cells[low]]) and on_path[low] < self.value
        self._wide = low if cut else -1
        self._solve()

    def _ask(self, r: IntArray, c: IntArray) -> None:
        got = np.asarray(self.exact(r, c), dtype=np.float64)
        if np.any(got > self.vals[r, c] + 1e-12):
            raise InternalError("lazy_bottleneck: an exact value exceeds its upper bound")
        self.vals[r, c] = got
        self.done[r, c] = True
        self.n_evaluated += r.size
        self.n_feasible += int(np.count_nonzero(got > -math.inf))
        if self.tighten is not None:
            self.tighten(r, c, self.vals, self.done)

    def give_up(self, probe: int, min_feasible: float) -> bool:
        """Whether `probe` (> 0) states were evaluated and fewer than the fraction
        `min_feasible` of them were feasible."""
        n = self.n_evaluated
        return probe > 0 and n >= probe and self.n_feasible < min_feasible * n

    def run(self, *, floor: float | None = None, budget: Budget = UNLIMITED) -> bool:
        """Step until complete, or until the bound drops to ``floor`` (it cannot beat it), or
        until the budget stops it; whether the budget stopped it.

        Args:
            floor: stop once `value` <= floor; None: no floor.
            budget: when to stop before completion (`Budget`).

        Raises:
            InternalError: `exact` returned values above the bound (the bound is wrong).
        """
        limit = budget.max_evaluations
        while not self.complete and (floor is None or self.value > floor):
            if self.rounds > _MAX_ROUNDS:  # pragma: no cover - each round evaluates a new state
                raise InternalError("lazy_bottleneck: no convergence")
            if limit is not None and self.n_evaluated + self.pending() > limit:
                return True
            if self.give_up(budget.probe, budget.min_feasible):
                return True
            self.step()
        return False

    def result(self) -> LazyResult:
        """The outcome so far (incomplete: the bound, no path)."""
        values = _report(self.vals, self.done)
        bounds = self.vals.copy()
        if not self.complete:
            empty = np.zeros(0, dtype=np.int64)
            return LazyResult(self.value, empty, values, self.n_evaluated, self.rounds, False,
                              bounds)  # fmt: skip
        return LazyResult(self.value, self.cells, values, self.n_evaluated, self.rounds, True,
                          bounds)  # fmt: skip


def lazy_bottleneck(
    upper: FloatArray,
    exact: Callable[[IntArray, IntArray], FloatArray],
    w: int,
    *,
    start: int = -1,
    known: BoolArray | None = None,
    budget: Budget = UNLIMITED,
    tighten: Callable[[IntArray, IntArray, FloatArray, BoolArray], None] | None = None,
) -> LazyResult:
    """The exact grid optimum with as few exact evaluations as the bound allows (module doc).

    Args:
        upper, exact, w, start, known, tighten: as in `LazyProgramme`.
        budget: stop (incomplete, with an upper bound) when it runs out (`Budget`).

    Raises:
        InternalError: `exact` returned values above the bound (the bound is wrong).
    """
    prog = LazyProgramme(upper, exact, w, start=start, known=known, tighten=tighten)
    prog.run(budget=budget)
    log.debug("lazy bottleneck: %d rounds, %d states evaluated", prog.rounds, prog.n_evaluated)
    return prog.result()


def _report(vals: FloatArray, done: BoolArray) -> FloatArray:
    out = np.where(done, vals, np.nan)
    return np.asarray(out, dtype=np.float64)
