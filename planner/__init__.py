"""Analytic arm-angle IK, exact feasible arm-angle sets and path planning for 7-DOF SRS arms.

The public names are imported lazily on first use, so ``import planner`` loads neither
Pinocchio, coal, OMPL nor matplotlib.
"""

from __future__ import annotations

import importlib
from importlib.metadata import PackageNotFoundError, version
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
    from planner.app.pipeline import PlanResult, plan_scene
    from planner.app.placement import PlacementResult, place_base
    from planner.app.scene import Scene, load_scene
    from planner.core.intervals import IntervalSet
    from planner.planning.feasibility import FeasibilityMap, build_feasibility_map
    from planner.planning.path_curves import CirclePath, EllipsePath, LinePath, WaypointsPath
    from planner.planning.search import search_psi
    from planner.planning.search_types import PsiPath, SearchSettings
    from planner.planning.task_spec import TaskSpec
    from planner.planning.timing import time_parameterize
    from planner.planning.trajectory import Trajectory
    from planner.robot.ik import GC
    from planner.robot.model import Robot, load_robot
    from planner.robot.self_motion import SelfMotion
    from planner.sets.collision import CollisionModel

#: Public name -> module that defines it.
_LAZY: dict[str, str] = {
    "BatchResult": "planner.app.batch",
    "CirclePath": "planner.planning.path_curves",
    "CollisionModel": "planner.sets.collision",
    "EllipsePath": "planner.planning.path_curves",
    "FeasibilityMap": "planner.planning.feasibility",
    "GC": "planner.robot.ik",
    "IntervalSet": "planner.core.intervals",
    "LinePath": "planner.planning.path_curves",
    "PlacementResult": "planner.app.placement",
    "PlanResult": "planner.app.pipeline",
    "PsiPath": "planner.planning.search_types",
    "Robot": "planner.robot.model",
    "Scene": "planner.app.scene",
    "SearchSettings": "planner.planning.search_types",
    "SelfMotion": "planner.robot.self_motion",
    "TaskSpec": "planner.planning.task_spec",
    "Trajectory": "planner.planning.trajectory",
    "WaypointsPath": "planner.planning.path_curves",
    "build_feasibility_map": "planner.planning.feasibility",
    "load_robot": "planner.robot.model",
    "load_scene": "planner.app.scene",
    "place_base": "planner.app.placement",
    "plan_scene": "planner.app.pipeline",
    "run_batch": "planner.app.batch",
    "search_psi": "planner.planning.search",
    "time_parameterize": "planner.planning.timing",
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

try:
    __version__ = version("planner")  # written once, in pyproject.toml
except PackageNotFoundError:  # pragma: no cover - running from a checkout that is not installed
    __version__ = "0+unknown"


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'planner' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # later look-ups skip this hook
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
