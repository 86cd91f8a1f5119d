"""Batched distances over joint vectors: clearance results, bounding-volume bounds, exact minima.

Robot geometries are bounded by balls about their local origins, obstacle pieces by world
axis-aligned boxes; the exact minimum over pairs visits pairs in order of that lower bound and
stops once no remaining bound is below the best distance found (`minima`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner.core.types import FloatArray
from planner.errors import InputError
from planner.sets.collision.pairs import Pair
from planner.sets.collision.world import query

if TYPE_CHECKING:
    from planner.sets.collision.tables import CollisionData

#: Index tables of `bounds`: (obstacle columns, ...) and (self columns, ...), None if absent.
BoundTables = tuple[Any, Any]


class Clearance(NamedTuple):
    """Minimum signed distances at a batch of configurations.

    Attributes:
        psi: (N,) arm angles [rad] (None for `CollisionModel.clearance_q`).
        distance: (N,) minimum signed distance over all checked pairs [m] (negative:
            penetration); +inf when no pair is checked.
        pair: per configuration, the names (link or obstacle) of the pair attaining it.
        obstacle_distance: (N,) minimum over robot-obstacle pairs [m] (+inf if none).
        self_distance: (N,) minimum over checked self pairs [m] (+inf if none).
        free: (N,) obstacle_distance >= margin and self_distance >= self_margin.
        pair_index: (N,) index into `CollisionModel.pairs` of the attaining pair (-1 if none).
        n_queries: coal distance queries this call made.
    """

    psi: FloatArray | None
    distance: FloatArray
    pair: tuple[tuple[str, str], ...]
    obstacle_distance: FloatArray
    self_distance: FloatArray
    free: NDArray[np.bool_]
    pair_index: NDArray[np.int64]
    n_queries: int = 0


def bound_tables(
    pairs: Sequence[Pair],
    ids: Sequence[int],
    n_geometries: int,
    radius: FloatArray,
    aabb_lo: FloatArray,
    aabb_hi: FloatArray,
) -> BoundTables:
    """Index tables of `bounds` for the pairs ids (columns in that order).

    Args:
        pairs: every checked pair; ids: the ones to bound.
        n_geometries: G, the number of robot geometries (obstacle piece k is object G + k).
        radius: (G,) bounding radii of the robot geometries [m].
        aabb_lo, aabb_hi: (P, 3) world boxes of the obstacle pieces [m].
    """
    G = n_geometries
    sp = [pairs[i] for i in ids]
    pa = np.array([p.a for p in sp], dtype=np.int64)
    pb = np.array([p.b for p in sp], dtype=np.int64)
    obs = np.array([p.kind == "obstacle" for p in sp], dtype=bool)
    t_obs = t_self = None
    if obs.any():
        part = pb[obs] - G
        t_obs = (
            np.flatnonzero(obs),
            pa[obs],
            aabb_lo[part],
            aabb_hi[part],
            radius[pa[obs]],
        )
    if (~obs).any():
        a, b = pa[~obs], pb[~obs]
        t_self = (np.flatnonzero(~obs), a, b, radius[a] + radius[b])
    return t_obs, t_self


def bounds(C: FloatArray, tables: BoundTables, n: int) -> FloatArray:
    """Lower bounds (M, n) on pair distances [m] from geometry origins C (M, G, 3), world frame.

    Only positive values are bounds: where the bounding volumes overlap (value <= 0) the
    signed distance can be anything below it.
    """
    out = np.empty((C.shape[0], n))
    t_obs, t_self = tables
    if t_obs is not None:
        cols, a, lo, hi, rad = t_obs
        ca = C[:, a]
        v = ca - np.minimum(np.maximum(ca, lo), hi)
        out[:, cols] = np.sqrt(np.einsum("mkj,mkj->mk", v, v)) - rad
    if t_self is not None:
        cols, a, b, rad = t_self
        v = C[:, a] - C[:, b]
        out[:, cols] = np.sqrt(np.einsum("mkj,mkj->mk", v, v)) - rad
    return out


#: Pairs per row turned into Python lists up front in `minima` (the rest only when reached).
_HEAD = 12


def sorted_bounds_of(X: FloatArray, tables: BoundTables, n: int) -> tuple[Any, Any]:
    """(order (M, n), bounds (M, n) sorted) of `bounds` at geometry placements X (M, G, 4, 4),
    -inf where the bounding volumes overlap (no bound): `bound_kernels.sorted_bounds`."""
    from planner.sets.collision.bound_kernels import sorted_bounds

    t_obs, t_self = tables
    z_i, z_f = np.zeros(0, dtype=np.int64), np.zeros(0)
    z_3 = np.zeros((0, 3))
    oc, oa, lo, hi, orad = t_obs if t_obs is not None else (z_i, z_i, z_3, z_3, z_f)
    sc_, sa, sb, srad = t_self if t_self is not None else (z_i, z_i, z_i, z_f)
    C = np.ascontiguousarray(X[..., :3, 3])
    return sorted_bounds(C, oc, oa, lo, hi, orad, sc_, sa, sb, srad, int(n))  # type: ignore[no-any-return]


def distances_at(model: CollisionData, pair_ids: Sequence[int], X: FloatArray) -> list[float]:
    """Distances [m] of the pairs pair_ids, every one queried, robot geometry at X (G, 4, 4)."""
    sc = model.scratch()
    for k in range(len(model.geometries)):
        tf = sc.tfs[k]
        tf.setRotation(X[k, :3, :3])
        tf.setTranslation(X[k, :3, 3])
    surface = model.tables.surface
    return [query(sc.qargs[i], sc.req, sc.res, surface[i]) for i in pair_ids]


def minima(
    model: CollisionData,
    X: FloatArray,
    ids: Sequence[int],
    tables: BoundTables,
    seed_obs: tuple[float, int],
    seed_self: tuple[float, int],
    witness: FloatArray | None = None,
    self_below: float | None = None,
) -> tuple[FloatArray, NDArray[np.int64], FloatArray, NDArray[np.int64], int]:
    """Exact minimum distance and attaining pair of the obstacle and self pairs among ids.

    Pairs are visited in order of their bounding-volume lower bound; a pair whose bound is
    not below the best distance of its kind found so far cannot attain the minimum.

    Args:
        model: the collision model's data (`CollisionModel.data`).
        X: (N, G, 4, 4) world placements of every robot geometry.
        ids: pair indices; tables: their lower-bound tables (`bound_tables`).
        seed_obs, seed_self: (distance [m], pair index) known beforehand (inf, -1 if none).
        witness: (N, 6) output or None: per row, coal's nearest points (robot geometry's
            point, obstacle's point; world frame [m]) of the obstacle pair attaining the
            obstacle minimum; left as given (e.g. NaN) where that minimum is a seed or none.
        self_below: None for the exact self minimum; else the self pairs only decide whether
            some self distance is below this [m]: a row's self "minimum" is then the first
            self distance found below it (the row stops asking self pairs), or the seed.

    Returns:
        (obstacle minima (N,), their pairs, self minima (N,), their pairs, coal queries made).
    """
    N = X.shape[0]
    if not ids or N == 0:
        return (np.full(N, seed_obs[0]), np.full(N, seed_obs[1], dtype=np.int64),
                np.full(N, seed_self[0]), np.full(N, seed_self[1], dtype=np.int64), 0)  # fmt: skip
    order, lbs = sorted_bounds_of(X, tables, len(ids))
    P = len(ids)
    head = min(P, _HEAD)  # a row rarely needs more pairs than this: only they become lists
    order_l, lbs_l = order[:, :head].tolist(), lbs[:, :head].tolist()
    sc = model.scratch()
    tfs, qargs, req, res = sc.tfs, sc.qargs, sc.req, sc.res
    G = len(model.geometries)
    pairs, surface = model.pairs, model.tables.surface
    # per column: pair index, obstacle pair?, its robot geometries, coal arguments, surface-only
    cols = [
        (i, pairs[i].kind == "obstacle", tuple(k for k in (pairs[i].a, pairs[i].b) if k < G),
         qargs[i], surface[i])
        for i in ids
    ]  # fmt: skip
    R = np.ascontiguousarray(X[..., :3, :3])
    t = np.ascontiguousarray(X[..., :3, 3])
    so, io0 = float(seed_obs[0]), int(seed_obs[1])
    ss, js0 = float(seed_self[0]), int(seed_self[1])
    out_o, out_io, out_s, out_js = [so] * N, [io0] * N, [ss] * N, [js0] * N
    n_queries = 0
    keep = witness is not None
    exact_self = self_below is None
    below = -math.inf if self_below is None else float(self_below)
    for n in range(N):
        bo, io, bs, js = so, io0, ss, js0
        # self pairs are asked while their bound is below sl: the best self distance, or
        # (yes/no) `below` until one is found below it
        sl = bs if exact_self else (below if bs >= below else -math.inf)
        placed = 0  # bit k: geometry k placed for this row
        near = None
        Rn, tn = R[n], t[n]
        cs, ls = order_l[n], lbs_l[n]
        for part in (0, 1):
            if part:  # the row's remaining pairs (seldom reached)
                if head == P:
                    break
                cs, ls = order[n, head:].tolist(), lbs[n, head:].tolist()
            stop = False
            for c, lb in zip(cs, ls, strict=True):
                if lb >= bo and lb >= sl:
                    stop = True
                    break
                i, ob, movers, args, surf = cols[c]
                if lb >= (bo if ob else sl):
                    continue
                for k in movers:
                    if not (placed >> k) & 1:
                        tfs[k].setTransform(Rn[k], tn[k])
                        placed |= 1 << k
                d = query(args, req, res, surf)
                n_queries += 1
                if ob:
                    if d < bo:
                        bo, io = d, i
                        if keep:  # the result is cleared by the next query
                            near = (res.getNearestPoint1(), res.getNearestPoint2())
                elif d < bs and (exact_self or d < below):
                    bs, js = d, i
                    sl = bs if exact_self else -math.inf
            if stop:
                break
        out_o[n], out_io[n], out_s[n], out_js[n] = bo, io, bs, js
        if near is not None and witness is not None:
            witness[n, :3], witness[n, 3:] = near
    return (np.array(out_o, dtype=float), np.array(out_io, dtype=np.int64),
            np.array(out_s, dtype=float), np.array(out_js, dtype=np.int64), n_queries)  # fmt: skip


def summarise(
    model: CollisionData,
    psi: FloatArray | None,
    obs: FloatArray,
    obs_i: NDArray[np.int64],
    slf: FloatArray,
    slf_i: NDArray[np.int64],
    n_queries: int,
) -> Clearance:
    """The `Clearance` of per-kind minima (as `minima` returns them)."""
    use_obs = obs <= slf
    dist = np.where(use_obs, obs, slf)
    idx = np.where(use_obs, obs_i, slf_i).astype(np.int64)
    free = (obs >= model.margin) & (slf >= model.self_margin)
    names = tuple(model.pairs[i].names if i >= 0 else ("", "") for i in idx.tolist())
    return Clearance(psi, dist, names, obs, slf, free, idx, n_queries)


def check_joints(q: ArrayLike) -> FloatArray:
    """q as an (N, 7) float array (a (7,) vector is one row).

    Raises:
        InputError: q is not (N, 7) (or (7,)) finite joint angles.
    """
    qa = np.asarray(q, dtype=float)
    if qa.ndim == 1:
        qa = qa[None]
    if qa.ndim != 2 or qa.shape[1] != 7 or not np.all(np.isfinite(qa)):
        raise InputError(f"q: expected (N, 7) finite joint angles, got shape {qa.shape}")
    return qa


def placements_q(model: CollisionData, q: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(world frames (N, 8, 3|4, 4) of joints 0..7, world placements (N, G, 4, 4) of every
    robot geometry) at joint vectors q (N, 7) [rad]: compiled (`model.chain`) when the robot
    is a plain 7-R chain, else from `Robot.link_placements`."""
    tables = model.tables
    if model.chain is not None:
        return model.chain.placements_of(q, tables.joint_index, tables.placement)
    L = model.robot.link_placements(q)
    return L, L[:, tables.joint] @ tables.placement


class Witness(NamedTuple):
    """Per configuration, two points attaining the obstacle clearance (coal's nearest points).

    Any point of a robot geometry and any point of an obstacle piece are at least their
    distance apart, so at every other joint vector q' the obstacle clearance is at most
    ``|T_joint(q') local - obstacle|`` (T_joint: the world placement of that joint frame).

    Attributes:
        joint: (N,) the joint frame (0 = root .. 7) the robot point is fixed in; -1 where there
            is no witness (obstacle clearance not positive, or no obstacle pair).
        local: (N, 3) the robot point in that joint frame [m] (NaN where joint is -1).
        obstacle: (N, 3) the obstacle point, world frame [m] (NaN where joint is -1).
    """

    joint: NDArray[np.int64]
    local: FloatArray
    obstacle: FloatArray


class ObstacleClearance(NamedTuple):
    """Obstacle clearances at a batch of joint vectors, the self pairs decided yes/no only.

    Attributes:
        obstacle_distance: (N,) minimum signed distance over robot-obstacle pairs [m], exact
            (+inf if none).
        obstacle_pair: (N,) index into `CollisionModel.pairs` of the pair attaining it (-1).
        free: (N,) obstacle_distance >= margin and every self pair >= self_margin (as
            `Clearance.free`).
        witness: the two points attaining each obstacle clearance (`Witness`).
        n_queries: coal distance queries this call made.
    """

    obstacle_distance: FloatArray
    obstacle_pair: NDArray[np.int64]
    free: NDArray[np.bool_]
    witness: Witness
    n_queries: int = 0


def obstacle_clearance_q(model: CollisionData, q: ArrayLike) -> ObstacleClearance:
    """Exact obstacle clearance, its witness points and the free flag of joint vectors q (N, 7)
    [rad]; the self pairs are asked only until one is below the self margin (so no self
    distances: cheaper than `clearance_q` when only the obstacle clearance is wanted).

    Raises:
        InputError: q is not (N, 7) (or (7,)) finite joint angles.
    """
    q = check_joints(q)
    tables = model.tables
    L, X = placements_q(model, q)
    inf = (math.inf, -1)
    near = np.full((q.shape[0], 6), np.nan)
    od, oi, sd, _, n_queries = minima(
        model, X, tables.all_pairs, tables.bounds_all, inf, inf, witness=near,
        self_below=model.self_margin,
    )  # fmt: skip
    free = (od >= model.margin) & (sd >= model.self_margin)
    ok = (od > 0.0) & np.isfinite(od) & (oi >= 0) & np.all(np.isfinite(near), axis=1)
    joint = np.full(q.shape[0], -1, dtype=np.int64)
    local = np.full((q.shape[0], 3), np.nan)
    rows = np.flatnonzero(ok)
    if rows.size:
        geo = np.array([model.pairs[i].a for i in oi[rows].tolist()], dtype=np.int64)
        j = np.asarray(tables.joint, dtype=np.int64)[geo]
        T = L[rows, j]  # the joint frames the robot points are fixed in (3 or 4 rows)
        d = near[rows, :3] - T[:, :3, 3]
        joint[rows] = j
        local[rows] = np.einsum("nji,nj->ni", T[:, :3, :3], d)  # R^T (p - t)
    obstacle = np.where(ok[:, None], near[:, 3:], np.nan)
    return ObstacleClearance(od, oi, free, Witness(joint, local, obstacle), n_queries)


def clearance_q(model: CollisionData, q: ArrayLike) -> Clearance:
    """Minimum signed distance over all checked pairs for joint vectors q (N, 7) [rad].

    Uses the true (Pinocchio-equivalent) placements of every geometry.

    Raises:
        InputError: q is not (N, 7) (or (7,)) finite joint angles.
    """
    q = check_joints(q)
    tables = model.tables
    X = placements_q(model, q)[1]
    inf = (math.inf, -1)
    od, oi, sd, si, n_queries = minima(model, X, tables.all_pairs, tables.bounds_all, inf, inf)
    return summarise(model, None, od, oi, sd, si, n_queries)
