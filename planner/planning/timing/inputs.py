"""Inputs of the timing: validation of waypoints, limits and gridpoints; default gridpoints."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from planner.core.types import FloatArray
from planner.errors import InputError, NoPlanError

__all__ = [
    "MAX_STAGES",
    "MIN_STAGES",
    "check_bounds",
    "check_continuity",
    "check_gridpoints",
    "check_limits",
    "check_waypoints",
    "default_gridpoints",
    "float_array",
    "positive_scalar",
]

#: Default toppra stage counts (number of gridpoints minus one), see `default_gridpoints`.
MIN_STAGES = 400
MAX_STAGES = 2000


def check_continuity(s: ArrayLike, q: ArrayLike, max_step: float) -> None:
    """Check that no joint jumps by more than ``max_step`` between consecutive waypoints.

    Catches IK branch flips before timing.

    Args:
        s: (M,) path parameter of the waypoints, strictly increasing.
        q: (M, dof) joint waypoints [rad].
        max_step: largest allowed change of any joint between consecutive waypoints [rad], > 0.

    Raises:
        InputError: on malformed input.
        NoPlanError: ``reason="joint jump"``, ``s`` = the parameter of the first waypoint that
            jumps away from its predecessor (``s[i + 1]`` for the step i -> i+1).
    """
    s_arr, q_arr = check_waypoints(s, q)
    max_step = positive_scalar(max_step, "max_step")
    step = np.abs(np.diff(q_arr, axis=0))
    bad = np.any(step > max_step, axis=1)
    if np.any(bad):
        i = int(np.argmax(bad))
        j = int(np.argmax(step[i]))
        raise NoPlanError(
            f"joint {j + 1} jumps by {step[i, j]:.4g} rad (max_step {max_step:.4g}) between "
            f"s={s_arr[i]:.6g} and s={s_arr[i + 1]:.6g}",
            s=float(s_arr[i + 1]),
            reason="joint jump",
        )


def default_gridpoints(s: ArrayLike) -> FloatArray:
    """Default toppra gridpoints for waypoints at parameters ``s``.

    Each waypoint interval is split into equal sub-steps (at least 2, more for short waypoint lists
    so that there are >= `MIN_STAGES` stages), capped at `MAX_STAGES` stages; beyond that cap a
    subset of the waypoints is used. Gridpoints follow the waypoint density (dense IK sampling
    where the path is hard) and always include the end points.
    """
    s_arr = np.asarray(s, dtype=float)
    n = s_arr.size - 1
    if n >= MAX_STAGES:
        idx = np.unique(np.round(np.linspace(0, n, MAX_STAGES + 1)).astype(int))
        return s_arr[idx].copy()
    sub = int(np.clip(MAX_STAGES // n, 1, max(2, math.ceil(MIN_STAGES / n))))
    frac = np.arange(sub) / sub
    grid = (s_arr[:-1, None] + np.diff(s_arr)[:, None] * frac).ravel()
    return np.concatenate((grid, s_arr[-1:]))


def positive_scalar(value: Any, name: str) -> float:
    """A finite number > 0 as float, else InputError naming ``name``."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected a positive number, got {value!r}") from None
    if not (math.isfinite(v) and v > 0.0):
        raise InputError(f"{name}: expected a finite number > 0, got {value!r}")
    return v


def float_array(value: Any, name: str) -> FloatArray:
    """The value as a float array, else InputError naming ``name``."""
    try:
        return np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name}: expected a numeric array, got {type(value).__name__}") from None


def check_waypoints(s: ArrayLike, q: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """(s, q) as float arrays: s 1-D, strictly increasing, finite, M >= 2; q (M, dof) finite."""
    s_arr = float_array(s, "s")
    q_arr = float_array(q, "q")
    if s_arr.ndim != 1 or s_arr.size < 2:
        raise InputError(
            f"s: expected a 1-D array of >= 2 path parameters, got shape {s_arr.shape}"
        )
    if q_arr.ndim != 2 or q_arr.shape[0] != s_arr.size or q_arr.shape[1] < 1:
        raise InputError(
            f"q: expected shape ({s_arr.size}, dof) to match s, got shape {q_arr.shape}"
        )
    if not np.all(np.isfinite(s_arr)):
        raise InputError("s: expected finite values, got NaN or inf")
    if not np.all(np.isfinite(q_arr)):
        i = int(np.argmax(~np.all(np.isfinite(q_arr), axis=1)))
        raise InputError(f"q: expected finite joint values, row {i} has NaN or inf")
    ds = np.diff(s_arr)
    if np.any(ds <= 0.0):
        i = int(np.argmax(ds <= 0.0))
        raise InputError(
            f"s: expected strictly increasing values, s[{i}]={s_arr[i]:.9g} >= "
            f"s[{i + 1}]={s_arr[i + 1]:.9g}"
        )
    return s_arr, q_arr


def check_limits(value: ArrayLike, dof: int, name: str) -> FloatArray:
    """A (dof,) array of finite limits > 0, else InputError naming ``name``."""
    arr = float_array(value, name)
    if arr.shape != (dof,):
        raise InputError(f"{name}: expected shape ({dof},), got {arr.shape}")
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0.0):
        raise InputError(f"{name}: expected finite values > 0, got {arr.tolist()}")
    return arr


def check_bounds(value: ArrayLike | None, dof: int, name: str, default: float) -> FloatArray:
    """A (dof,) array of position bounds (``default`` everywhere for None), no NaN."""
    if value is None:
        return np.full(dof, default)
    arr = float_array(value, name)
    if arr.shape != (dof,):
        raise InputError(f"{name}: expected shape ({dof},), got {arr.shape}")
    if np.any(np.isnan(arr)):
        raise InputError(f"{name}: expected numbers, got NaN in {arr.tolist()}")
    return arr


def check_gridpoints(value: int | ArrayLike | None, s: FloatArray) -> FloatArray:
    """toppra gridpoints: `default_gridpoints` for None, n uniform for an int, or a checked
    array from s[0] to s[-1].
    """
    if value is None:
        return default_gridpoints(s)
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        n = int(value)
        if n < 2:
            raise InputError(f"gridpoints: expected at least 2 points, got {n}")
        grid = np.linspace(s[0], s[-1], n)
        grid[-1] = s[-1]
        return grid
    grid = float_array(value, "gridpoints")
    if grid.ndim != 1 or grid.size < 2 or not np.all(np.isfinite(grid)):
        raise InputError(f"gridpoints: expected a finite 1-D array of >= 2 points, got {grid!r}")
    if np.any(np.diff(grid) <= 0.0):
        raise InputError("gridpoints: expected strictly increasing values")
    if grid[0] != s[0] or grid[-1] != s[-1]:
        raise InputError(
            f"gridpoints: expected to run from s[0]={s[0]:.9g} to s[-1]={s[-1]:.9g}, got "
            f"[{grid[0]:.9g}, {grid[-1]:.9g}]"
        )
    return grid
