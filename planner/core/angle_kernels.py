"""The compiled twin of `planner.core.angles.wrap_angle`, for numba kernels (same contract).

This module imports numba: only kernels modules import it. numba's on-disk cache of a kernel
that calls `wrap_angle_kernel` does not notice a change here: change the function only
together with its kernels' modules (or clear their caches).
"""

from __future__ import annotations

import math

from numba import njit

__all__ = ["wrap_angle_kernel"]

_PI = math.pi
_TWO_PI = 2.0 * math.pi


@njit(cache=True)
def wrap_angle_kernel(v: float) -> float:
    """v wrapped to [-pi, pi): `planner.core.angles.wrap_angle` of a float, bit for bit."""
    if -_PI <= v < _PI:
        return v
    if not math.isfinite(v):
        return math.nan
    r = (v + _PI) % _TWO_PI - _PI
    return -_PI if r >= _PI else r
