"""The coarse-grid estimate that ranks configurations before any exact programme runs.

`estimate_bottleneck` is the bottleneck programme (planner.planning.bottleneck) on a coarse grid
(5 deg x 5 % of s), solved exactly by the lazy programme (planner.planning.lazy_dp: the joint
term and the witness bounds as upper bounds, the clearance asked only where the optimum needs
it; the same value as every margin evaluated): it ranks configurations and is no bound of the
fine grid's optimum (a narrow obstacle between coarse states is missed).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from planner.planning.bottleneck import _grid, _programme
from planner.planning.objective import Objective
from planner.planning.paths import CartesianPath
from planner.robot.ik import GC
from planner.robot.model import Robot

__all__ = ["COARSE_REACH", "estimate_bottleneck"]

FloatArray = NDArray[np.float64]

#: Rows and Ψ cells either side each witness bound reaches on the coarse grid.
COARSE_REACH = (2, 5)


def estimate_bottleneck(
    robot: Robot,
    collision: object,
    path: CartesianPath,
    gc: GC,
    objective: Objective,
    max_dpsi_ds: float,
    *,
    ds: float = 0.05,
    dpsi: float = math.radians(5.0),
    start_psi: float | None = None,
    joint_margin: float = 0.0,
) -> float:
    """A cheap estimate of a configuration's optimum: the same programme on a coarse grid.

    No feasibility map and no certified sets: the margin is evaluated at the grid states only
    (lazily, `COARSE_REACH`; the same value as all of them), so a narrow gap between grid
    states can be missed and the estimate is neither a lower nor an upper bound of
    `bottleneck_dp`'s value; it only ranks configurations (`planner.planning.follow`).

    Args:
        robot: the arm with the hard limits (URDF limits less joint_margin).
        collision: the collision model, or None.
        path: the tool path.
        gc: the configuration.
        objective: the margin scales.
        max_dpsi_ds: the |dΨ/ds| bound [rad per unit s].
        ds: grid step in s; dpsi: Ψ cell width [rad].
        start_psi: fix the start (the cell nearest it), or None.
        joint_margin: as in `margin_values`.

    Returns:
        The best worst-margin over coarse grid paths (-inf if none).
    """
    s, grid, _, w = _grid(ds, dpsi, max_dpsi_ds)
    eligible = np.ones((s.size, grid.size), dtype=bool)
    prog = _programme(robot, collision, path, gc, objective, s, grid, w, eligible, start_psi,
                      joint_margin, reach=COARSE_REACH)  # fmt: skip
    while not prog.complete:
        prog.step()
    return float(prog.value)
