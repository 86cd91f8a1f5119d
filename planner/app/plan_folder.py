"""Plan one scene into one output folder: what `planner plan --out` and each batch scene do."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from planner.errors import NoPlanError

if TYPE_CHECKING:
    from planner.app.pipeline import PlanResult
    from planner.app.scene import Scene

__all__ = ["FolderOptions", "plan_into_folder"]


@dataclass(frozen=True)
class FolderOptions:
    """What to write and how to plan, the same for `plan` and every scene of `batch`.

    Attributes:
        plots: write the PNG plots (feasibility map, joints).
        view: write the 3-D view (scene.html).
        seed: planner seed, or None for the scene's own ``planner.seed``.
        objective: ``planner.objective.type`` to use instead of the scene's, or None.
        bag: write the ROS 2 bag (trajectory_bag/) and trajectory.yaml.
    """

    plots: bool = True
    view: bool = True
    seed: int | None = None
    objective: str | None = None
    bag: bool = True


def plan_into_folder(
    scene: Scene,
    out_dir: Path | None,
    options: FolderOptions,
    *,
    progress: Any = None,
    robot: Any = None,
    collision: Any = None,
) -> PlanResult:
    """Plan ``scene`` and write its outputs into ``out_dir`` (already prepared), if given.

    A plan writes trajectory.csv, summary.json, the plots and the view; a refusal
    (`NoPlanError`) writes its summary (``success: false``, the reason, where it fails) with
    the failure's map and the 3-D view at the blocking pose, never a trajectory, and is raised
    again.

    Args:
        scene: the loaded scene.
        out_dir: the output folder (`planner.app.outputs.prepare_out_dir` done), or None to
            write nothing.
        options: plots, view, seed and objective.
        progress: callback (stage label, fraction) for long stages.
        robot, collision: models already built for this scene (a batch worker's cache).

    Raises:
        NoPlanError: no plan (its outputs written).
        PlannerError: bad input.
    """
    from planner.app.pipeline import plan_scene, with_objective_type

    scene = with_objective_type(scene, options.objective)
    try:
        return plan_scene(
            scene,
            out_dir=out_dir,
            plots=options.plots,
            view=options.view,
            bag=options.bag,
            progress=progress,
            robot=robot,
            collision=collision,
            seed=options.seed,
        )
    except NoPlanError as exc:
        if out_dir is not None:
            from planner.app.outputs.failed import write_failure

            write_failure(exc, out_dir, plots=options.plots, view=options.view, scene=scene)
        raise
