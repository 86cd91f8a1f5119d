"""Plan outputs in a folder: trajectory.csv (docs/outputs.md), summary.json, PNG plots, ROS 2.

trajectory.csv writes every number in its shortest exact form (it reads back to the same
float), so that its jerk and the ROS 2 bag's values are those of the plan.

The files are one set (:mod:`planner.app.outputs.atomic`): written under temporary names and swapped
for the previous run's set at the end, ``summary.json`` last; a run that fails or is
interrupted leaves the previous set as it was, never a mix. :func:`prepare_out_dir` (the CLI
calls it before planning) checks and locks the folder; :func:`release_out_dir` unlocks it.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import TYPE_CHECKING

from planner.app.outputs.atomic import AtomicFiles, prepare_folder, release_folder
from planner.errors import OutputError

if TYPE_CHECKING:
    from planner.app.result import PlanResult

__all__ = [
    "CSV_HEADER",
    "OUTPUT_NAMES",
    "output_names",
    "prepare_out_dir",
    "release_out_dir",
    "write_outputs",
]

#: Columns of trajectory.csv: time [s], path parameter (progress in [0, 1] on free motions), arm
#: angle of q [rad], joints [rad], their velocities [rad/s] and accelerations [rad/s^2], the
#: 0-based index of the task segment.
CSV_HEADER: tuple[str, ...] = (
    "t",
    "s",
    "psi",
    *(f"q{i}" for i in range(1, 8)),
    *(f"dq{i}" for i in range(1, 8)),
    *(f"ddq{i}" for i in range(1, 8)),
    "segment",
)


#: Every file name a plan run writes into its output folder (the old set a run replaces).
OUTPUT_NAMES: tuple[str, ...] = (
    "trajectory.csv",
    "summary.json",
    "feasibility_map.png",
    "joints.png",
    "scene.html",
    "trajectory.yaml",
)
#: The ROS 2 bag folder a plan run writes (replaced with the old set, with its files only).
BAG_FOLDER = "trajectory_bag"


def output_names(out: Path) -> tuple[str, ...]:
    """The names of a run's set in ``out``: OUTPUT_NAMES, the bag folder and the later paths'
    maps present (``feasibility_map_K.png``), for `AtomicFiles` ``replaces``."""
    later = sorted(p.name for p in Path(out).glob("feasibility_map_*.png"))
    return (*OUTPUT_NAMES, *later, BAG_FOLDER)


def prepare_out_dir(out: Path) -> Path:
    """Create ``out``, check it is writable and lock it (`atomic.prepare_folder`).

    The previous run's files stay until the new set replaces them. Call
    :func:`release_out_dir` once done.

    Raises:
        OutputError: ``out`` cannot be created, written or locked, a file name of the set is
            a folder, or trajectory_bag/ holds files a bag does not have (exit code 2).
    """
    _check_old_bag(Path(out).expanduser().absolute() / BAG_FOLDER)
    return prepare_folder(out, (*output_names(out)[:-1], BAG_FOLDER + "/"))


def release_out_dir(out: Path) -> None:
    """Unlock a folder locked by :func:`prepare_out_dir`."""
    release_folder(out)


def _check_old_bag(bag: Path) -> None:
    """Refuse a bag folder holding files a bag does not have (the commit would remove it)."""
    try:
        if not bag.is_dir() or bag.is_symlink():
            return
        ours = ("metadata.yaml",)
        odd = [p.name for p in bag.iterdir()
               if not (p.is_file() and (p.name in ours or p.suffix == ".mcap"))]  # fmt: skip
    except OSError as exc:
        raise OutputError(f"--out: cannot read {bag}: {exc.strerror}", str(bag)) from None
    if odd:
        raise OutputError(f"--out: {bag} holds {odd[0]!r}, not a bag of a previous run", str(bag))


def write_outputs(
    result: PlanResult, out: Path, *, plots: bool = True, view: bool = False, bag: bool = True
) -> None:
    """Write trajectory.csv, summary.json, the PNG plots, the 3-D view and the ROS 2 bag.

    The new files replace the previous run's set in ``out`` together at the end (see the module
    docstring), or not at all if this raises.

    The written paths are recorded in ``result.files`` by kind (``trajectory``, ``summary``,
    ``feasibility_map`` (the first path's; ``feasibility_map_K`` for a later path of segment K;
    none for a task without paths), ``joints``).

    Args:
        result: the plan.
        out: output folder.
        plots: also draw the PNG plots (imports matplotlib).
        view: also write scene.html, the 3-D view (imports meshcat).
        bag: also write trajectory_bag/ (rosbag2, MCAP) and trajectory.yaml: the trajectory as
            one ROS 2 ``trajectory_msgs/msg/JointTrajectory`` (`planner.app.outputs.ros_bag`).
    """
    out = prepare_out_dir(out)
    try:
        _write_set(result, out, plots=plots, view=view, bag=bag)
    finally:
        release_out_dir(out)


def _write_set(result: PlanResult, out: Path, *, plots: bool, view: bool, bag: bool) -> None:
    import numpy as np  # here: importing this module must stay light (the CLI's first step)

    with AtomicFiles(out, replaces=output_names(out)) as files:
        traj = result.trajectory
        psi = result.psi_wrapped()
        rows = np.column_stack([traj.t, traj.s, psi, traj.q, traj.dq, traj.ddq])
        segment = result.segment
        with files.path("trajectory.csv").open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(CSV_HEADER)
            w.writerows(
                [
                    [repr(v) for v in row] + [int(k)]
                    for row, k in zip(rows.tolist(), segment, strict=True)
                ]
            )
        result.files["trajectory"] = str(out / "trajectory.csv")
        if plots:
            from planner.app.outputs.map_display import feasible_grid
            from planner.app.outputs.plots import plot_feasibility_map, plot_joints

            paths = [p for p in result.task.pieces if p.kind == "path"]
            for i, piece in enumerate(paths):
                # the first path's map keeps the documented name; later paths' carry the segment
                name = "feasibility_map.png" if i == 0 else f"feasibility_map_{piece.segment}.png"
                follow = piece.follow
                grid = feasible_grid(follow.fmap, result.scene, result.robot, follow.margin_grid)
                plot_feasibility_map(follow.fmap, files.path(name), psi_path=follow.psi_path,
                                     margin=follow.margin_grid, free_grid=grid)  # fmt: skip
                result.files[name.removesuffix(".png")] = str(out / name)
            bounds = result.segment_bounds() if len(result.segment_names) > 1 else None
            plot_joints(result.trajectory, result.robot, files.path("joints.png"),
                        segments=bounds, names=result.segment_names,
                        jerk_limits=result.scene.limits.jerk)  # fmt: skip
            result.files["joints"] = str(out / "joints.png")
        if bag:
            from planner.app.outputs.ros_bag import trajectory_yaml, write_bag

            names = result.robot.joint_names
            write_bag(files.directory(BAG_FOLDER), names, traj)
            files.path("trajectory.yaml").write_text(trajectory_yaml(names, traj))
            result.files["bag"] = str(out / BAG_FOLDER)
            result.files["trajectory_yaml"] = str(out / "trajectory.yaml")
        if view:
            from planner.app.outputs.view import write_view

            write_view(result, files.path("scene.html"))
            result.files["view"] = str(out / "scene.html")
        result.files["summary"] = str(out / "summary.json")
        # summary.json last: it marks a complete run.
        files.path("summary.json").write_text(json.dumps(result.summary(), indent=2) + "\n")
        files.commit()
