"""The one per-robot cache of the collision package (geometry classes, SRDF entries, samples)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

_T = TypeVar("_T")


def memo(robot: Any, key: Any, make: Callable[[], _T]) -> _T:
    """The value cached for (robot, key), made by ``make()`` on first use.

    Every per-robot cache of `planner.sets.collision` goes through this function; the values
    live in the robot's own thread-safe memo (`planner.robot.model.Robot.memo`), so there is one
    cache per robot and it lives and dies with the robot.
    """
    return robot.memo(("planner.sets.collision", key), make)  # type: ignore[no-any-return]
