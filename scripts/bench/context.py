"""What every runner shares: the per-task models, a method's outcome, the common timing."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from bench.suite import TaskDef

__all__ = ["DENSIFY_STEP", "Outcome", "TaskContext", "time_joint_path"]

#: Joint-space step [rad] of the polyline densification before timing an OMPL path.
DENSIFY_STEP = 0.05


@dataclass
class TaskContext:
    """Models of one task: scene, robot, the shared collision model, limits, path or goal."""

    task: TaskDef
    scene: Any
    robot: Any
    collision: Any
    vel: np.ndarray
    acc: np.ndarray
    rate: float
    path: Any = None
    goal: np.ndarray | None = None
    q_start: np.ndarray | None = None


@dataclass
class Outcome:
    """What a method produced (before the common measurements)."""

    success: bool
    reason: str = ""
    time_s: float = 0.0
    traj: Any = None
    ik_solves: int = 0
    set_computations: int = 0
    collision_checks: int = 0
    goal_adjustments: int | None = None
    fraction: float = 0.0
    waypoints: int = 0

    @property
    def adjustments(self) -> int:
        return self.ik_solves + self.set_computations + self.collision_checks


def time_joint_path(ctx: TaskContext, s: np.ndarray, q: np.ndarray) -> Any:
    """The project's toppra timing of a joint path q(s) within the task's limits."""
    from planner.planning.timing.parameterize import time_parameterize

    return time_parameterize(
        s,
        q,
        ctx.vel,
        ctx.acc,
        control_rate=ctx.rate,
        pos_lower=ctx.robot.lower,
        pos_upper=ctx.robot.upper,
    )
