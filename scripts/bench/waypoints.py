"""Waypoint grids along a Cartesian path, for the path-following baselines."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from bench.validate import _positive_float, _positive_int
from planner.core.poses import rotation_distance

if TYPE_CHECKING:
    from planner.planning.paths.spec import CartesianPath

FloatArray = NDArray[np.float64]

__all__ = ["waypoint_grid"]


def waypoint_grid(
    path: CartesianPath,
    step_m: float = 0.01,
    step_rad: float = 0.05,
    n_min: int = 11,
    n_max: int = 151,
) -> FloatArray:
    """Uniform grid of the path parameter with tool steps of at most step_m and step_rad.

    The number of points is max(length / step_m, turned angle / step_rad) + 1 (the tool's
    travel and turn measured on 1,001 samples), clipped to [n_min, n_max].

    Returns:
        (N,) s from 0 to 1.
    """
    sm = _positive_float(step_m, "step_m")
    sr = _positive_float(step_rad, "step_rad")
    lo = _positive_int(n_min, "n_min", 2)
    hi = _positive_int(n_max, "n_max", lo)
    s = np.linspace(0.0, 1.0, 1001)
    p = path.position(s)
    R = path.rotation(s)
    travel = float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))
    turn = float(np.sum(rotation_distance(R[:-1], R[1:])))
    n = int(np.clip(math.ceil(max(travel / sm, turn / sr) - 1e-9) + 1, lo, hi))
    return np.linspace(0.0, 1.0, n)
