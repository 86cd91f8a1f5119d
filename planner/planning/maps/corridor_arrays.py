"""A connectivity corridor as flat arrays: membership of many (s, Ψ) states in one compiled pass.

`Connectivity.in_corridor` asks, for every state, whether Ψ lies within the dΨ/ds cones of the
corridor sets at the two slices around s. With the sets' pieces in one array (CSR offsets per
slice) the test is one loop over the states instead of one IntervalSet call per slice; the
circular distance is that of `IntervalSet.distance` (0 inside, the shorter way to the nearest
piece end otherwise), so the answers are the same.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from planner.core.angles import wrap_angle
from planner.core.intervals import IntervalSet
from planner.core.types import FloatArray

__all__ = ["CorridorArrays"]

TWO_PI = 2.0 * np.pi


@njit(cache=True)
def _distance(
    x: float, lo: FloatArray, hi: FloatArray, a: int, b: int
) -> float:  # pragma: no cover
    """Circular distance from x (wrapped) to pieces a..b-1: 0 inside, inf with no piece."""
    if x != x:
        return np.nan
    best = np.inf
    for p in range(a, b):
        if lo[p] <= x <= hi[p]:
            return 0.0
        d = lo[p] - x
        if d < 0.0:
            d += TWO_PI
        if d < best:
            best = d
        d = x - hi[p]
        if d < 0.0:
            d += TWO_PI
        if d < best:
            best = d
    return best


@njit(cache=True)
def _inside(
    s: FloatArray,
    x: FloatArray,
    grid: FloatArray,
    lo: FloatArray,
    hi: FloatArray,
    off: NDArray[np.int64],
    slope: float,
    tol: float,
) -> NDArray[np.bool_]:  # pragma: no cover
    m = grid.size
    out = np.zeros(s.size, dtype=np.bool_)
    for i in range(s.size):
        k = np.searchsorted(grid, s[i], side="right") - 1
        k = min(max(k, 0), m - 2)
        if off[k] == off[k + 1] or off[k + 1] == off[k + 2]:
            continue  # an empty set at either end
        da = _distance(x[i], lo, hi, off[k], off[k + 1])
        db = _distance(x[i], lo, hi, off[k + 1], off[k + 2])
        ra = slope * max(s[i] - grid[k], 0.0) + tol
        rb = slope * max(grid[k + 1] - s[i], 0.0) + tol
        out[i] = (da <= ra) and (db <= rb)
    return out


@dataclass(frozen=True, eq=False)
class CorridorArrays:
    """The corridor sets of a connectivity analysis as arrays.

    Attributes:
        s: (M,) slice parameters, increasing (M >= 2).
        lo, hi: (P,) all pieces [rad], slice by slice.
        off: (M + 1,) slice k's pieces are lo[off[k]:off[k + 1]].
        slope: the |dΨ/ds| bound [rad per unit s].
    """

    s: FloatArray
    lo: FloatArray
    hi: FloatArray
    off: NDArray[np.int64]
    slope: float

    @classmethod
    def build(cls, s: FloatArray, sets: Sequence[IntervalSet], slope: float) -> CorridorArrays:
        """From the slices and their corridor sets."""
        pieces = [x.intervals for x in sets]
        counts = np.array([len(p) for p in pieces], dtype=np.int64)
        off = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        flat = np.array([v for p in pieces for v in p], dtype=np.float64).reshape(-1, 2)
        return cls(
            np.ascontiguousarray(s, dtype=np.float64),
            np.ascontiguousarray(flat[:, 0]),
            np.ascontiguousarray(flat[:, 1]),
            off,
            float(slope),
        )

    def contains(self, s: FloatArray, psi: FloatArray, tol: float) -> NDArray[np.bool_]:
        """Whether states (s_i, Ψ_i) lie within ``slope * (s - s_k) + tol`` of the set at s_k
        and ``slope * (s_{k+1} - s) + tol`` of the set at s_{k+1}, s_k <= s < s_{k+1}
        (`planner.planning.maps.connectivity.Connectivity.in_corridor`)."""
        s = np.ascontiguousarray(s, dtype=np.float64).reshape(-1)
        x = np.ascontiguousarray(wrap_angle(np.asarray(psi, dtype=np.float64)).reshape(-1))
        return np.asarray(
            _inside(s, x, self.s, self.lo, self.hi, self.off, self.slope, float(tol)), dtype=bool
        )
