"""What a task asks for, as plain data: a start configuration and a sequence of segments."""

from __future__ import annotations

from dataclasses import dataclass, replace
from enum import Enum

from planner.core.types import FloatArray
from planner.planning.paths.spec import PathSpec

__all__ = [
    "GoalSegment",
    "JointsSegment",
    "PathSegment",
    "Segment",
    "SegmentKind",
    "TaskSpec",
]


class SegmentKind(str, Enum):
    """What a task segment does."""

    GOAL = "goal"  # a free motion to a tool pose (reach, approach)
    PATH = "path"  # follow a Cartesian tool path (after a free motion to its first pose)
    JOINTS = "joints"  # a free motion to a joint configuration (e.g. home)


@dataclass(frozen=True, eq=False)
class GoalSegment:
    """Move freely to a configuration that puts the tool on `goal`.

    Attributes:
        goal: (4, 4) tool pose in the world frame [m].
        name: label shown in outputs ("" for the default, e.g. "reach 1").
    """

    goal: FloatArray
    name: str = ""
    kind = SegmentKind.GOAL


@dataclass(frozen=True, eq=False)
class PathSegment:
    """Follow a Cartesian tool path (a free motion to its first pose first, if needed).

    Attributes:
        path: the path description; ``path.build()`` gives the CartesianPath.
        name: label shown in outputs ("" for the default, e.g. "path 1").
    """

    path: PathSpec
    name: str = ""
    kind = SegmentKind.PATH


@dataclass(frozen=True, eq=False)
class JointsSegment:
    """Move freely to the joint configuration `joints`.

    Attributes:
        joints: (7,) joint angles [rad].
        name: label shown in outputs ("" for the default, e.g. "joints 1").
    """

    joints: FloatArray
    name: str = ""
    kind = SegmentKind.JOINTS


Segment = GoalSegment | PathSegment | JointsSegment

#: Default segment names by kind (numbered per kind, from 1) when the task is a list.
_DEFAULT_NAMES = {SegmentKind.GOAL: "reach", SegmentKind.PATH: "path", SegmentKind.JOINTS: "joints"}


@dataclass(frozen=True, eq=False)
class TaskSpec:
    """What the robot must do: follow `path`, reach `goal`, or run `segments` (one is set).

    Attributes:
        path: tool path description; build it with ``path.build()``.
        goal: goal tool pose in the world (4, 4) for reach tasks.
        gc: fixed configuration (arm, elbow, wrist) for paths and goals; None to try all 8.
        start_psi: arm angle [rad] in [-pi, pi] at the start of the first path; None for free.
        start: (7,) the robot's current joint configuration [rad]; the plan starts there, at
            rest. None: the plan starts on the first path (a path task only).
        segments: the sequence, each segment starting where the last ended; None when the task
            is given as `path` or `goal`.
    """

    path: PathSpec | None = None
    goal: FloatArray | None = None
    gc: tuple[int, int, int] | None = None
    start_psi: float | None = None
    start: FloatArray | None = None
    segments: tuple[Segment, ...] | None = None

    @property
    def kind(self) -> str:
        """``"path"``, ``"goal"`` or ``"segments"``."""
        if self.segments is not None:
            return "segments"
        return "path" if self.path is not None else "goal"

    def segment_list(self) -> tuple[Segment, ...]:
        """The task as a sequence of segments, every one named.

        A `path` task is one path segment named "path", a `goal` task one goal segment named
        "reach"; unnamed list entries are numbered per kind ("reach 1", "path 1", "path 2").
        """
        if self.segments is None:
            if self.path is not None:
                return (PathSegment(self.path, "path"),)
            if self.goal is not None:
                return (GoalSegment(self.goal, "reach"),)
            return ()
        counts: dict[SegmentKind, int] = {}
        out: list[Segment] = []
        for seg in self.segments:
            counts[seg.kind] = counts.get(seg.kind, 0) + 1
            name = seg.name or f"{_DEFAULT_NAMES[seg.kind]} {counts[seg.kind]}"
            out.append(replace(seg, name=name))
        return tuple(out)
