"""Analytic arm-angle IK, exact feasible arm-angle sets and path planning for 7-DOF SRS arms."""

from .collision import CollisionModel
from .errors import (
    InputError,
    NoPlanError,
    NotSRSError,
    PlannerError,
    SceneError,
    UnreachableError,
)
from .feasibility import FeasibilityMap, build_feasibility_map
from .ik import GC
from .intervals import IntervalSet
from .paths import CirclePath, EllipsePath, LinePath, WaypointsPath
from .pipeline import PlanResult, plan_scene
from .robot import Robot, load_robot
from .scene import Scene, load_scene
from .search import PsiPath, SearchSettings, search_psi
from .timing import Trajectory, time_parameterize

__all__ = [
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
    "PlanResult",
    "PlannerError",
    "PsiPath",
    "Robot",
    "Scene",
    "SceneError",
    "SearchSettings",
    "Trajectory",
    "UnreachableError",
    "WaypointsPath",
    "build_feasibility_map",
    "load_robot",
    "load_scene",
    "plan_scene",
    "search_psi",
    "time_parameterize",
]
__version__ = "0.1.0"
