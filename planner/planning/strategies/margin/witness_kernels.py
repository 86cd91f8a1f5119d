"""Compiled kernel of the witness bound: `tighten` lowers the upper bounds of unevaluated grid
states next to evaluated ones by the distance of the evaluated states' witness points
(planner.planning.strategies.margin.witness), their joint frames from
`sets.collision.chain_kernels`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from planner.core.types import FloatArray
from planner.sets.collision.chain_kernels import frames_into

IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]


@njit(cache=True)
def tighten(
    q: FloatArray,
    vals: FloatArray,
    done: BoolArray,
    ev_rows: IntArray,
    ev_cells: IntArray,
    joint: IntArray,
    local: FloatArray,
    obstacle: FloatArray,
    reach_rows: int,
    reach_cells: int,
    margin: float,
    scale: float,
    slack: float,
    cache: FloatArray,
    cached: BoolArray,
    base: FloatArray,
    placements: FloatArray,
    axes: FloatArray,
) -> int:  # pragma: no cover - compiled
    """Lower the bounds of the unevaluated states around evaluated ones by their witnesses.

    For evaluated state e (row ev_rows[e], cell ev_cells[e]) with a witness (joint[e] >= 0:
    the robot point local[e] fixed in that joint frame, the obstacle point obstacle[e], world
    frame), every state (k, i) with |k - row| <= reach_rows and circular |i - cell| <=
    reach_cells that is not `done` has obstacle clearance at most d = |T_joint(q_ki) local -
    obstacle| (+ slack), so its margin is at most (d - margin) / scale: vals is lowered to
    that; below the required clearance (d < margin) the state is infeasible: -inf, done.

    Args:
        q: (K * N, 7) joint angles of the grid states, row-major (NaN rows are `done`).
        vals, done: (K, N) upper bounds and which of them are exact (updated in place).
        ev_rows, ev_cells, joint, local, obstacle: (E,), (E,), (E,), (E, 3), (E, 3).
        reach_rows, reach_cells: the neighbourhood.
        margin: required obstacle clearance [m]; scale: clearance per unit margin [m].
        slack: added to every distance [m] (rounding and the distance query's tolerance).
        cache, cached: (K * N, 8, 3, 4) joint frames of the grid states and which are set.
        base, placements, axes: the chain (`sets.collision.chain.Chain`).

    Returns:
        The number of states whose bound was lowered.
    """
    k_n, n = vals.shape
    lowered = 0
    for e in range(ev_rows.size):
        j = joint[e]
        if j < 0:
            continue
        r0, c0 = ev_rows[e], ev_cells[e]
        lx, ly, lz = local[e, 0], local[e, 1], local[e, 2]
        ox, oy, oz = obstacle[e, 0], obstacle[e, 1], obstacle[e, 2]
        k_lo, k_hi = max(0, r0 - reach_rows), min(k_n, r0 + reach_rows + 1)
        span = min(reach_cells, (n - 1) // 2)
        for k in range(k_lo, k_hi):
            for dc in range(-span, span + 1):
                i = (c0 + dc) % n
                if done[k, i]:
                    continue
                st = k * n + i
                if not cached[st]:
                    frames_into(base, placements, axes, q[st], cache[st])
                    cached[st] = True
                F = cache[st, j]
                x = F[0, 0] * lx + F[0, 1] * ly + F[0, 2] * lz + F[0, 3] - ox
                y = F[1, 0] * lx + F[1, 1] * ly + F[1, 2] * lz + F[1, 3] - oy
                z = F[2, 0] * lx + F[2, 1] * ly + F[2, 2] * lz + F[2, 3] - oz
                d = math.sqrt(x * x + y * y + z * z) + slack
                if d < margin:
                    vals[k, i] = -np.inf
                    done[k, i] = True
                    lowered += 1
                else:
                    ub = (d - margin) / scale
                    if ub < vals[k, i]:
                        vals[k, i] = ub
                        lowered += 1
    return lowered
