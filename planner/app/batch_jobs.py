"""The worker side of `planner batch`: plan one scene into its folder, models cached per worker."""

from __future__ import annotations

import enum
import hashlib
import json
import logging
import pickle
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from planner.errors import NoPlanError, PlannerError

log = logging.getLogger(__name__)

__all__ = ["SceneJob", "SceneRow", "Status", "init_worker", "models_for", "plan_job"]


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
    """

    index: int
    scene: str
    path: str
    out_dir: str
    seed: int | None = None
    plots: bool = True


@dataclass(frozen=True)
class SceneRow:
    """One row of results.csv.

    Attributes:
        scene: the scene file as given.
        folder: its output folder's name under the batch folder.
        status: what became of it.
        gc: the configuration planned, or None.
        planning_time_s, duration_s, min_clearance_m: as in `plan`'s summary [s, s, m].
        objective: the plan's objective value, when the planner reports one.
        reason: why there is no plan ("" when planned).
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

    @property
    def success(self) -> bool:
        """True if the scene was planned."""
        return self.status is Status.PLANNED

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready mapping (status as its text, gc as a list)."""
        d = asdict(self)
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
    """Plan one scene into ``job.out_dir`` (the usual `plan` outputs); never raises for a scene.

    A scene without a plan gets a summary.json with ``success: false`` and the reason.
    """
    from planner.app.pipeline import plan_scene
    from planner.app.scene import load_scene

    folder = Path(job.out_dir)
    try:
        scene = load_scene(job.path)
        robot, collision = models_for(scene)
        result = plan_scene(
            scene,
            out_dir=folder,
            plots=job.plots,
            robot=robot,
            collision=collision,
            seed=job.seed,
        )
    except PlannerError as exc:
        status = Status.NO_PLAN if isinstance(exc, NoPlanError) or exc.exit_code == 3 else None
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        row = SceneRow(job.scene, folder.name, status or Status.BAD_INPUT, reason=reason)
        write_failure(row, folder)
        return row
    s = result.summary()
    objective = s.get("objective")
    return SceneRow(
        scene=job.scene,
        folder=folder.name,
        status=Status.PLANNED,
        gc=tuple(int(v) for v in s["gc"]),  # type: ignore[arg-type]
        planning_time_s=float(s["planning_time_s"]),
        duration_s=float(s["duration_s"]),
        min_clearance_m=float(s["min_clearance_m"]),
        objective=float(objective["value"]) if isinstance(objective, dict) else None,
    )


def write_failure(row: SceneRow, folder: Path) -> None:
    """summary.json of a scene without a plan: ``success: false``, the status and the reason."""
    folder.mkdir(parents=True, exist_ok=True)
    payload = {"success": False, "status": row.status.value, "reason": row.reason}
    (folder / "summary.json").write_text(json.dumps(payload, indent=2) + "\n")
