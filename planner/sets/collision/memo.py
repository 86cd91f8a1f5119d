"""The one per-robot cache of the collision package (geometry classes, SRDF entries, samples)."""

from __future__ import annotations

import weakref
from collections.abc import Callable
from typing import Any, TypeVar

_T = TypeVar("_T")

_CACHE: weakref.WeakKeyDictionary[Any, dict[Any, Any]] = weakref.WeakKeyDictionary()


def memo(robot: Any, key: Any, make: Callable[[], _T]) -> _T:
    """The value cached for (robot, key), made by ``make()`` on first use.

    Every per-robot cache of `planner.sets.collision` goes through this function (the cache
    lives as long as the robot).
    """
    store = _CACHE.setdefault(robot, {})
    if key not in store:
        store[key] = make()
    return store[key]  # type: ignore[no-any-return]
