"""The worker side of `planner batch`: plan one scene into its folder, models cached per worker."""

from __future__ import annotations

import enum
import hashlib
import json
import logging
import pickle
import traceback
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from planner.app.plan_folder import FolderOptions
from planner.errors import NoPlanError, PlannerError

log = logging.getLogger(__name__)

__all__ = ["SceneJob", "SceneRow", "Status", "init_worker", "models_for", "plan_job", "row_of"]


class Status(str, enum.Enum):
    """What became of a scene."""

    PLANNED = "planned"
    NO_PLAN = "no plan"  # the planner found none (NoPlanError, unreachable, empty sets)
    BAD_INPUT = "bad input"  # the file is missing or does not parse, or lacks a path task
    FAILED = "failed"  # the worker died or raised an unexpected error (a bug)


@dataclass(frozen=True)
class SceneJob:
    """One scene to plan.

    Attributes:
        index: position in the batch.
        scene: the scene file as given.
        path: the scene file, absolute.
        out_dir: its output folder, absolute.
        seed: planner seed override, or None for the scene's own.
        plots: write the PNG plots.
        view: write the 3-D view (scene.html).
        objective: ``planner.objective.type`` override, or None for the scene's own.
        debug: keep the traceback of an unexpected error in the row (`--debug`).
        bag: write the ROS 2 bag and trajectory.yaml.
    """

    index: int
    scene: str
    path: str
    out_dir: str
    seed: int | None = None
    plots: bool = True
    view: bool = True
    objective: str | None = None
    debug: bool = False
    bag: bool = True

    @property
    def options(self) -> FolderOptions:
        """What `planner plan` would be asked for this scene."""
        return FolderOptions(self.plots, self.view, self.seed, self.objective, self.bag)


@dataclass(frozen=True)
class SceneRow:
    """One row of results.csv.

    Attributes:
        scene: the scene file as given.
        folder: its output folder's name under the batch folder.
        status: what became of it.
        gc: the configuration planned, or None.
        planning_time_s, duration_s, min_clearance_m: as in `plan`'s summary [s, s, m].
        objective: the plan's objective value, when the objective has one (margin, length;
            None for ``feasible`` and for tasks without a path).
        reason: why there is no plan ("" when planned).
        traceback: the traceback of an unexpected error, with ``--debug`` ("" otherwise; not
            written to results.csv or results.json).
    """

    scene: str
    folder: str
    status: Status
    gc: tuple[int, int, int] | None = None
    planning_time_s: float | None = None
    duration_s: float | None = None
    min_clearance_m: float | None = None
    objective: float | None = None
    reason: str = ""
    traceback: str = ""

    @property
    def success(self) -> bool:
        """True if the scene was planned."""
        return self.status is Status.PLANNED

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready mapping (status as its text, gc as a list)."""
        d = asdict(self)
        del d["traceback"]
        d["status"] = self.status.value
        d["gc"] = list(self.gc) if self.gc is not None else None
        d["success"] = self.success
        return d


# Models of this worker process, built on first use: robots by (urdf, tip, base); collision
# models in their robot's memo, by a digest of the obstacles and the collision settings.
_ROBOTS: dict[tuple[str, str | None, bytes], Any] = {}


def init_worker() -> None:
    """Worker initialiser: import the heavy modules once (OMPL, toppra, coal)."""
    logging.getLogger("toppra").setLevel(logging.ERROR)
    from planner.planning.timing.toppra_import import import_toppra

    import_toppra()
    from ompl import base  # noqa: F401

    import planner.app.pipeline
    import planner.sets.collision  # noqa: F401


def models_for(scene: Any) -> tuple[Any, Any]:
    """The robot and collision model of a scene, built once per worker and reused.

    Args:
        scene: a `planner.app.scene.Scene`.
    """
    from planner.app.pipeline import robot_for_scene
    from planner.sets.collision import CollisionModel

    spec = scene.robot
    key = (str(spec.urdf), spec.tip, spec.base.tobytes())
    robot = _ROBOTS.get(key)
    if robot is None:
        robot = _ROBOTS[key] = robot_for_scene(scene)
    world = (scene.obstacles, spec.margin, spec.self_collision, spec.allowed_collision_pairs)
    digest = hashlib.sha256(pickle.dumps(world)).hexdigest()
    collision = robot.memo(
        ("batch.collision", digest), lambda: CollisionModel.from_scene(scene, robot)
    )
    return robot, collision


def plan_job(job: SceneJob) -> SceneRow:
    """Plan one scene into ``job.out_dir`` as `planner plan --out` does; never raises for a scene.

    The folder holds the outputs of `plan` for the same scene and options: a plan's files, or a
    refusal's summary (``success: false``, the reason) with the failure's pictures, never a
    trajectory. An unexpected error (a bug) becomes a FAILED row with a summary saying so.
    """
    from planner.app.outputs import prepare_out_dir, release_out_dir
    from planner.app.plan_folder import plan_into_folder
    from planner.app.scene import load_scene

    folder = Path(job.out_dir)
    try:
        prepare_out_dir(folder)  # checked and locked first, as in `plan`
        try:
            scene = load_scene(job.path)
            robot, collision = models_for(scene)
            result = plan_into_folder(scene, folder, job.options, robot=robot, collision=collision)
        finally:
            release_out_dir(folder)
    except PlannerError as exc:
        status = Status.NO_PLAN if isinstance(exc, NoPlanError) or exc.exit_code == 3 else None
        row = SceneRow(job.scene, folder.name, status or Status.BAD_INPUT, reason=_first(exc))
        if row.status is Status.BAD_INPUT:  # a refusal wrote its own summary and pictures
            write_failure(row, folder)
        return row
    except Exception as exc:  # a bug: the other scenes still run
        detail = traceback.format_exc() if job.debug else ""
        reason = f"{type(exc).__name__}: {_first(exc)}"
        row = SceneRow(job.scene, folder.name, Status.FAILED, reason=reason, traceback=detail)
        write_failure(row, folder)
        return row
    return row_of(job, folder.name, result.summary())


def _first(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def row_of(job: SceneJob, folder: str, s: dict[str, Any]) -> SceneRow:
    """The results row of a planned scene, from its summary (`PlanResult.summary`)."""
    objective = s.get("objective")
    value = objective.get("value") if isinstance(objective, dict) else None
    return SceneRow(
        scene=job.scene,
        folder=folder,
        status=Status.PLANNED,
        gc=tuple(int(v) for v in s["gc"]),  # type: ignore[arg-type]
        planning_time_s=float(s["planning_time_s"]),
        duration_s=float(s["duration_s"]),
        min_clearance_m=float(s["min_clearance_m"]),
        objective=None if value is None else float(value),
    )


def write_failure(row: SceneRow, folder: Path) -> None:
    """summary.json of a scene without a plan: ``success: false``, the status and the reason.

    It replaces the previous run's whole set (no old trajectory beside the new summary); a
    folder that cannot be written is logged, the row stays as it is.
    """
    from planner.app.outputs import output_names, prepare_out_dir, release_out_dir
    from planner.app.outputs.atomic import AtomicFiles

    payload = {"success": False, "status": row.status.value, "reason": row.reason}
    try:
        prepare_out_dir(folder)
        try:
            with AtomicFiles(folder, replaces=output_names(folder)) as files:
                files.path("summary.json").write_text(json.dumps(payload, indent=2) + "\n")
                files.commit()
        finally:
            release_out_dir(folder)
    except (OSError, PlannerError) as exc:
        log.warning("%s: cannot write its summary: %s", folder, exc)
