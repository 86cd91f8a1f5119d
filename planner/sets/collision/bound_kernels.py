"""Compiled bounding-volume lower bounds of the joint-vector clearance queries, sorted per row.

`sorted_bounds` is `checker.bounds` (robot geometries as balls about their origins, obstacle
pieces as world boxes) with the overlapping ones (value <= 0, no bound) at -inf, and each row's
pairs in increasing order of their bound (stable: ties keep the pairs' order), the order in
which `checker.minima` visits them.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from planner.core.types import FloatArray

IntArray = NDArray[np.int64]


@njit(cache=True)
def sorted_bounds(
    C: FloatArray,
    obs_cols: IntArray,
    obs_a: IntArray,
    lo: FloatArray,
    hi: FloatArray,
    obs_rad: FloatArray,
    self_cols: IntArray,
    self_a: IntArray,
    self_b: IntArray,
    self_rad: FloatArray,
    n_cols: int,
) -> tuple[IntArray, FloatArray]:  # pragma: no cover - compiled
    """(order (M, n_cols), sorted bounds (M, n_cols)) from geometry origins C (M, G, 3).

    Args:
        C: world origins of the robot geometries [m].
        obs_cols, obs_a, lo, hi, obs_rad: per obstacle pair, its column, robot geometry, the
            piece's world box (3,) lo and hi [m], the geometry's bounding radius [m].
        self_cols, self_a, self_b, self_rad: per self pair, its column, its two geometries and
            the sum of their radii [m].
        n_cols: columns (pairs) in all.
    """
    m_n = C.shape[0]
    order = np.empty((m_n, n_cols), dtype=np.int64)
    out = np.empty((m_n, n_cols))
    lb = np.empty(n_cols)
    for m in range(m_n):
        for k in range(obs_cols.size):
            g = obs_a[k]
            s = 0.0
            for a in range(3):
                x = C[m, g, a]
                y = min(max(x, lo[k, a]), hi[k, a])
                s += (x - y) * (x - y)
            lb[obs_cols[k]] = math.sqrt(s) - obs_rad[k]
        for k in range(self_cols.size):
            s = 0.0
            for a in range(3):
                x = C[m, self_a[k], a] - C[m, self_b[k], a]
                s += x * x
            lb[self_cols[k]] = math.sqrt(s) - self_rad[k]
        for c in range(n_cols):
            if lb[c] <= 0.0:
                lb[c] = -np.inf
        # stable insertion sort (a few dozen pairs: cheaper to compile than np.argsort)
        for c in range(n_cols):
            v = lb[c]
            j = c
            while j > 0 and out[m, j - 1] > v:
                out[m, j] = out[m, j - 1]
                order[m, j] = order[m, j - 1]
                j -= 1
            out[m, j] = v
            order[m, j] = c
    return order, out
