"""Plan a whole task: from the start configuration, segment after segment, one trajectory."""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from planner.core.types import FloatArray
from planner.errors import NoPlanError, SceneError
from planner.planning.task.segments import AT_POSE_TOL, SegmentPlanner
from planner.planning.task.spec import (
    JointsSegment,
    PathSegment,
    Segment,
    TaskSpec,
)
from planner.planning.task.types import Piece, SegmentPlan, TaskPlan, TaskSettings

if TYPE_CHECKING:
    from planner.planning.maps.feasibility import Progress
    from planner.planning.timing.trajectory import Trajectory
    from planner.robot.model import Robot

log = logging.getLogger(__name__)

__all__ = [
    "AT_POSE_TOL",
    "Piece",
    "SegmentPlan",
    "TaskPlan",
    "TaskSettings",
    "check_start",
    "plan_task",
]


def check_start(robot: Robot, collision: Any, q: FloatArray, field_: str) -> None:
    """Refuse a configuration out of limits or in collision (closer than the margins).

    Raises:
        SceneError: naming `field_` (and the joint index) and the joint or colliding pair.
    """
    for j in range(7):
        if not (robot.lower[j] <= q[j] <= robot.upper[j]):
            raise SceneError(
                f"joint {j + 1} ({robot.joint_names[j]}) = {q[j]:.6g} rad is outside its limits "
                f"[{robot.lower[j]:.6g}, {robot.upper[j]:.6g}]",
                field=f"{field_}[{j}]",
            )
    if collision is None:
        return
    c = collision.clearance_q(q[None])
    if not bool(c.free[0]):
        a, b = c.pair[0]
        obstacle = float(c.obstacle_distance[0]) < collision.margin
        need = collision.margin if obstacle else collision.self_margin
        raise SceneError(
            f"in collision: {a} / {b} at {float(c.distance[0]):.4f} m (required clearance "
            f"{need:g} m)",
            field=field_,
        )


def _segment_field(task: TaskSpec, k: int, seg: Segment) -> str:
    if task.segments is None:
        return "task.path" if isinstance(seg, PathSegment) else "task.goal"
    return f"task.segments[{k}]"


def plan_task(
    robot: Robot,
    collision: Any,
    task: TaskSpec,
    settings: TaskSettings,
    *,
    progress: Progress | None = None,
) -> TaskPlan:
    """Plan the task's segments in order from its start and join them into one trajectory.

    Without `task.start`, the first segment must be a path: the plan starts on it as the
    path planner chooses (the behaviour of a plain path task). With a start, the trajectory
    starts exactly there, at rest. Every segment starts where the last one ended:

    - a goal segment moves freely to the goal configuration picked from the exact feasible set
      (`planner.planning.motion.reach.reach_goal`: the current GC where it is feasible, the arm
      angle nearest the current one); nothing moves if the tool is already at the goal;
    - a path segment plans Ψ(s) first (`planner.planning.strategies.follow.follow_path`),
      preferring the current GC and arm angle at s = 0 where they can follow the path, then
      moves freely to the path's first configuration if the robot is not there, then follows
      the path;
    - a joints segment moves freely to the configuration.

    Free motions are planned by OMPL in joint space with the collision checker, smoothed and
    timed by toppra (`planner.planning.motion.free_motion.timed_free_motion`). Every part is timed
    rest to rest and checked at every control step (`planner.planning.timing.verify`), so the joined
    trajectory is continuous in q and dq with every segment boundary at rest.

    Args:
        robot: the arm.
        collision: the scene's collision model (planner.sets.collision.CollisionModel).
        task: what to do.
        settings: search, timing and free-motion options.
        progress: callback (stage label, fraction) for long stages.

    Raises:
        SceneError: an empty task, a start or joints configuration out of limits or in
            collision, a goal or joints segment with nothing to start from (exit code 2).
        NoPlanError: a segment cannot be planned; for a task with a start or a segment list the
            message starts with the segment and the s where it fails (``segment`` is set).
    """
    from planner.planning.timing.trajectory import concatenate

    segs = task.segment_list()
    if not segs:
        raise SceneError("expected at least one segment, got none", field="task.segments")
    if task.start is not None:
        check_start(robot, collision, np.asarray(task.start, dtype=float), "task.start.q")
    elif not isinstance(segs[0], PathSegment):
        raise SceneError(
            f"required: the first segment ({segs[0].kind.value}) starts from the robot's "
            "configuration",
            field="task.start",
        )
    for k, seg in enumerate(segs):
        if isinstance(seg, JointsSegment):
            field_ = f"{_segment_field(task, k, seg)}.joints"
            check_start(robot, collision, np.asarray(seg.joints, float), field_)
    plain = task.segments is None and task.start is None
    planner = SegmentPlanner(robot, collision, task, settings, progress)
    plans = []
    for k, seg in enumerate(segs):
        try:
            plans.append(planner.segment(k, seg, segs[k + 1] if k + 1 < len(segs) else None))
        except NoPlanError as exc:
            if plain:
                raise
            raise _in_segment(exc, k, seg, planner) from None
    if not planner.pieces:
        raise NoPlanError(
            "the robot is already where every segment ends: nothing to plan",
            reason="nothing to plan",
        )
    traj, piece = concatenate([p.trajectory for p in planner.pieces])
    seg_of_piece = np.array([p.segment for p in planner.pieces], dtype=np.int64)
    psi = _joined(planner.pieces, piece, traj)
    return TaskPlan(
        trajectory=traj,
        piece=piece,
        segment=seg_of_piece[piece],
        psi=psi,
        pieces=tuple(planner.pieces),
        segments=tuple(plans),
        stage_times=planner.times,
    )


def _joined(pieces: Sequence[Piece], piece: NDArray[np.int64], traj: Trajectory) -> FloatArray:
    """The per-sample Ψ of the joined trajectory (the first sample of later pieces dropped)."""
    parts = [p.psi if i == 0 else p.psi[1:] for i, p in enumerate(pieces)]
    out = np.concatenate(parts)
    if out.size != traj.t.size or out.size != piece.size:
        raise NoPlanError("internal: Ψ samples do not match the trajectory", reason="bug")
    return out


def _in_segment(exc: NoPlanError, k: int, seg: Segment, planner: SegmentPlanner) -> NoPlanError:
    """The segment's NoPlanError: names the segment, the part and s; keeps the cause's data."""
    where, s = planner.where
    if where == "the path":
        s = exc.s
    elif where.startswith("the free motion to the path"):
        s = 0.0
    # s is the path parameter on a path only (a free motion's progress is no place to name)
    at = f" at s = {s:.3f}," if where == "the path" and math.isfinite(s) else ""
    msg = f"segment {k} ({seg.name}) fails{at} in {where}: {exc}"
    return NoPlanError(
        msg,
        s=s,
        reason=exc.reason,
        gc=exc.gc,
        psi=exc.psi,
        blocker=exc.blocker,
        segment=k,
        pose=exc.pose,
    )
