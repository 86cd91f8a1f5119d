"""Compiled forward kinematics of a 7-R chain: joint frames and robot geometry placements.

The chain is Pinocchio's reduced model written out (planner.sets.collision.chain): joint j
placed in joint j-1's frame, then rotated about its unit axis; frames are world frames of
joints 0 (root, the base placement) .. 7, stored (3, 4): rotation | translation.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from planner.core.types import FloatArray

IntArray = NDArray[np.int64]


@njit(cache=True)
def frames_into(
    base: FloatArray, placements: FloatArray, axes: FloatArray, q: FloatArray, out: FloatArray
) -> None:  # pragma: no cover - compiled
    """World frames (8, 3, 4) of joints 0..7 at joint angles q (7,) [rad] into out."""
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
def chain_placements(
    base: FloatArray,
    placements: FloatArray,
    axes: FloatArray,
    q: FloatArray,
    joint: IntArray,
    local: FloatArray,
) -> tuple[FloatArray, FloatArray]:  # pragma: no cover - compiled
    """Joint frames (M, 8, 3, 4) and world placements (M, G, 4, 4) of geometries fixed at
    local (G, 4, 4) in the frames of joints joint (G,), at joint angles q (M, 7) [rad]."""
    m_n, g_n = q.shape[0], joint.size
    F = np.empty((m_n, 8, 3, 4))
    X = np.zeros((m_n, g_n, 4, 4))
    for m in range(m_n):
        frames_into(base, placements, axes, q[m], F[m])
        for g in range(g_n):
            T = F[m, joint[g]]
            L = local[g]
            for a in range(3):
                u, v, w = T[a, 0], T[a, 1], T[a, 2]
                for b in range(4):
                    X[m, g, a, b] = u * L[0, b] + v * L[1, b] + w * L[2, b]
                X[m, g, a, 3] += T[a, 3]
            X[m, g, 3, 3] = 1.0
    return F, X
