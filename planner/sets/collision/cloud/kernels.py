"""Compiled distances from one robot shape to a set of balls held in a bounding-volume tree.

The tree (`build_tree`) is a complete binary tree in heap order over the balls' centres sorted
along a Morton curve, `LEAF` centres per leaf, each node holding the axis-aligned box of its
centres. `nearest_ball` is a depth-first branch and bound: a node is skipped when the distance
from the shape's centre to its box, less the shape's bounding radius and the ball radius, is
not below the best signed distance found (the shape lies in that bounding ball, so this is a
lower bound of the signed distance of every centre in the node, inside or outside the shape).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from planner.core.types import FloatArray

#: Ball centres per leaf of the tree.
LEAF = 8
#: Shape kinds of `nearest_ball` (a cone is passed as its cylinder, which contains it).
SPHERE, CYLINDER, CAPSULE, BOX = 0, 1, 2, 3


def _spread(v: np.ndarray) -> np.ndarray:
    """Bits of 21-bit integers spread to every third bit (for Morton codes)."""
    v = v.astype(np.uint64) & np.uint64(0x1FFFFF)
    for shift, mask in ((32, 0x1F00000000FFFF), (16, 0x1F0000FF0000FF), (8, 0x100F00F00F00F00F),
                        (4, 0x10C30C30C30C30C3), (2, 0x1249249249249249)):  # fmt: skip
        v = (v | (v << np.uint64(shift))) & np.uint64(mask)
    return v


def build_tree(centres: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(sorted, padded centres (LEAF * NL, 3), node box lows (2 NL - 1, 3), highs) [m].

    NL, the number of leaves, is a power of two; the centres are padded by repeating the last
    one (a repeated ball changes no minimum).
    """
    c = np.ascontiguousarray(centres, dtype=float)
    m = c.shape[0]
    lo, hi = c.min(axis=0), c.max(axis=0)
    q = ((c - lo) / np.maximum(hi - lo, 1e-12) * (2**21 - 1)).astype(np.int64)
    one, two = np.uint64(1), np.uint64(2)
    code = _spread(q[:, 0]) | (_spread(q[:, 1]) << one) | (_spread(q[:, 2]) << two)
    c = c[np.argsort(code, kind="stable")]
    n_leaf = 1 << max(0, math.ceil(math.log2(max(1, math.ceil(m / LEAF)))))
    pad = n_leaf * LEAF - m
    if pad:
        c = np.concatenate([c, np.repeat(c[-1:], pad, axis=0)])
    node_lo = np.empty((2 * n_leaf - 1, 3))
    node_hi = np.empty((2 * n_leaf - 1, 3))
    leaves = c.reshape(n_leaf, LEAF, 3)
    node_lo[n_leaf - 1 :] = leaves.min(axis=1)
    node_hi[n_leaf - 1 :] = leaves.max(axis=1)
    width = n_leaf
    while width > 1:
        first = width - 1  # first node of this level
        parent = first - width // 2
        even, odd = slice(first, first + width, 2), slice(first + 1, first + width, 2)
        node_lo[parent:first] = np.minimum(node_lo[even], node_lo[odd])
        node_hi[parent:first] = np.maximum(node_hi[even], node_hi[odd])
        width //= 2
    return c, node_lo, node_hi


@njit(cache=True, inline="always")
def _point_sd(kind: int, v0: float, v1: float, v2: float, a: float, b: float, hx: float,
              hy: float, hz: float) -> float:  # pragma: no cover - compiled  # fmt: skip
    """Signed distance [m] of a point v (shape frame) to the shape (negative inside)."""
    if kind == SPHERE:
        return math.sqrt(v0 * v0 + v1 * v1 + v2 * v2) - a
    if kind == CAPSULE:
        z = min(max(v2, -b), b)
        return math.sqrt(v0 * v0 + v1 * v1 + (v2 - z) * (v2 - z)) - a
    if kind == CYLINDER:
        rho = math.sqrt(v0 * v0 + v1 * v1)
        dr, dz = rho - a, abs(v2) - b
        if dr <= 0.0 and dz <= 0.0:
            return max(dr, dz)
        dr, dz = max(dr, 0.0), max(dz, 0.0)
        return math.sqrt(dr * dr + dz * dz)
    dx, dy, dz = abs(v0) - hx, abs(v1) - hy, abs(v2) - hz
    if dx <= 0.0 and dy <= 0.0 and dz <= 0.0:
        return max(dx, max(dy, dz))
    dx, dy, dz = max(dx, 0.0), max(dy, 0.0), max(dz, 0.0)
    return math.sqrt(dx * dx + dy * dy + dz * dz)


@njit(cache=True)
def _search(
    pts: FloatArray,
    node_lo: FloatArray,
    node_hi: FloatArray,
    ball: float,
    R: FloatArray,
    t: FloatArray,
    kind: int,
    dims: FloatArray,
    rho: float,
    best: float,
    stop: bool,
) -> tuple[float, int]:  # pragma: no cover - compiled
    """Branch and bound below `best`; with `stop`, return at the first ball below it."""
    a, b = dims[0], dims[1]
    hx, hy, hz = dims[2], dims[3], dims[4]
    n_leaf = (node_lo.shape[0] + 1) // 2
    leaf_size = pts.shape[0] // n_leaf
    # two balls about the halves of the shape along its longest axis (radius rho2 each): a
    # tighter bound of the distance of points outside the shape, used while best > 0 (inside
    # points have a bound <= 0 either way; below 0 only the one ball bounds depths)
    ax, half, rho2 = 2, b, 0.0
    if kind == CYLINDER:
        rho2 = math.sqrt(a * a + 0.25 * b * b)
    elif kind == CAPSULE:
        rho2 = a + 0.5 * b
    elif kind == BOX:
        ax, half = (0, hx) if hx >= max(hy, hz) else ((1, hy) if hy >= hz else (2, hz))
        o1, o2 = (hy, hz) if ax == 0 else ((hx, hz) if ax == 1 else (hx, hy))
        rho2 = math.sqrt(0.25 * half * half + o1 * o1 + o2 * o2)
    two = kind != SPHERE and rho2 < rho
    c1 = np.empty(3)
    c2 = np.empty(3)
    for j in range(3):
        c1[j] = t[j] + 0.5 * half * R[j, ax]
        c2[j] = t[j] - 0.5 * half * R[j, ax]
    arg = -1
    stack = np.empty(128, dtype=np.int64)
    stack[0] = 0
    top = 1
    while top > 0:
        top -= 1
        k = stack[top]
        s = 0.0
        for j in range(3):
            x = t[j]
            y = min(max(x, node_lo[k, j]), node_hi[k, j])
            s += (x - y) * (x - y)
        lb = math.sqrt(s) - rho - ball
        if lb >= best:
            continue
        if two and best > 0.0:
            s1 = s2 = 0.0
            for j in range(3):
                y = min(max(c1[j], node_lo[k, j]), node_hi[k, j])
                s1 += (c1[j] - y) * (c1[j] - y)
                y = min(max(c2[j], node_lo[k, j]), node_hi[k, j])
                s2 += (c2[j] - y) * (c2[j] - y)
            if math.sqrt(min(s1, s2)) - rho2 - ball >= best:
                continue
        if k >= n_leaf - 1:
            first = (k - (n_leaf - 1)) * leaf_size
            for i in range(first, first + leaf_size):
                w0, w1, w2 = pts[i, 0] - t[0], pts[i, 1] - t[1], pts[i, 2] - t[2]
                v0 = R[0, 0] * w0 + R[1, 0] * w1 + R[2, 0] * w2
                v1 = R[0, 1] * w0 + R[1, 1] * w1 + R[2, 1] * w2
                v2 = R[0, 2] * w0 + R[1, 2] * w1 + R[2, 2] * w2
                d = _point_sd(kind, v0, v1, v2, a, b, hx, hy, hz) - ball
                if d < best:
                    best, arg = d, i
                    if stop:
                        return best, arg
            continue
        left, right = 2 * k + 1, 2 * k + 2
        # the nearer child (box distance from t) is visited first: pushed last
        dl = dr = 0.0
        for j in range(3):
            x = t[j]
            y = min(max(x, node_lo[left, j]), node_hi[left, j])
            dl += (x - y) * (x - y)
            y = min(max(x, node_lo[right, j]), node_hi[right, j])
            dr += (x - y) * (x - y)
        if dl <= dr:
            stack[top], stack[top + 1] = right, left
        else:
            stack[top], stack[top + 1] = left, right
        top += 2
    return best, arg


@njit(cache=True)
def nearest_ball(
    pts: FloatArray,
    node_lo: FloatArray,
    node_hi: FloatArray,
    ball: float,
    R: FloatArray,
    t: FloatArray,
    kind: int,
    dims: FloatArray,
    rho: float,
) -> tuple[float, int]:  # pragma: no cover - compiled
    """(min over balls of the shape's signed distance to the ball [m], index of that ball).

    Args:
        pts, node_lo, node_hi: the tree of `build_tree` (cloud frame).
        ball: radius of every ball [m].
        R, t: the shape's rotation (3, 3) and centre (3,) in the cloud frame.
        kind: `SPHERE`, `CYLINDER`, `CAPSULE` or `BOX`.
        dims: (radius, half length, half x, half y, half z) of the shape [m] (unused ones 0).
        rho: radius of a ball about t containing the shape [m].
    """
    return _search(pts, node_lo, node_hi, ball, R, t, kind, dims, rho, np.inf, False)


@njit(cache=True)
def rows_clear(
    pts: FloatArray,
    node_lo: FloatArray,
    node_hi: FloatArray,
    ball: float,
    R_inv: FloatArray,
    t_inv: FloatArray,
    X: FloatArray,
    geo: NDArray[np.int64],
    kind: NDArray[np.int64],
    dims: FloatArray,
    rho: FloatArray,
    off: FloatArray,
    need: float,
    rows: NDArray[np.int64],
    first_only: bool,
) -> NDArray[np.bool_]:  # pragma: no cover - compiled
    """Per row of `rows` (in order), whether every listed robot shape is more than `need` [m]
    from every ball; with `first_only`, rows after the first that is not are left True.

    Args:
        pts, node_lo, node_hi, ball: the cloud's tree and ball radius (cloud frame).
        R_inv, t_inv: the world -> cloud frame rotation (3, 3) and translation (3,).
        X: (N, G, 4, 4) world placements of the robot geometries.
        geo, kind, dims, rho, off: per checked shape, its geometry index, `nearest_ball`'s
            kind, dims (5,) and bounding radius, and its centre offset (3,) in its frame.
    """
    out = np.ones(rows.size, dtype=np.bool_)
    Rl = np.empty((3, 3))
    tl = np.empty(3)
    c = np.empty(3)
    for r in range(rows.size):
        n = rows[r]
        for p in range(geo.size):
            g = geo[p]
            for i in range(3):
                c[i] = X[n, g, i, 3]
                for j in range(3):
                    c[i] += X[n, g, i, j] * off[p, j]
            for i in range(3):
                tl[i] = t_inv[i]
                for j in range(3):
                    tl[i] += R_inv[i, j] * c[j]
                    s = 0.0
                    for m in range(3):
                        s += R_inv[i, m] * X[n, g, m, j]
                    Rl[i, j] = s
            d, _ = _search(
                pts, node_lo, node_hi, ball, Rl, tl, kind[p], dims[p], rho[p], need, True
            )
            if d < need:
                out[r] = False
                break
        if first_only and not out[r]:
            return out
    return out


@njit(cache=True)
def nearest_world(
    pts: FloatArray,
    node_lo: FloatArray,
    node_hi: FloatArray,
    ball: float,
    T_cloud: FloatArray,
    R_inv: FloatArray,
    t_inv: FloatArray,
    R: FloatArray,
    t: FloatArray,
    off: FloatArray,
    kind: int,
    dims: FloatArray,
    rho: float,
    where: FloatArray,
) -> float:  # pragma: no cover - compiled
    """`nearest_ball` of a shape at world rotation R (3, 3), translation t (3,) with its
    centre at `off` (3,) in its frame; `where` (3,) gets the nearest ball's world centre.

    Args:
        T_cloud: (4, 4) the cloud frame in the world; R_inv, t_inv: its inverse.
    """
    Rl = np.empty((3, 3))
    tl = np.empty(3)
    c = np.empty(3)
    for i in range(3):
        c[i] = t[i] + R[i, 0] * off[0] + R[i, 1] * off[1] + R[i, 2] * off[2]
    for i in range(3):
        tl[i] = t_inv[i] + R_inv[i, 0] * c[0] + R_inv[i, 1] * c[1] + R_inv[i, 2] * c[2]
        for j in range(3):
            Rl[i, j] = R_inv[i, 0] * R[0, j] + R_inv[i, 1] * R[1, j] + R_inv[i, 2] * R[2, j]
    d, k = _search(pts, node_lo, node_hi, ball, Rl, tl, kind, dims, rho, np.inf, False)
    for i in range(3):
        where[i] = T_cloud[i, 3]
        for j in range(3):
            where[i] += T_cloud[i, j] * pts[k, j]
    return d
