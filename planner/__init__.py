"""Analytic arm-angle IK, exact feasible arm-angle sets and path planning for 7-DOF SRS arms.

The public names are imported lazily on first use, so ``import planner`` loads neither
Pinocchio, coal, OMPL nor matplotlib.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from planner.errors import (
    InputError,
    NoPlanError,
    NotSRSError,
    PlannerError,
    SceneError,
    UnreachableError,
)

if TYPE_CHECKING:
    from planner.app.batch import BatchResult, run_batch
    from planner.app.pipeline import plan_scene
    from planner.app.placement import PlacementResult, place_base
    from planner.app.result import PlanResult
    from planner.app.scene import Scene, load_scene
    from planner.core.intervals import IntervalSet
    from planner.planning.maps.feasibility import FeasibilityMap, build_feasibility_map
    from planner.planning.paths.curves import CirclePath, EllipsePath, LinePath, WaypointsPath
    from planner.planning.search.psi_search import search_psi
    from planner.planning.search.types import PsiPath, SearchSettings
    from planner.planning.task.spec import TaskSpec
    from planner.planning.timing.parameterize import time_parameterize
    from planner.planning.timing.trajectory import Trajectory
    from planner.robot.ik import GC
    from planner.robot.model import Robot, load_robot
    from planner.robot.self_motion import SelfMotion
    from planner.sets.collision import CollisionModel

#: Public name -> module that defines it.
_LAZY: dict[str, str] = {
    "BatchResult": "planner.app.batch",
    "CirclePath": "planner.planning.paths.curves",
    "CollisionModel": "planner.sets.collision",
    "EllipsePath": "planner.planning.paths.curves",
    "FeasibilityMap": "planner.planning.maps.feasibility",
    "GC": "planner.robot.ik",
    "IntervalSet": "planner.core.intervals",
    "LinePath": "planner.planning.paths.curves",
    "PlacementResult": "planner.app.placement",
    "PlanResult": "planner.app.result",
    "PsiPath": "planner.planning.search.types",
    "Robot": "planner.robot.model",
    "Scene": "planner.app.scene",
    "SearchSettings": "planner.planning.search.types",
    "SelfMotion": "planner.robot.self_motion",
    "TaskSpec": "planner.planning.task.spec",
    "Trajectory": "planner.planning.timing.trajectory",
    "WaypointsPath": "planner.planning.paths.curves",
    "build_feasibility_map": "planner.planning.maps.feasibility",
    "load_robot": "planner.robot.model",
    "load_scene": "planner.app.scene",
    "place_base": "planner.app.placement",
    "plan_scene": "planner.app.pipeline",
    "run_batch": "planner.app.batch",
    "search_psi": "planner.planning.search.psi_search",
    "time_parameterize": "planner.planning.timing.parameterize",
}

__all__ = [
    "BatchResult",
    "CirclePath",
    "CollisionModel",
    "EllipsePath",
    "FeasibilityMap",
    "GC",
    "InputError",
    "IntervalSet",
    "LinePath",
    "NoPlanError",
    "NotSRSError",
    "PlacementResult",
    "PlanResult",
    "PlannerError",
    "PsiPath",
    "Robot",
    "Scene",
    "SceneError",
    "SearchSettings",
    "SelfMotion",
    "TaskSpec",
    "Trajectory",
    "UnreachableError",
    "WaypointsPath",
    "build_feasibility_map",
    "load_robot",
    "load_scene",
    "place_base",
    "plan_scene",
    "run_batch",
    "search_psi",
    "time_parameterize",
]


def _version() -> str:
    """The installed version (written once, in pyproject.toml); looked up on first use:
    importlib.metadata takes tens of milliseconds to import, before the CLI's signal handler."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("planner")
    except PackageNotFoundError:  # pragma: no cover - a checkout that is not installed
        return "0+unknown"


def __getattr__(name: str) -> Any:
    if name == "__version__":
        value = globals()["__version__"] = _version()
        return value
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'planner' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # later look-ups skip this hook
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
