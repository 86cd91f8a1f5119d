"""The cheap rank of a base pose: reachability and joint-limit arm-angle sets at a few s."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from planner.core.types import FloatArray
from planner.errors import SceneError, UnreachableError

if TYPE_CHECKING:
    from planner.app.scene import Scene

#: Path parameters at which the cheap rank checks reachability and the joint-limit sets.
RANK_S = np.linspace(0.0, 1.0, 9)
ALL_GCS = tuple((a, e, w) for a in (1, -1) for e in (1, -1) for w in (1, -1))


def base_pose(scene: Scene, x: float, y: float, yaw: float) -> FloatArray:
    """The base at (x, y) [m] turned by yaw [rad] in the world frame; z, roll and pitch those
    of the scene's ``robot.base`` (R = Rz(yaw) Ry(pitch) Rx(roll))."""
    from planner.core.poses import make_pose, matrix_to_rpy, rpy_to_matrix

    b = scene.robot.base
    roll, pitch, _ = matrix_to_rpy(b[:3, :3])
    return make_pose([x, y, float(b[2, 3])], rpy_to_matrix([roll, pitch, yaw]))


def with_base(scene: Scene, base: FloatArray) -> Scene:
    return dataclasses.replace(
        scene, robot=dataclasses.replace(scene.robot, base=base), placement=None
    )


@dataclass(frozen=True, eq=False)
class RankModel:
    """A robot at the identity base and the task's poses, for the cheap rank."""

    robot: Any
    paths: tuple[tuple[FloatArray, tuple[tuple[int, int, int], ...]], ...]  # poses (K,4,4), gcs
    goals: tuple[FloatArray, ...]


def rank_model(scene: Scene) -> RankModel:
    from planner.app.scene import robot_for_scene
    from planner.planning.task.spec import SegmentKind

    robot = robot_for_scene(with_base(scene, np.eye(4)))
    task = scene.task
    if task is None:
        raise SceneError("a task is required for `place` (task.path or task.segments)", "task")
    gcs: tuple[tuple[int, int, int], ...] = ALL_GCS
    if task.gc is not None:
        gcs = ((int(task.gc[0]), int(task.gc[1]), int(task.gc[2])),)
    paths: list[tuple[FloatArray, tuple[tuple[int, int, int], ...]]] = []
    goals: list[FloatArray] = []
    for seg in task.segment_list():
        if seg.kind is SegmentKind.PATH:
            paths.append((np.asarray(seg.path.build().pose(RANK_S)), gcs))  # type: ignore[union-attr]
        elif seg.kind is SegmentKind.GOAL:
            goals.append(np.asarray(seg.goal))  # type: ignore[union-attr]
    if not paths:
        raise SceneError(
            "placement maximises the margin objective of a path: the task needs a path "
            "(task.path or a path segment)",
            "task",
        )
    return RankModel(robot, tuple(paths), tuple(goals))


def rank_base(model: RankModel, base: FloatArray) -> tuple[float | None, str]:
    """The cheap rank of a base [rad], or (None, why no plan can exist from it).

    The rank is, for each path of the task, the best over its configurations of the smallest
    measure of the joint-limit arm-angle set at `RANK_S`; the smallest over the paths. A pose
    out of reach, or a path every configuration of which leaves the joint limits at one of
    `RANK_S`, proves that no plan exists (a path is followed in one configuration): (None,
    reason).
    """
    from planner.core.poses import invert_pose

    inv = invert_pose(base)
    rank = math.inf
    for k, goal in enumerate(model.goals):
        try:
            model.robot.joint_limit_intervals(inv @ goal, ALL_GCS[0])
        except UnreachableError as exc:
            return None, f"unreachable: goal {k + 1} is {exc.distance_m:.3f} m out of reach"
    for poses, gcs in model.paths:
        rel = inv @ poses
        for s, T in zip(RANK_S, rel, strict=True):
            try:
                model.robot.joint_limit_intervals(T, gcs[0])
            except UnreachableError as exc:
                return None, f"unreachable at s = {s:.3f} ({exc.distance_m:.3f} m out of reach)"
        best = 0.0
        for gc in gcs:
            worst = math.inf
            for T in rel:
                worst = min(worst, float(model.robot.joint_limit_intervals(T, gc).measure()))
                if worst <= best:
                    break
            best = max(best, worst)
        if best <= 0.0:
            return None, "joint limits: every configuration leaves a joint limit on the path"
        rank = min(rank, best)
    return rank, ""
