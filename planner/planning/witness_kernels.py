"""Compiled kernels of the witness bound: joint frames of a 7-R chain and the grid tightening.

`chain_frames` is the forward kinematics of the reduced Pinocchio model (joint j placed in joint
j-1's frame, then rotated about its axis), world frames of joints 0 (root) .. 7. `tighten`
lowers the upper bounds of unevaluated grid states next to evaluated ones by the distance of
the evaluated states' witness points (planner.planning.witness).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]


@njit(cache=True)
def _frames_into(
    base: FloatArray, placements: FloatArray, axes: FloatArray, q: FloatArray, out: FloatArray
) -> None:  # pragma: no cover - compiled
    """World frames (8, 3, 4) of joints 0..7 at joint angles q (7,) into out."""
    R = np.empty((3, 3))
    M = np.empty((3, 3))
    p = np.empty(3)
    for a in range(3):
        p[a] = base[a, 3]
        for b in range(3):
            R[a, b] = base[a, b]
            out[0, a, b] = base[a, b]
        out[0, a, 3] = base[a, 3]
    for j in range(7):
        P = placements[j]
        for a in range(3):
            p[a] += R[a, 0] * P[0, 3] + R[a, 1] * P[1, 3] + R[a, 2] * P[2, 3]
        x, y, z = axes[j, 0], axes[j, 1], axes[j, 2]
        s, c = math.sin(q[j]), math.cos(q[j])
        t = 1.0 - c
        # Rodrigues: rotation about the unit axis (x, y, z) by q_j
        r00, r01, r02 = c + t * x * x, t * x * y - s * z, t * x * z + s * y
        r10, r11, r12 = t * x * y + s * z, c + t * y * y, t * y * z - s * x
        r20, r21, r22 = t * x * z - s * y, t * y * z + s * x, c + t * z * z
        for a in range(3):  # M = P_rot @ rot
            u, v, w = P[a, 0], P[a, 1], P[a, 2]
            M[a, 0] = u * r00 + v * r10 + w * r20
            M[a, 1] = u * r01 + v * r11 + w * r21
            M[a, 2] = u * r02 + v * r12 + w * r22
        for a in range(3):  # R = R @ M
            u, v, w = R[a, 0], R[a, 1], R[a, 2]
            for b in range(3):
                out[j + 1, a, b] = u * M[0, b] + v * M[1, b] + w * M[2, b]
        for a in range(3):
            for b in range(3):
                R[a, b] = out[j + 1, a, b]
            out[j + 1, a, 3] = p[a]


@njit(cache=True)
def chain_frames(
    base: FloatArray, placements: FloatArray, axes: FloatArray, q: FloatArray
) -> FloatArray:  # pragma: no cover - compiled
    """World frames (M, 8, 3, 4) of joints 0..7 (rotation | translation) at q (M, 7) [rad]."""
    out = np.empty((q.shape[0], 8, 3, 4))
    for m in range(q.shape[0]):
        _frames_into(base, placements, axes, q[m], out[m])
    return out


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
        base, placements, axes: the chain (`chain_frames`).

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
                    _frames_into(base, placements, axes, q[st], cache[st])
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
