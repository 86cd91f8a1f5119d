"""The compiled corridor membership against the IntervalSet formulation, state by state."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.core.intervals import IntervalSet, arc
from planner.planning.maps.corridor_arrays import CorridorArrays


def reference(grid, sets, slope, s, psi, tol):
    """in_corridor as the IntervalSet loop it replaces (one slice pair at a time)."""
    out = np.zeros(s.size, dtype=bool)
    k = np.clip(np.searchsorted(grid, s, side="right") - 1, 0, grid.size - 2)
    for kk in np.unique(k):
        idx = np.flatnonzero(k == kk)
        a, b = sets[kk], sets[kk + 1]
        if a.is_empty or b.is_empty:
            continue
        da = a.distance(psi[idx])
        db = b.distance(psi[idx])
        ra = slope * np.maximum(s[idx] - grid[kk], 0.0) + tol
        rb = slope * np.maximum(grid[kk + 1] - s[idx], 0.0) + tol
        out[idx] = (da <= ra) & (db <= rb)
    return out


@st.composite
def corridors(draw):
    m = draw(st.integers(2, 12))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    grid = np.unique(np.concatenate([[0.0, 1.0], rng.random(m - 2)]))
    sets = []
    for _ in grid:
        kind = rng.integers(0, 6)
        if kind == 0:
            sets.append(IntervalSet.empty())
        elif kind == 1:
            sets.append(IntervalSet.full())
        else:
            c = rng.uniform(-4, 4, size=kind)  # arcs that may cross the seam
            w = rng.uniform(0, 1.5, size=kind)
            sets.append(
                IntervalSet.union_all([arc(a - d, a + d) for a, d in zip(c, w, strict=True)])
            )
    return grid, sets, float(rng.uniform(0.5, 30)), seed


@settings(max_examples=150, deadline=None)
@given(corridors(), st.sampled_from([0.0, 2e-4, 0.05]))
def test_compiled_membership_equals_interval_sets(case, tol):
    grid, sets, slope, seed = case
    rng = np.random.default_rng(seed + 7)
    n = 400
    s = np.concatenate([rng.uniform(-0.05, 1.05, n), grid])  # slices and beyond the ends
    psi = np.concatenate([rng.uniform(-9, 9, n), rng.uniform(-4, 4, grid.size)])
    psi[:5] = np.nan
    arrays = CorridorArrays.build(grid, sets, slope)
    got = arrays.contains(s, psi, tol)
    assert np.array_equal(got, reference(grid, sets, slope, s, psi, tol))
