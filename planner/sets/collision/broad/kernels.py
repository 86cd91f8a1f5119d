"""Compiled broad phase: per joint vector, whether bounding balls clear every pair by far.

Per configuration (`decided_rows`): the chain's joint frames (`chain_kernels.frames_into`), the
world centres of every robot ball, then per obstacle pair the exact distance from each ball's
centre to the obstacle's primitive less the ball's radius, and per self pair the exact signed
distance from each ball's centre of one geometry to the other geometry's shape (sphere,
cylinder, capsule or box: `cloud.shape_params`, a cone as its cylinder, other shapes as their
local box) less the ball's radius, and, if that does not decide it, the same the other way
round. Each is a lower bound of the pair's
distance (the balls contain the robot geometry, the primitive contains the obstacle piece:
`broad.spheres`); a configuration is decided when every bound exceeds its pair's need.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from planner.core.types import FloatArray
from planner.sets.collision.chain_kernels import frames_into

IntArray = NDArray[np.int64]

#: Obstacle primitive kinds (`spheres.obstacle_primitive`).
SPHERE, CAPSULE, BOX, AABB = 0, 1, 2, 3
#: Robot shape kinds (as `cloud.kernels`: `cloud.shape_params`).
SHAPE_SPHERE, SHAPE_CYLINDER, SHAPE_CAPSULE, SHAPE_BOX = 0, 1, 2, 3


@njit(cache=True, inline="always")
def shape_distance(kind: int, d: FloatArray, v0: float, v1: float,
                   v2: float) -> float:  # pragma: no cover - compiled  # fmt: skip
    """Signed distance [m] of a point v (shape frame) to a robot shape (negative inside):
    dims d = (radius, half length, half x, half y, half z)."""
    if kind == SHAPE_SPHERE:
        return math.sqrt(v0 * v0 + v1 * v1 + v2 * v2) - d[0]
    if kind == SHAPE_CAPSULE:
        z = min(max(v2, -d[1]), d[1])
        return math.sqrt(v0 * v0 + v1 * v1 + (v2 - z) * (v2 - z)) - d[0]
    if kind == SHAPE_CYLINDER:
        dr, dz = math.sqrt(v0 * v0 + v1 * v1) - d[0], abs(v2) - d[1]
        if dr <= 0.0 and dz <= 0.0:
            return max(dr, dz)
        dr, dz = max(dr, 0.0), max(dz, 0.0)
        return math.sqrt(dr * dr + dz * dz)
    dx, dy, dz = abs(v0) - d[2], abs(v1) - d[3], abs(v2) - d[4]
    if dx <= 0.0 and dy <= 0.0 and dz <= 0.0:
        return max(dx, max(dy, dz))
    dx, dy, dz = max(dx, 0.0), max(dy, 0.0), max(dz, 0.0)
    return math.sqrt(dx * dx + dy * dy + dz * dz)


@njit(cache=True, inline="always")
def lower_distance(kind: int, par: FloatArray, x: float, y: float,
                   z: float) -> float:  # pragma: no cover - compiled  # fmt: skip
    """Distance [m] from the point (x, y, z) to a primitive (0 inside; a sphere's is signed).

    par: SPHERE centre, radius; CAPSULE end a, end b, radius; BOX rotation (row-major 9),
    centre, half sides; AABB low, high.
    """
    if kind == SPHERE:
        dx, dy, dz = x - par[0], y - par[1], z - par[2]
        return math.sqrt(dx * dx + dy * dy + dz * dz) - par[3]
    if kind == CAPSULE:
        ux, uy, uz = par[3] - par[0], par[4] - par[1], par[5] - par[2]
        wx, wy, wz = x - par[0], y - par[1], z - par[2]
        uu = ux * ux + uy * uy + uz * uz
        s = 0.0 if uu <= 0.0 else min(max((wx * ux + wy * uy + wz * uz) / uu, 0.0), 1.0)
        dx, dy, dz = wx - s * ux, wy - s * uy, wz - s * uz
        return math.sqrt(dx * dx + dy * dy + dz * dz) - par[6]
    s = 0.0
    if kind == BOX:
        wx, wy, wz = x - par[9], y - par[10], z - par[11]
        for a in range(3):  # v = R^T w
            v = par[a] * wx + par[3 + a] * wy + par[6 + a] * wz
            e = max(abs(v) - par[12 + a], 0.0)
            s += e * e
        return math.sqrt(s)
    for a, c in ((0, x), (1, y), (2, z)):
        e = max(par[a] - c, max(c - par[3 + a], 0.0))
        s += e * e
    return math.sqrt(s)


@njit(cache=True)
def _obstacle_clear(C: FloatArray, radius: FloatArray, first: int, count: int, kind: int,
                    par: FloatArray, need: float) -> bool:  # pragma: no cover  # fmt: skip
    """Whether balls first.. of C clear the primitive (kind, par) by more than need."""
    for i in range(first, first + count):
        if lower_distance(kind, par, C[i, 0], C[i, 1], C[i, 2]) - radius[i] <= need:
            return False
    return True


@njit(cache=True)
def _balls_clear(C: FloatArray, radius: FloatArray, first: int, count: int, X: FloatArray,
                 kind: int, dims: FloatArray, need: float) -> bool:  # pragma: no cover  # fmt: skip
    """Whether balls first.. of C clear the shape placed at X (3, 4) by more than need."""
    for i in range(first, first + count):
        w0, w1, w2 = C[i, 0] - X[0, 3], C[i, 1] - X[1, 3], C[i, 2] - X[2, 3]
        v0 = X[0, 0] * w0 + X[1, 0] * w1 + X[2, 0] * w2
        v1 = X[0, 1] * w0 + X[1, 1] * w1 + X[2, 1] * w2
        v2 = X[0, 2] * w0 + X[1, 2] * w1 + X[2, 2] * w2
        if shape_distance(kind, dims, v0, v1, v2) - radius[i] <= need:
            return False
    return True


@njit(cache=True)
def decided_rows(
    base: FloatArray,
    placements: FloatArray,
    axes: FloatArray,
    q: FloatArray,
    ball_joint: IntArray,
    ball_local: FloatArray,
    ball_radius: FloatArray,
    geo_first: IntArray,
    geo_count: IntArray,
    geo_joint: IntArray,
    geo_local: FloatArray,
    geo_kind: IntArray,
    geo_dims: FloatArray,
    geo_rho: FloatArray,
    obs_kind: IntArray,
    obs_par: FloatArray,
    pair_a: IntArray,
    pair_b: IntArray,
    n_obstacle_pairs: int,
    need_obstacle: float,
    need_self: float,
) -> NDArray[np.bool_]:  # pragma: no cover - compiled
    """(N,) per joint vector of q (N, 7) [rad], whether every pair's lower bound exceeds its
    need [m] (obstacle pairs ``need_obstacle``, self pairs ``need_self``).

    Args:
        base, placements, axes: the chain (`chain.Chain`).
        ball_joint, ball_local, ball_radius: per ball, its joint frame 0..7, centre (3,) in it,
            radius; balls of geometry g are ``geo_first[g] .. + geo_count[g]``.
        geo_joint, geo_local, geo_kind, geo_dims: per robot geometry, its joint frame, the
            placement (4, 4) of its shape's centre in it, its kind and dims (5,), and the
            radius of a ball about that centre containing the shape (tried first: one bound
            per pair, the balls only where it does not decide).
        obs_kind, obs_par: per obstacle primitive, its kind and params (15,).
        pair_a, pair_b: the pairs; the first ``n_obstacle_pairs`` are (geometry, primitive),
            the others (geometry, geometry).
    """
    n = q.shape[0]
    out = np.zeros(n, dtype=np.bool_)
    F = np.empty((8, 3, 4))
    nb = ball_joint.size
    C = np.empty((nb, 3))
    G = geo_joint.size
    X = np.empty((G, 3, 4))
    for m in range(n):
        frames_into(base, placements, axes, q[m], F)
        for g in range(G):
            T = F[geo_joint[g]]
            L = geo_local[g]
            for a in range(3):
                for b in range(4):
                    X[g, a, b] = T[a, 0] * L[0, b] + T[a, 1] * L[1, b] + T[a, 2] * L[2, b]
                X[g, a, 3] += T[a, 3]
        for i in range(nb):
            T = F[ball_joint[i]]
            L = ball_local[i]
            for a in range(3):
                C[i, a] = T[a, 0] * L[0] + T[a, 1] * L[1] + T[a, 2] * L[2] + T[a, 3]
        ok = True
        for p in range(pair_a.size):
            g = pair_a[p]
            if p < n_obstacle_pairs:
                o = pair_b[p]
                x, y, z = X[g, 0, 3], X[g, 1, 3], X[g, 2, 3]
                if lower_distance(obs_kind[o], obs_par[o], x, y, z) - geo_rho[g] > need_obstacle:
                    continue
                ok = _obstacle_clear(C, ball_radius, geo_first[g], geo_count[g], obs_kind[o],
                                     obs_par[o], need_obstacle)  # fmt: skip
            else:
                h = pair_b[p]
                s = 0.0
                for a in range(3):
                    s += (X[g, a, 3] - X[h, a, 3]) * (X[g, a, 3] - X[h, a, 3])
                if math.sqrt(s) - geo_rho[g] - geo_rho[h] > need_self:
                    continue
                ok = _balls_clear(C, ball_radius, geo_first[g], geo_count[g], X[h], geo_kind[h],
                                  geo_dims[h], need_self) or _balls_clear(
                    C, ball_radius, geo_first[h], geo_count[h], X[g], geo_kind[g],
                    geo_dims[g], need_self)  # fmt: skip
            if not ok:
                break
        out[m] = ok
    return out
