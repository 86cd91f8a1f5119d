"""Compiled joint term of the margin objective (objectives.objective.joint_margins)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planner.core.types import FloatArray


@njit(cache=True)
def joint_term(
    q: FloatArray, lower: FloatArray, upper: FloatArray, joint_margin: float, scale: float
) -> FloatArray:  # pragma: no cover - compiled
    """(d + joint_margin) / scale per row of q (N, 7) [rad], d the smallest distance of a joint
    to its limit [rad]; -inf where a joint is outside its limits or the row is not finite."""
    n, m = q.shape
    out = np.empty(n)
    for i in range(n):
        d = math.inf
        ok = True
        for j in range(m):
            x = q[i, j]
            if not math.isfinite(x):
                ok = False
                break
            a = x - lower[j]
            b = upper[j] - x
            v = a if a < b else b
            if v < d:
                d = v
        out[i] = (d + joint_margin) / scale if ok and d >= 0.0 else -math.inf
    return out
