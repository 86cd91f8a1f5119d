"""The scene's ``placement`` key: the region of base poses that `planner place` searches."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from planner.core.schema import (
    MAX_COORDINATE_M,
    as_integer,
    as_list,
    as_mapping,
    as_number,
    check_keys,
    fail,
    show_value,
)
from planner.core.types import FloatArray

__all__ = [
    "DEFAULT_EVALUATE",
    "DEFAULT_REFINE",
    "DEFAULT_XY_STEP",
    "DEFAULT_YAW_STEP",
    "MAX_COARSE_CELLS",
    "PlacementSpec",
    "parse_placement",
]


#: Default coarse grid steps: 0.1 m in x and y, pi/8 rad (22.5 deg) in yaw.
DEFAULT_XY_STEP, DEFAULT_YAW_STEP = 0.1, math.pi / 8
#: Default number of coarse cells planned exactly, and of refinement rounds.
DEFAULT_EVALUATE, DEFAULT_REFINE = 12, 3
#: Largest coarse grid accepted (cells), so that a region and a step cannot allocate without end.
MAX_COARSE_CELLS = 200_000
#: Smallest accepted steps [m], [rad].
MIN_XY_STEP, MIN_YAW_STEP = 1e-3, 1e-3


@dataclass(frozen=True)
class PlacementSpec:
    """A region of base poses: x, y and yaw of ``robot.base`` in the world frame.

    z, roll and pitch are those of ``robot.base``.

    Attributes:
        x: (lo, hi) of the base's x [m] in the world frame.
        y: (lo, hi) of the base's y [m] in the world frame.
        yaw: (lo, hi) of the base's yaw [rad] about the world z axis (R = Rz(yaw) Ry(pitch)
            Rx(roll), roll and pitch those of ``robot.base``).
        xy_step: coarse grid step in x and y [m].
        yaw_step: coarse grid step in yaw [rad].
        evaluate: coarse cells planned exactly, best cheap rank first.
        refine: refinement rounds around the best exact base (each halves the steps).
    """

    x: tuple[float, float]
    y: tuple[float, float]
    yaw: tuple[float, float]
    xy_step: float = DEFAULT_XY_STEP
    yaw_step: float = DEFAULT_YAW_STEP
    evaluate: int = DEFAULT_EVALUATE
    refine: int = DEFAULT_REFINE

    @property
    def full_turn(self) -> bool:
        """True if the yaw range covers a whole turn (its ends are the same yaw)."""
        return self.yaw[1] - self.yaw[0] >= 2 * math.pi - 1e-9

    @property
    def shape(self) -> tuple[int, int, int]:
        """Number of coarse grid values in x, y and yaw (without building the grid)."""
        nx, ny = _count(self.x, self.xy_step), _count(self.y, self.xy_step)
        if self.full_turn:
            return nx, ny, _steps(self.yaw, self.yaw_step)
        return nx, ny, _count(self.yaw, self.yaw_step)

    def axes(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The coarse grid: x [m], y [m] and yaw [rad] values, ends included (a whole turn of
        yaw without its duplicate end)."""
        xs = _axis(self.x, self.xy_step)
        ys = _axis(self.y, self.xy_step)
        if self.full_turn:
            n = _steps(self.yaw, self.yaw_step)
            yaws = self.yaw[0] + (self.yaw[1] - self.yaw[0]) * np.arange(n) / n
        else:
            yaws = _axis(self.yaw, self.yaw_step)
        return xs, ys, yaws


def _steps(bounds: tuple[float, float], step: float) -> int:
    return max(1, math.ceil((bounds[1] - bounds[0]) / step - 1e-9))


def _count(bounds: tuple[float, float], step: float) -> int:
    return _steps(bounds, step) + 1 if bounds[1] > bounds[0] else 1


def _axis(bounds: tuple[float, float], step: float) -> FloatArray:
    lo, hi = bounds
    return np.linspace(lo, hi, _count(bounds, step)) if hi > lo else np.array([lo])


def _range(value: Any, field_: str, bound: float) -> tuple[float, float]:
    items = as_list(value, field_, "2 numbers [lo, hi]")
    if len(items) != 2:
        fail(field_, f"expected [lo, hi] with lo <= hi, got {show_value(value)}")
    lo = as_number(items[0], f"{field_}[0]", ge=-bound, le=bound)
    hi = as_number(items[1], f"{field_}[1]", ge=-bound, le=bound)
    if lo > hi:
        fail(field_, f"expected [lo, hi] with lo <= hi, got [{lo:g}, {hi:g}]")
    return lo, hi


def parse_placement(value: Any) -> PlacementSpec | None:
    """Validate the ``placement`` mapping (None when the key is omitted).

    Raises:
        SceneError: naming the field (``placement.x``, ``placement.resolution.yaw``, ...).
    """
    f = "placement"
    if value is None:
        return None
    data = as_mapping(value, f)
    check_keys(data, f, ("x", "y", "yaw", "resolution", "evaluate", "refine"), ("x", "y", "yaw"))
    x = _range(data["x"], f"{f}.x", MAX_COORDINATE_M)
    y = _range(data["y"], f"{f}.y", MAX_COORDINATE_M)
    yaw = _range(data["yaw"], f"{f}.yaw", 4 * math.pi)
    if yaw[1] - yaw[0] > 2 * math.pi + 1e-9:
        fail(f"{f}.yaw", f"expected a range of at most one turn (2 pi), got [{yaw[0]:g}, "
             f"{yaw[1]:g}]")  # fmt: skip
    kw: dict[str, Any] = {}
    res = data.get("resolution")
    if res is not None:
        fr = f"{f}.resolution"
        rd = as_mapping(res, fr)
        check_keys(rd, fr, ("xy", "yaw"))
        if rd.get("xy") is not None:
            kw["xy_step"] = as_number(rd["xy"], f"{fr}.xy", ge=MIN_XY_STEP, le=MAX_COORDINATE_M)
        if rd.get("yaw") is not None:
            kw["yaw_step"] = as_number(rd["yaw"], f"{fr}.yaw", ge=MIN_YAW_STEP, le=2 * math.pi)
    if data.get("evaluate") is not None:
        kw["evaluate"] = as_integer(data["evaluate"], f"{f}.evaluate", ge=1, le=10_000)
    if data.get("refine") is not None:
        kw["refine"] = as_integer(data["refine"], f"{f}.refine", ge=0, le=10)
    spec = PlacementSpec(x, y, yaw, **kw)
    cells = math.prod(spec.shape)
    if cells > MAX_COARSE_CELLS:
        fail(f"{f}.resolution", f"the coarse grid would have {cells} cells (at most "
             f"{MAX_COARSE_CELLS}): use a larger step or a smaller region")  # fmt: skip
    return spec
