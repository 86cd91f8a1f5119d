"""Voxel downsampling of point clouds: the occupied cubes of a grid, as their centres."""

from __future__ import annotations

import math

import numpy as np

from planner.core.types import FloatArray
from planner.errors import InputError

__all__ = ["BALL_FACTOR", "voxel_centres"]

#: Radius of a ball about a cube's centre holding the cube, per unit side (sqrt(3) / 2).
BALL_FACTOR = math.sqrt(3.0) / 2.0


def voxel_centres(points: FloatArray, resolution: float) -> FloatArray:
    """The centres (M, 3) [m] of the cubes of side `resolution` [m] (a grid through the
    origin of the points' frame) holding at least one of the finite points (N, 3) [m]; every
    point lies within ``BALL_FACTOR * resolution`` of its cube's centre (read-only result).

    Raises:
        InputError: resolution is not a positive number.
    """
    if not (math.isfinite(resolution) and resolution > 0.0):
        raise InputError(f"resolution: expected a positive size [m], got {resolution!r}")
    pts = np.asarray(points, dtype=float)
    if len(pts) == 0:
        keys = np.zeros((0, 3), dtype=np.int64)
    else:
        keys = np.floor(pts / resolution).astype(np.int64)
        lo = keys.min(axis=0)
        span = keys.max(axis=0) - lo + 1
        if float(span[0]) * float(span[1]) * float(span[2]) < 2.0**62:
            # one integer per cube: a 1-D unique (fast) instead of a row-wise one
            flat = ((keys[:, 0] - lo[0]) * span[1] + (keys[:, 1] - lo[1])) * span[2] + (
                keys[:, 2] - lo[2]
            )
            u = np.unique(flat)
            keys = np.stack([u // (span[1] * span[2]), (u // span[2]) % span[1], u % span[2]], 1)
            keys += lo
        else:
            keys = np.unique(keys, axis=0)
    out = (keys.astype(float) + 0.5) * resolution
    out.flags.writeable = False
    return out
