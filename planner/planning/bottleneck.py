"""Exact bottleneck search over an (s, Ψ) grid: the path that maximises its worst margin.

On a uniform grid (s_k = k h, Ψ cells of width c) with s increasing and at most
w = floor(max_dpsi_ds h / c) cells of Ψ per step (so every grid path respects the bound), the
best worst-margin to each cell is

    V_0(i) = m(s_0, Ψ_i),   V_{k+1}(i) = min(m(s_{k+1}, Ψ_i), max_{|j - i| <= w} V_k(j)),

a dynamic programme solved exactly in O(K N w); the optimum is max_i V_K(i) and the path is
read back from the argmax of each window. Margins come from `objective.margin_values` at the
grid states inside the connectivity corridor (one batch query per configuration).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from planner.planning.connectivity import Connectivity
from planner.planning.feasibility import FeasibilityMap
from planner.planning.objective import Objective, margin_values, state_margins
from planner.planning.paths import CartesianPath
from planner.robot.ik import GC
from planner.robot.model import Robot

log = logging.getLogger(__name__)

__all__ = ["Bottleneck", "bottleneck_dp", "estimate_bottleneck", "window_max"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Bottleneck:
    """The grid optimum of one configuration.

    Attributes:
        gc: the configuration.
        value: the best worst-margin over grid paths (-inf if no grid path exists).
        s: (K+1,) grid path parameters.
        psi: (K+1,) the optimal grid path's Ψ [rad], unwrapped (empty if none).
        n_states: grid states whose margin was evaluated.
        grid_psi: (N,) Ψ cell centres [rad].
        values: (K+1, N) margin at the grid states (-inf outside the corridor or infeasible).
    """

    gc: GC
    value: float
    s: FloatArray
    psi: FloatArray
    n_states: int
    grid_psi: FloatArray
    values: FloatArray


def window_max(v: FloatArray, w: int) -> tuple[FloatArray, NDArray[np.int64]]:
    """Circular sliding maximum over i-w..i+w and the index attaining it (nearest on ties)."""
    n = v.size
    if w <= 0:
        return v.copy(), np.arange(n)
    w = min(w, n // 2)
    shifts = np.array([0, *[x for r in range(1, w + 1) for x in (r, -r)]])
    stack = np.stack([np.roll(v, -r) for r in shifts])  # stack[t, i] = v[i + shifts[t]]
    t = np.argmax(stack, axis=0)
    best = stack[t, np.arange(n)]
    return best, (np.arange(n) + shifts[t]) % n


def _grid(ds: float, dpsi: float, max_dpsi_ds: float) -> tuple[FloatArray, FloatArray, float, int]:
    """(s grid, Ψ cell centres [rad], cell width [rad], cells per s step the bound allows)."""
    k_n = max(2, math.ceil(1.0 / ds - 1e-9))
    s = np.linspace(0.0, 1.0, k_n + 1)
    n = max(8, round(2 * math.pi / dpsi))
    cell = 2 * math.pi / n
    grid = np.asarray(-math.pi + (np.arange(n) + 0.5) * cell, dtype=np.float64)
    return s, grid, cell, math.floor(max_dpsi_ds * (1.0 / k_n) / cell + 1e-9)


def bottleneck_dp(
    fmap: FeasibilityMap,
    con: Connectivity,
    objective: Objective,
    *,
    ds: float = 0.01,
    dpsi: float = math.radians(1.0),
    start_psi: float | None = None,
    joint_margin: float = 0.0,
) -> Bottleneck:
    """The exact grid optimum of the margin objective inside the corridor (module docstring).

    Args:
        fmap: the configuration's map.
        con: its connectivity (only corridor states are evaluated; must be joined).
        objective: the margin scales.
        ds: grid step in s.
        dpsi: Ψ cell width [rad].
        start_psi: fix the start (the cell nearest it), or None.
        joint_margin: as in `margin_values`.
    """
    s, grid, cell, w = _grid(ds, dpsi, con.max_dpsi_ds)
    n = grid.size
    if not con.joined:
        return Bottleneck(
            fmap.gc, -math.inf, s, np.zeros(0), 0, grid, np.full((s.size, n), -np.inf)
        )
    ss = np.repeat(s, n)
    pp = np.tile(grid, s.size)
    inside = con.in_corridor(ss, pp)
    vals = np.full(ss.size, -np.inf)
    idx = np.flatnonzero(inside)
    if idx.size:
        vals[idx] = margin_values(fmap, ss[idx], pp[idx], objective, joint_margin=joint_margin)
    m = vals.reshape(s.size, n)
    v = m[0].copy()
    if start_psi is not None:
        keep = int(np.argmin(np.abs((grid - start_psi + math.pi) % (2 * math.pi) - math.pi)))
        v[np.arange(n) != keep] = -np.inf
    parent = np.zeros((s.size, n), dtype=np.int64)
    for k in range(1, s.size):
        best, arg = window_max(v, w)
        v = np.minimum(m[k], best)
        parent[k] = arg
    end = int(np.argmax(v))
    value = float(v[end])
    if not math.isfinite(value):
        return Bottleneck(fmap.gc, -math.inf, s, np.zeros(0), int(idx.size), grid, m)
    cells = np.zeros(s.size, dtype=np.int64)
    cells[-1] = end
    for k in range(s.size - 1, 0, -1):
        cells[k - 1] = parent[k, cells[k]]
    steps = (np.diff(cells) + n // 2) % n - n // 2  # shortest step in cells (|step| <= w)
    psi = grid[cells[0]] + cell * np.concatenate([[0], np.cumsum(steps)])
    log.info("bottleneck gc %s: value %.4f (%d states)", tuple(fmap.gc), value, idx.size)
    return Bottleneck(fmap.gc, value, s, psi, int(idx.size), grid, m)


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
    (one batch IK and one batch clearance query), so a narrow gap between grid states can be
    missed and the estimate is neither a lower nor an upper bound of `bottleneck_dp`'s value; it
    only ranks configurations (`planner.planning.follow`).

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
    m = m.reshape(s.size, n)
    v = m[0].copy()
    if start_psi is not None:
        keep = int(np.argmin(np.abs((grid - start_psi + math.pi) % (2 * math.pi) - math.pi)))
        v[np.arange(n) != keep] = -np.inf
    for k in range(1, s.size):
        v = np.minimum(m[k], window_max(v, w)[0])
    return float(v.max())
