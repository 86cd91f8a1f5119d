"""Plan outputs in a folder: trajectory.csv (DESIGN.md header), summary.json and PNG plots."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from planner.app.pipeline import PlanResult

__all__ = ["CSV_HEADER", "write_outputs"]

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


def write_outputs(result: PlanResult, out: Path, *, plots: bool = True) -> None:
    """Write trajectory.csv, summary.json and the PNG plots into ``out`` (created if missing).

    The written paths are recorded in ``result.files`` by kind (``trajectory``, ``summary``,
    ``feasibility_map`` (the first path's; ``feasibility_map_K`` for a later path of segment K;
    none for a task without paths), ``joints``).

    Args:
        result: the plan.
        out: output folder.
        plots: also draw the PNG plots (imports matplotlib).
    """
    out.mkdir(parents=True, exist_ok=True)
    traj = result.trajectory
    csv_path = out / "trajectory.csv"
    psi = result.psi_wrapped()
    rows = np.column_stack([traj.t, traj.s, psi, traj.q, traj.dq, traj.ddq])
    segment = result.segment
    with csv_path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(CSV_HEADER)
        w.writerows(
            [[f"{v:.9g}" for v in row] + [int(k)] for row, k in zip(rows, segment, strict=True)]
        )
    result.files["trajectory"] = str(csv_path)
    if plots:
        from planner.app.plots import plot_feasibility_map, plot_joints

        paths = [p for p in result.task.pieces if p.kind == "path"]
        for i, piece in enumerate(paths):
            # the first path's map keeps the DESIGN.md name; later paths' carry the segment
            suffix = "" if i == 0 else f"_{piece.segment}"
            fm = out / f"feasibility_map{suffix}.png"
            plot_feasibility_map(piece.follow.fmap, fm, psi_path=piece.follow.psi_path)
            result.files[f"feasibility_map{suffix}"] = str(fm)
        jp = out / "joints.png"
        bounds = result.segment_bounds() if len(result.segment_names) > 1 else None
        plot_joints(result.trajectory, result.robot, jp, segments=bounds,
                    names=result.segment_names)  # fmt: skip
        result.files["joints"] = str(jp)
    summary_path = out / "summary.json"
    result.files["summary"] = str(summary_path)
    summary_path.write_text(json.dumps(result.summary(), indent=2) + "\n")
