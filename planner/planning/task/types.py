"""What a planned task is made of: its settings, timed parts, segments and the joined plan."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from planner.core.types import FloatArray
from planner.planning.motion.free_motion import MotionLimits
from planner.planning.task.spec import SegmentKind
from planner.robot.ik import GC

if TYPE_CHECKING:
    from planner.planning.paths.spec import CartesianPath
    from planner.planning.search.types import SearchSettings
    from planner.planning.strategies.follow import PathFollow
    from planner.planning.timing.trajectory import Trajectory

__all__ = ["Piece", "SegmentPlan", "TaskPlan", "TaskSettings"]


@dataclass(frozen=True)
class TaskSettings:
    """How to plan a task.

    Attributes:
        search: options of the (s, Ψ) search of path segments, and the OMPL options of the
            free motions (planner, time limit; the seed plus the motion's index).
        motion: the timing limits of every part.
        joint_margin: keep every joint this far inside its limits [rad] (paths and free
            motions).
        objective: what path segments optimise
            (planner.planning.objectives.objective.Objective; None: the default margin
            objective).
    """

    search: SearchSettings
    motion: MotionLimits
    joint_margin: float = 0.0
    objective: Any = None


@dataclass(frozen=True, eq=False)
class Piece:
    """One timed rest-to-rest part of the task: a free motion or a path followed.

    Attributes:
        segment: index of the task segment it belongs to.
        kind: ``"free"`` or ``"path"``.
        trajectory: its timed trajectory (its own time, from 0).
        psi: (N,) the arm angle of each sample [rad], wrapped to [-pi, pi).
        path: the tool path (path pieces), else None.
        follow: how the path is followed (path pieces), else None.
        algorithm: the planner that found it (OMPL joint-space planner, or the (s, Ψ) planner).
        min_clearance_m: smallest obstacle clearance over its samples [m].
        path_error: (position [m], rotation [rad]) of the tool against the path (0 for free).
    """

    segment: int
    kind: str
    trajectory: Trajectory
    psi: FloatArray
    path: CartesianPath | None
    follow: PathFollow | None
    algorithm: str
    min_clearance_m: float
    path_error: tuple[float, float]


@dataclass(frozen=True, eq=False)
class SegmentPlan:
    """How one task segment is carried out.

    Attributes:
        index: 0-based position in the task.
        name: its label.
        kind: goal, path or joints.
        pieces: its timed parts in order (a free motion, a path, or a free motion then a path;
            none when the robot is already there).
        q_end: (7,) configuration at its end [rad].
        gc: configuration (arm, elbow, wrist) at its end.
        goal_error: (position [m], rotation [rad]) of the tool at the end against the goal
            (goal segments; 0 otherwise).
    """

    index: int
    name: str
    kind: SegmentKind
    pieces: tuple[Piece, ...]
    q_end: FloatArray
    gc: GC
    goal_error: tuple[float, float] = (0.0, 0.0)


@dataclass(frozen=True, eq=False)
class TaskPlan:
    """The planned task.

    Attributes:
        trajectory: the whole task as one trajectory (the one piece's own trajectory when there
            is one piece).
        piece: (N,) index into `pieces` of each sample.
        segment: (N,) index of the task segment of each sample.
        psi: (N,) arm angle of each sample [rad], wrapped to [-pi, pi).
        pieces: the timed parts in order.
        segments: one entry per task segment.
        stage_times: seconds per stage: map, search (path segments), goal (reach goals),
            motion (OMPL free motions), timing (toppra), check (final verification).
    """

    trajectory: Trajectory
    piece: NDArray[np.int64]
    segment: NDArray[np.int64]
    psi: FloatArray
    pieces: tuple[Piece, ...]
    segments: tuple[SegmentPlan, ...]
    stage_times: dict[str, float] = field(default_factory=dict)

    @property
    def segment_names(self) -> tuple[str, ...]:
        """The segments' names, by index."""
        return tuple(s.name for s in self.segments)
