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

#: Columns of trajectory.csv: time [s], path parameter, arm angle [rad], joints [rad], their
#: velocities [rad/s] and accelerations [rad/s^2].
CSV_HEADER: tuple[str, ...] = (
    "t",
    "s",
    "psi",
    *(f"q{i}" for i in range(1, 8)),
    *(f"dq{i}" for i in range(1, 8)),
    *(f"ddq{i}" for i in range(1, 8)),
)


def write_outputs(result: PlanResult, out: Path, *, plots: bool = True) -> None:
    """Write trajectory.csv, summary.json and the PNG plots into ``out`` (created if missing).

    The written paths are recorded in ``result.files`` by kind (``trajectory``, ``summary``,
    ``feasibility_map``, ``joints``).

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
    with csv_path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(CSV_HEADER)
        w.writerows([[f"{v:.9g}" for v in row] for row in rows])
    result.files["trajectory"] = str(csv_path)
    if plots:
        from planner.app.plots import plot_feasibility_map, plot_joints

        fm = out / "feasibility_map.png"
        plot_feasibility_map(
            result.fmap, fm, psi_path=result.psi_path, margin=getattr(result, "margin_grid", None)
        )
        result.files["feasibility_map"] = str(fm)
        jp = out / "joints.png"
        plot_joints(result.trajectory, result.robot, jp)
        result.files["joints"] = str(jp)
    summary_path = out / "summary.json"
    result.files["summary"] = str(summary_path)
    summary_path.write_text(json.dumps(result.summary(), indent=2) + "\n")
