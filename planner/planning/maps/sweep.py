"""The dΨ/ds-bounded sweep of arm-angle sets slice to slice: from scratch, or after one slice.

The recurrence R_{k+1} = grow(R_k, max_dpsi_ds * Δs_k + tol) ∩ F(s_{k+1}) (forward; backward
alike) of planner.planning.maps.connectivity, and the helpers its refinement loop uses: where a
swept band dies, where one step's growth may have jumped a gap, and the re-sweep after one
slice was added (only from that slice, and only until the sets meet the old ones again).
"""

from __future__ import annotations

import math

import numpy as np

from planner.core.intervals import IntervalSet
from planner.core.types import FloatArray

__all__ = ["JUMP_TOL", "PSI_TOL", "first_alive", "first_jump", "last_alive", "resweep", "sweep"]

#: Slack [rad] added to every growth step: twice the certified scan's boundary tolerance.
PSI_TOL = 2e-4
#: Gap [rad] the sweep may jump without refining (see `first_jump`).
JUMP_TOL = 0.05


def sweep(
    feasible: tuple[IntervalSet, ...] | list[IntervalSet],
    s: FloatArray,
    max_dpsi_ds: float,
    initial: IntervalSet,
    *,
    backward: bool = False,
    tol: float = PSI_TOL,
) -> list[IntervalSet]:
    """Propagate a set of arm angles slice to slice (the recurrence of the module docstring).

    Args:
        feasible: F(s_k) per slice.
        s: (M,) increasing slice parameters.
        max_dpsi_ds: bound on |dΨ/ds| [rad per unit s].
        initial: the set at the first slice of the sweep (already intersected with F there).
        backward: sweep from the last slice to the first.
        tol: extra growth per step [rad].

    Returns:
        The reachable set per slice (in grid order); empty from where the band dies.
    """
    m = len(feasible)
    order = range(m - 1, -1, -1) if backward else range(m)
    out = [IntervalSet.empty()] * m
    cur = initial
    prev: int | None = None
    for k in order:
        if prev is not None:
            if cur.is_empty:
                break
            grown = cur.grow(max_dpsi_ds * abs(float(s[k] - s[prev])) + tol)
            cur = grown & feasible[k]
        out[k] = cur
        prev = k
    return out


def last_alive(sets: list[IntervalSet]) -> int:
    """Index of the last non-empty set (-1 if none)."""
    alive = [k for k, x in enumerate(sets) if not x.is_empty]
    return alive[-1] if alive else -1


def first_jump(
    sets: list[IntervalSet],
    s: FloatArray,
    max_dpsi_ds: float,
    backward: bool,
    clean: float | None = None,
) -> int:
    """First step k -> k+1 (in sweep order) where the swept set gains an arc more than JUMP_TOL
    away from the previous set while the step's growth exceeds JUMP_TOL: the growth may have
    jumped a gap, so refine there (gaps narrower than JUMP_TOL may still be jumped). Returns
    the lower index of the step, or -1.

    Args:
        clean: the steps already found jump-free and unchanged since: those with both ends at
            s <= clean (forward) or s >= clean (backward) are skipped.
    """
    m = len(sets)
    if backward:
        top = m - 1
        if clean is not None and math.isfinite(clean):
            top = min(m - 1, int(np.searchsorted(s, clean, side="left")))
        steps: range = range(top, 0, -1)
    else:
        first = 0
        if clean is not None and math.isfinite(clean):
            first = max(0, int(np.searchsorted(s, clean, side="right")) - 1)
        steps = range(first, m - 1)
    for k in steps:
        k2 = k - 1 if backward else k + 1
        a, b = sets[k], sets[k2]
        if a.is_empty or b.is_empty or max_dpsi_ds * abs(float(s[k2] - s[k])) <= JUMP_TOL:
            continue
        for lo, hi in b.arcs():
            if (IntervalSet([(lo, hi)]) & a).is_empty and min(
                a.distance(lo), a.distance(hi)
            ) > JUMP_TOL:
                return min(k, k2)
    return -1


def resweep(
    feasible: tuple[IntervalSet, ...],
    s: FloatArray,
    max_dpsi_ds: float,
    tol: float,
    old: list[IntervalSet],
    p: int,
    *,
    backward: bool,
) -> list[IntervalSet]:
    """`sweep` after slice p was inserted, from the sweep without it (`old`): the sets on the
    side before p are unchanged, and past p the recurrence is redone only until it meets the
    old set again (from there on it is the same)."""
    m = len(feasible)
    if backward:
        new = [IntervalSet.empty()] * m
        new[p + 1 :] = old[p:]
        cur = new[p + 1]
        for k in range(p, -1, -1):
            if cur.is_empty:
                break
            cur = cur.grow(max_dpsi_ds * float(s[k + 1] - s[k]) + tol) & feasible[k]
            new[k] = cur
            if k < p and cur == old[k]:
                new[:k] = old[:k]
                break
        return new
    new = [IntervalSet.empty()] * m
    new[:p] = old[:p]
    cur = new[p - 1]
    for k in range(p, m):
        if cur.is_empty:
            break
        cur = cur.grow(max_dpsi_ds * float(s[k] - s[k - 1]) + tol) & feasible[k]
        new[k] = cur
        if k > p and cur == old[k - 1]:
            new[k + 1 :] = old[k:]
            break
    return new


def first_alive(sets: list[IntervalSet]) -> int:
    """Index of the first non-empty set (len(sets) if none)."""
    alive = [k for k, x in enumerate(sets) if not x.is_empty]
    return alive[0] if alive else len(sets)
