"""The coarse-grid estimate that ranks configurations before any exact programme runs.

`estimate_bottleneck` is the bottleneck programme (planner.planning.bottleneck) on a coarse grid
(5 deg x 5 % of s) with every margin evaluated in one batch: it ranks configurations and is no
bound (a narrow obstacle between coarse states is missed).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from planner.planning.bottleneck import _grid, start_cell
from planner.planning.lazy_dp import dp_solve
from planner.planning.objective import Objective, state_margins
from planner.planning.paths import CartesianPath
from planner.robot.ik import GC
from planner.robot.model import Robot

__all__ = ["estimate_bottleneck"]

FloatArray = NDArray[np.float64]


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
    (one batch: on a grid this coarse that beats the lazy rounds), so a narrow gap between
    grid states can be missed and the estimate is neither a lower nor an upper bound of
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
    n = grid.size
    poses = path.pose(np.repeat(s, n))
    q = robot.ik_batch(poses, np.tile(grid, s.size), gc, on_unreachable="nan")
    m = state_margins(robot, collision, q, objective, joint_margin=joint_margin)
    start = start_cell(grid, start_psi)
    value, _ = dp_solve(m.reshape(s.size, n), w, start)
    return float(value)
