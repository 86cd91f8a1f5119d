"""The plan job: scene -> task plan (paths over (s, Ψ), free motions) -> toppra -> outputs."""

from __future__ import annotations

import dataclasses
import logging
from pathlib import Path
from typing import Any

import numpy as np

from planner.app.outputs import write_outputs
from planner.app.result import PLANNING_STAGES, PlanResult
from planner.app.scene import Scene, robot_for_scene
from planner.errors import SceneError
from planner.planning.maps.feasibility import Progress
from planner.planning.motion.free_motion import MotionLimits
from planner.planning.objectives.objective import Objective
from planner.planning.search.types import SearchSettings
from planner.planning.strategies.follow import JOINT_PATH_DS, MAX_JOINT_STEP, objective_json
from planner.planning.task.plan import TaskSettings
from planner.planning.timing.verify import verify_trajectory
from planner.robot.model import Robot

log = logging.getLogger(__name__)

#: The coarsest step in s of the motion checks [unit s]: a scene's coarser s_resolution is
#: used as this.
S_RESOLUTION_CAP = 0.01

__all__ = [
    "JOINT_PATH_DS",
    "MAX_JOINT_STEP",
    "PLANNING_STAGES",
    "PlanResult",
    "S_RESOLUTION_CAP",
    "plan_scene",
    "robot_for_scene",
    "task_settings",
    "verify_trajectory",
    "with_objective_type",
    "write_outputs",
]


def with_objective_type(scene: Scene, kind: str | None) -> Scene:
    """The scene with its planner.objective type replaced by ``kind`` (its scales kept); the
    scene itself when kind is None.

    Raises:
        InputError: kind is not one of `search_types.OBJECTIVE_TYPES`.
    """
    if kind is None:
        return scene
    pl = scene.planner
    objective = (kind, *pl.objective[1:])
    Objective(*objective)  # validates the type
    return dataclasses.replace(scene, planner=dataclasses.replace(pl, objective=objective))


def task_settings(scene: Scene, robot: Robot, seed: int | None = None) -> TaskSettings:
    """The planning options of a scene (seed: override the scene's planner seed).

    ``planner.s_resolution`` becomes `SearchSettings.s_resolution` (the motion checks, the
    smoothing and the continuation; the feasibility maps never read it), capped at
    `S_RESOLUTION_CAP`: a coarser step is refused by nothing but used as 0.01 (logged).
    """
    seed = scene.planner.seed if seed is None else seed
    if scene.planner.s_resolution > S_RESOLUTION_CAP:
        log.info(
            "planner.s_resolution %g is used as %g (the coarsest step of the motion checks)",
            scene.planner.s_resolution,
            S_RESOLUTION_CAP,
        )
    search = SearchSettings(
        time_limit=scene.planner.time_limit,
        algorithm=scene.planner.algorithm,
        seed=seed,
        max_dpsi_ds=scene.planner.max_dpsi_ds,
        s_resolution=min(scene.planner.s_resolution, S_RESOLUTION_CAP),
    )
    motion = MotionLimits(
        velocity=robot.velocity_limits * scene.limits.velocity_scale,
        acceleration=np.asarray(scene.limits.acceleration, dtype=float),
        control_rate=scene.limits.control_rate,
        jerk=np.asarray(scene.limits.jerk, dtype=float),
    )
    return TaskSettings(
        search=search,
        motion=motion,
        joint_margin=scene.limits.joint_margin,
        objective=Objective(*scene.planner.objective),
    )


def plan_scene(
    scene: Scene,
    *,
    out_dir: Path | None = None,
    plots: bool = True,
    view: bool = False,
    bag: bool = True,
    progress: Progress | None = None,
    robot: Robot | None = None,
    collision: Any = None,
    seed: int | None = None,
) -> PlanResult:
    """Plan the scene's task (a path, a reach or a list of segments) and time it.

    Args:
        scene: a loaded scene with a task.
        out_dir: if given, write trajectory.csv, summary.json and plots there.
        plots: write PNG plots (with out_dir).
        view: write scene.html, the 3-D view (with out_dir; not part of planning_time_s).
        bag: write trajectory_bag/ and trajectory.yaml, the ROS 2 message (with out_dir).
        progress: callback (stage label, fraction) for long stages.
        robot, collision: reuse already built models (benchmarks).
        seed: override the scene's planner seed.

    Raises:
        SceneError: no task, a start or joints configuration out of limits or in collision.
        NoPlanError: a path cannot be followed (names s, pose and reason), a goal has no
            feasible configuration, or a search found nothing in the time limit; for tasks
            with a start or segments the message names the segment.
    """
    from planner.planning.task.plan import plan_task
    from planner.planning.timing.toppra_import import import_toppra
    from planner.sets.collision import CollisionModel

    import_toppra()  # here, so that its import time is not counted as timing
    if scene.task is None:
        raise SceneError("a task is required for `plan` (task.path, task.goal or task.segments)",
                         field="task")  # fmt: skip
    robot = robot or robot_for_scene(scene)
    collision = collision or CollisionModel.from_scene(scene, robot)
    plan = plan_task(
        robot, collision, scene.task, task_settings(scene, robot, seed), progress=progress
    )
    paths = [p for p in plan.pieces if p.kind == "path"]
    first = paths[0].follow if paths else None
    errors = [p.path_error for p in paths] or [(0.0, 0.0)]
    result = PlanResult(
        scene=scene,
        robot=robot,
        gc=first.gc if first is not None else plan.segments[-1].gc,
        trajectory=plan.trajectory,
        psi_path=first.psi_path if first is not None else None,
        fmap=first.fmap if first is not None else None,
        maps=dict(first.maps) if first is not None else {},
        tried=dict(first.tried) if first is not None else {},
        stage_times=dict(plan.stage_times),
        min_clearance_m=min(p.min_clearance_m for p in plan.pieces),
        max_path_error=(max(e[0] for e in errors), max(e[1] for e in errors)),
        task=plan,
        objective=objective_json(first) if first is not None else {},
        margin_grid=first.margin_grid if first is not None else None,
    )
    if out_dir is not None:
        write_outputs(result, Path(out_dir), plots=plots, view=view, bag=bag)
    return result
