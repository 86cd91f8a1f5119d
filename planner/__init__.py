"""Analytic arm-angle IK, exact feasible arm-angle sets and path planning for 7-DOF SRS arms."""

from .errors import InputError, NoPlanError, NotSRSError, PlannerError, SceneError, UnreachableError
from .ik import GC
from .robot import Robot, load_robot

__all__ = [
    "GC",
    "InputError",
    "NoPlanError",
    "NotSRSError",
    "PlannerError",
    "Robot",
    "SceneError",
    "UnreachableError",
    "load_robot",
]
__version__ = "0.1.0"
