"""The angle wrap of the package: angles to [-pi, pi), values inside unchanged.

Numba kernels use its compiled twin, `planner.core.angle_kernels.wrap_angle_kernel` (equal bit
for bit: tests/core/test_angles.py).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["PI", "TWO_PI", "wrap_angle"]

PI = math.pi
TWO_PI = 2.0 * math.pi


@overload
def wrap_angle(x: float) -> float: ...
@overload
def wrap_angle(x: NDArray[Any] | Sequence[float]) -> NDArray[np.float64]: ...
def wrap_angle(x: ArrayLike) -> float | NDArray[np.float64]:
    """Wrap angles to [-pi, pi).

    Values already inside [-pi, pi) are returned bit for bit unchanged, so wrapping never
    perturbs an angle that needs no wrapping; pi maps to -pi. Non-finite input gives nan.

    Args:
        x: angle(s) [rad], scalar or array-like.

    Returns:
        A float for scalar input, else a float64 array of the same shape.
    """
    if np.ndim(x) == 0:
        v = float(x)  # type: ignore[arg-type]
        if -PI <= v < PI:
            return v
        if not math.isfinite(v):
            return math.nan
        r = (v + PI) % TWO_PI - PI
        return -PI if r >= PI else r
    arr = np.asarray(x, dtype=np.float64)
    inside = (arr >= -PI) & (arr < PI)
    out = arr.copy()
    if inside.all():
        return out
    outside = ~inside
    with np.errstate(invalid="ignore"):
        w = np.mod(arr[outside] + PI, TWO_PI) - PI
        w[w >= PI] = -PI
    out[outside] = w
    return out
