"""Argument checks shared by the benchmark baselines (each raises InputError naming the value)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner.errors import InputError

FloatArray = NDArray[np.float64]


def _joints(q: ArrayLike, name: str) -> FloatArray:
    arr = np.array(q, dtype=float)
    if arr.shape != (7,) or not np.all(np.isfinite(arr)):
        raise InputError(f"{name}: expected 7 finite joint angles, got {np.asarray(q).tolist()}")
    return arr


def _positive_int(value: Any, name: str, minimum: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise InputError(f"{name}: expected an integer >= {minimum}, got {value!r}")
    return int(value)


def _positive_float(value: Any, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputError(f"{name}: expected a positive number, got {value!r}")
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise InputError(f"{name}: expected a positive number, got {value!r}")
    return v
