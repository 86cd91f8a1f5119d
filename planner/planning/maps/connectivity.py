"""Connected components of a feasibility map under s increasing and |dΨ/ds| bounded: an exact sweep.

The feasible region of one configuration is {(s, Ψ): Ψ in F(s)}. A motion along the path moves
s forward and Ψ by at most ``max_dpsi_ds * Δs``. Sweeping the map's grid forward, the set of arm
angles reachable from the start is

    R_0 = F(0) (or the start angle),  R_{k+1} = grow(R_k, max_dpsi_ds * Δs_k + tol) ∩ F(s_{k+1}),

and backward from the goal B_M = F(1), B_k = grow(B_{k+1}, ...) ∩ F(s_k). Every continuous
motion that respects the bound lies, at every grid slice, inside R_k ∩ B_k (the growth covers
what any such motion can do between slices, and `tol` the certified sets' boundary tolerance),
so an empty R_k proves that no motion joins s = 0 to s = 1: the refusal is sound. Where a band
closes (R or B dies between two slices) the grid is refined by bisection down to `s_tol`, so
the point of closure is located to that resolution and the over-approximation between slices is
tight there; where the growth of one step may have jumped a gap wider than JUMP_TOL (a new arc
away from the previous set), the step is bisected until its growth is below JUMP_TOL. The
corridor R_k ∩ B_k, interpolated between slices by the same growth, contains every joining
motion: the search runs inside it.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner.core.angles import wrap_angle
from planner.core.intervals import IntervalSet
from planner.core.types import FloatArray
from planner.planning.maps.blocking import blocker_phrase, explain_blocked
from planner.planning.maps.corridor_arrays import CorridorArrays
from planner.planning.maps.feasibility import FeasibilityMap
from planner.planning.maps.sweep import (
    JUMP_TOL,
    PSI_TOL,
    first_alive,
    first_jump,
    last_alive,
    resweep,
    sweep,
)
from planner.robot.ik import GC
from planner.sets.feasible import Blocker, BlockerKind

log = logging.getLogger(__name__)

__all__ = [
    "JUMP_TOL",
    "Connectivity",
    "PSI_TOL",
    "S_TOL",
    "analyse_connectivity",
    "sweep",
]

#: Resolution in s [unit s] to which the closing point of a band is located.
S_TOL = 1e-3
_MAX_REFINE = 200  # extra slices one analysis may add
_EXPLAIN_SAMPLES = 33  # arm angles sampled to find what closes a band


def _fmt_set(x: IntervalSet) -> str:
    """Arcs as ``0.65 to 0.68`` (one value when they round alike), comma separated."""
    parts = []
    for lo, hi in x.arcs():
        a, b = f"{lo:.2f}", f"{hi:.2f}"
        parts.append(a if a == b else f"{a} to {b}")
    return ", ".join(parts)


@dataclass(frozen=True, eq=False)
class Connectivity:
    """Whether the feasible region of one configuration joins s = 0 to s = 1, and if not why.

    Attributes:
        gc: the configuration.
        max_dpsi_ds: the bound on |dΨ/ds| used [rad per unit s].
        s: (M,) slice parameters (the map's grid plus the refinements).
        forward: per slice, the arm angles reachable from the start set [rad].
        backward: per slice, the arm angles from which s = 1 can be reached [rad].
        joined: whether some motion may join s = 0 to s = 1 (forward non-empty at s = 1).
        furthest_s: the largest slice s with a non-empty forward set (1.0 when joined; -inf
            when even the start set is empty).
        closed_s: the first slice s where the forward set is empty (nan when joined).
        blocker: what empties the forward band at `closed_s` (None when joined).
        blocking_psi: an arm angle [rad] at `closed_s` showing the blocking pose (from the last
            reachable set), or None.
        band_s: the smallest slice s from which s = 1 can still be reached (nan when joined or
            when nothing reaches s = 1).
        band_psi: the arm angles at `band_s` from which s = 1 can be reached.
    """

    gc: GC
    max_dpsi_ds: float
    s: FloatArray
    forward: tuple[IntervalSet, ...]
    backward: tuple[IntervalSet, ...]
    joined: bool
    furthest_s: float
    closed_s: float
    blocker: Blocker | None
    blocking_psi: float | None
    band_s: float
    band_psi: IntervalSet

    # ----------------------------------------------------------------- corridor
    @cached_property
    def corridor(self) -> tuple[IntervalSet, ...]:
        """Per slice, forward ∩ backward: the arm angles on some joining motion (computed
        once)."""
        return tuple(f & b for f, b in zip(self.forward, self.backward, strict=True))

    @cached_property
    def _arrays(self) -> CorridorArrays:
        return CorridorArrays.build(self.s, self.corridor, self.max_dpsi_ds)

    def start_set(self) -> list[tuple[float, float]]:
        """Corridor pieces at s = 0."""
        return self.corridor[0].intervals

    def goal_set(self) -> list[tuple[float, float]]:
        """Corridor pieces at s = 1."""
        return self.corridor[-1].intervals

    def in_corridor(self, s: ArrayLike, psi: ArrayLike, tol: float = PSI_TOL) -> NDArray[np.bool_]:
        """Whether states (s_i, Ψ_i) lie in the corridor, interpolated between slices.

        Between slices k and k+1 a joining motion stays within the dΨ/ds cones of the corridor
        sets at both ends, so a state is inside when it is within ``max_dpsi_ds * (s - s_k) +
        tol`` of corridor_k and within ``max_dpsi_ds * (s_{k+1} - s) + tol`` of corridor_{k+1}
        (one compiled pass, planner.planning.maps.corridor_arrays).
        """
        s = np.atleast_1d(np.asarray(s, dtype=float))
        psi = np.atleast_1d(np.asarray(psi, dtype=float))
        if not self.joined:
            return np.zeros(s.size, dtype=bool)
        return self._arrays.contains(s, psi, tol)

    def path(self) -> tuple[FloatArray, FloatArray] | None:
        """A polyline (s, Ψ unwrapped) through the corridor slices, or None.

        Read back from s = 1: at each slice the point of the corridor within the dΨ/ds reach of
        the next point, taken in the middle of its arc (`IntervalSet.central_point`), so the
        polyline keeps away from the boundaries where it can. Its segments between slices are
        not checked here (the caller checks it exactly).
        """
        if not self.joined:
            return None
        cor = self.corridor
        s = self.s
        psi = np.zeros(s.size)
        psi[-1] = cor[-1].arc_midpoint()
        for k in range(s.size - 2, -1, -1):
            reach = self.max_dpsi_ds * float(s[k + 1] - s[k])
            here = IntervalSet([(psi[k + 1] - reach, psi[k + 1] + reach)]) & cor[k]
            if here.is_empty:
                return None
            psi[k] = here.central_point(float(psi[k + 1]))
        steps = wrap_angle(np.diff(psi))
        return s.copy(), psi[0] + np.concatenate([[0.0], np.cumsum(steps)])

    # ----------------------------------------------------------------- explanation
    def reason(self, tool: ArrayLike | None = None) -> str:
        """One line: where the band closes, what closes it, where the next band opens.

        Args:
            tool: the tool position [m] at `closed_s`, named in the line when given.
        """
        if self.joined:
            return "the feasible arm angles join s = 0 to s = 1"
        what = blocker_phrase(self.blocker)
        at = ""
        if tool is not None:
            x, y, z = (float(v) for v in np.asarray(tool, dtype=float)[:3])
            at = f" (tool at x={x:.3f} y={y:.3f} z={z:.3f} m)"
        if not math.isfinite(self.furthest_s):
            head = f"no arm angle is feasible at s = 0{at}, closed by {what}"
        else:
            head = (
                f"at s = {self.closed_s:.3f}{at} the arm angles reachable from the start run "
                f"out, closed by {what}"
            )
        if self.band_psi.is_empty:
            return f"{head}; no arm angles continue to s = 1"
        return (
            f"{head}; the arm angles that continue start at s = {self.band_s:.3f} at Ψ "
            f"{_fmt_set(self.band_psi)}: no continuous motion joins them"
        )

    def to_json(self) -> dict[str, Any]:
        """The per-configuration entry of summary.json."""
        out: dict[str, Any] = {
            "joined": self.joined,
            "furthest_s": round(self.furthest_s, 6) if math.isfinite(self.furthest_s) else None,
        }
        if not self.joined:
            out["closed_s"] = round(self.closed_s, 6)
            out["blocker"] = str(self.blocker) if self.blocker is not None else None
            out["blocking_psi"] = (
                None if self.blocking_psi is None else round(float(self.blocking_psi), 6)
            )
            out["band_s"] = round(self.band_s, 6) if math.isfinite(self.band_s) else None
            out["band_psi"] = self.band_psi.to_list()
            out["reason"] = self.reason()
        return out


def _where_blocked(
    fmap: FeasibilityMap, fwd: list[IntervalSet], k: int, start_psi: float | None
) -> tuple[float, float, Blocker | None, float | None]:
    """(furthest s, closed s, blocker, blocking Ψ) of the forward sweep `fwd` whose last alive
    slice is k (`Connectivity`'s fields; 1, nan, None, None when it reaches s = 1)."""
    s = fmap.s
    blocker: Blocker | None = None
    blocking_psi: float | None = None
    if not fwd[-1].is_empty:
        furthest, closed = 1.0, math.nan
    elif k < 0:
        furthest, closed = -math.inf, 0.0
        blocker = fmap.blockers[0]
        if blocker is None:  # F(0) non-empty: the start angle is not in it
            blocker, blocking_psi = explain_blocked(fmap, 0.0, np.array([float(start_psi or 0.0)]))
    else:
        furthest, closed = float(s[k]), float(s[k + 1])
        if fmap.feasible[k + 1].is_empty and fmap.blockers[k + 1] is not None:
            blocker = fmap.blockers[k + 1]
        samples = fwd[k].sample(_EXPLAIN_SAMPLES) if fwd[k].measure() > 0 else None
        if samples is None:
            samples = np.array([fwd[k].intervals[0][0]])
        found, blocking_psi = explain_blocked(fmap, closed, np.sort(samples))
        if blocker is None or found.kind is not BlockerKind.COLLISION:
            blocker = found
    return furthest, closed, blocker, blocking_psi


def analyse_connectivity(
    fmap: FeasibilityMap,
    max_dpsi_ds: float,
    *,
    start_psi: float | None = None,
    s_tol: float = S_TOL,
    tol: float = PSI_TOL,
) -> tuple[Connectivity, FeasibilityMap]:
    """Sweep the map forward and backward, refining where a band closes (module docstring).

    Args:
        fmap: the configuration's feasibility map.
        max_dpsi_ds: bound on |dΨ/ds| [rad per unit s].
        start_psi: the start arm angle [rad] (None: any of F(0)).
        s_tol: locate where a band closes to this resolution in s.
        tol: extra growth per step [rad] (the sets' boundary tolerance, twice).

    Returns:
        (the analysis, the map with the refinement slices added).
    """
    added = 0
    fwd: list[IntervalSet] = []
    bwd: list[IntervalSet] | None = None
    ins: int | None = None  # index of the slice added last (None: sweep from scratch)
    clean_f, clean_b = -math.inf, math.inf  # jump-free parts of the sweeps (s <= / s >= this)

    def refine(at: float) -> None:
        nonlocal fmap, added, ins, clean_f, clean_b
        new = fmap.with_slices([at])
        added += 1
        if new is fmap:  # pragma: no cover - a gap below float resolution
            ins = None
            return
        fmap = new
        ins = int(np.searchsorted(fmap.s, at))
        clean_f = min(clean_f, float(fmap.s[ins - 1]))
        clean_b = max(clean_b, float(fmap.s[ins + 1]))

    while True:
        s = fmap.s
        if ins is None or not fwd:
            f0 = fmap.feasible[0]
            init = (
                f0 if start_psi is None else f0 & IntervalSet([(start_psi - tol, start_psi + tol)])
            )
            fwd = sweep(fmap.feasible, s, max_dpsi_ds, init, tol=tol)
            bwd = None
        else:
            fwd = resweep(fmap.feasible, s, max_dpsi_ds, tol, fwd, ins, backward=False)
            if bwd is not None:
                bwd = resweep(fmap.feasible, s, max_dpsi_ds, tol, bwd, ins, backward=True)
        ins = None
        k = last_alive(fwd)
        if 0 <= k < s.size - 1 and s[k + 1] - s[k] > s_tol and added < _MAX_REFINE:
            refine(0.5 * (s[k] + s[k + 1]))
            continue
        j = first_jump(fwd, s, max_dpsi_ds, backward=False, clean=clean_f)
        if j < 0:
            clean_f = float(s[-1])
        elif added < _MAX_REFINE:
            clean_f = float(s[j])
            refine(0.5 * (s[j] + s[j + 1]))
            continue
        if bwd is None:
            bwd = sweep(fmap.feasible, s, max_dpsi_ds, fmap.feasible[-1], backward=True, tol=tol)
        k0 = first_alive(bwd)
        if 0 < k0 < s.size and s[k0] - s[k0 - 1] > s_tol and added < _MAX_REFINE:
            refine(0.5 * (s[k0 - 1] + s[k0]))
            continue
        j = first_jump(bwd, s, max_dpsi_ds, backward=True, clean=clean_b)
        if j < 0:
            clean_b = float(s[0])
        elif added < _MAX_REFINE:
            clean_b = float(s[j + 1])
            refine(0.5 * (s[j] + s[j + 1]))
            continue
        break
    joined = not fwd[-1].is_empty
    furthest, closed, blocker, blocking_psi = _where_blocked(fmap, fwd, k, start_psi)
    if joined or k0 >= s.size:
        band_s, band_psi = math.nan, IntervalSet.empty()
    else:
        band_s, band_psi = float(s[k0]), bwd[k0]
    con = Connectivity(
        gc=fmap.gc,
        max_dpsi_ds=float(max_dpsi_ds),
        s=np.array(s, dtype=float),
        forward=tuple(fwd),
        backward=tuple(bwd),
        joined=joined,
        furthest_s=furthest,
        closed_s=closed,
        blocker=blocker,
        blocking_psi=blocking_psi,
        band_s=band_s,
        band_psi=band_psi,
    )
    log.info(
        "connectivity gc %s: %s (%d slices, %d added)",
        tuple(fmap.gc),
        con.reason(),
        s.size,
        added,
    )
    return con, fmap
