"""Set speeds of robot shapes under unit rotations about the lines of the Ψ twists (radii).

A term c·L of a twist (`planner.sets.collision.scan.motion`) moves the set of a shape at most at
|c| times the shape's *radius* about L: the largest distance of its points from L, or less for
shapes symmetric about an axis near L (`shape_line_radius`). `radius_table` gives these radii
for every robot geometry and line of one pose, in one vectorised pass; `radius_table_reference`
is the per-shape loop it is tested against.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import coal
import numpy as np

from planner.core.types import FloatArray
from planner.sets.collision.scan.motion import (
    FIXED_LINES,
    HAS_S,
    HAS_W,
    LINES,
    THROUGH_S,
    THROUGH_W,
)


class ShapeInfo(NamedTuple):
    """What the radius bounds need of a coal shape (local frame).

    Attributes:
        kind: "sphere", "cylinder" (also cones: a cone lies in its cylinder), "capsule" or
            "points" (the shape lies in the convex hull of `points`).
        radius, half_length: of sphere / cylinder / capsule [m].
        points: (K, 3) hull points of kind "points" [m].
    """

    kind: str
    radius: float
    half_length: float
    points: FloatArray


def shape_info(shape: Any) -> ShapeInfo:
    """The `ShapeInfo` of a coal shape."""
    none = np.zeros((0, 3))
    if isinstance(shape, coal.Sphere):
        return ShapeInfo("sphere", float(shape.radius), 0.0, none)
    if isinstance(shape, (coal.Cylinder, coal.Cone)):
        return ShapeInfo("cylinder", float(shape.radius), float(shape.halfLength), none)
    if isinstance(shape, coal.Capsule):
        return ShapeInfo("capsule", float(shape.radius), float(shape.halfLength), none)
    if isinstance(shape, coal.Box):
        lo = -np.asarray(shape.halfSide, dtype=float)
        hi = -lo
    else:
        shape.computeLocalAABB()
        lo = np.asarray(shape.aabb_local.min_, dtype=float)
        hi = np.asarray(shape.aabb_local.max_, dtype=float)
    pts = np.array(
        [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    )
    return ShapeInfo("points", 0.0, 0.0, pts)


def shape_point_radius(info: ShapeInfo, X: FloatArray, p: FloatArray) -> float:
    """Largest distance [m] from point p of the shape placed at X (4, 4): exact but for
    "points" (exact for their hull). A sphere counts as its centre: any rotation about an axis
    through p moves its set as fast as its centre."""
    c, z = X[:3, 3], X[:3, 2]
    v = c - p
    if info.kind == "points":
        w = info.points @ X[:3, :3].T + c
        return float(np.max(np.linalg.norm(w - p, axis=1)))
    if info.kind == "sphere":
        return float(np.linalg.norm(v))
    t = abs(float(v @ z)) + info.half_length
    perp = float(np.linalg.norm(v - (v @ z) * z))
    if info.kind == "cylinder":
        return math.hypot(t, perp + info.radius)
    return math.hypot(t, perp) + info.radius  # capsule


def shape_line_radius(info: ShapeInfo, X: FloatArray, o: FloatArray, a: FloatArray) -> float:
    """Speed bound [m/rad] of the set of the shape placed at X under a unit-rate rotation about
    the line (o, unit a).

    For "points" it is the largest distance of the hull from the line. A sphere moves with its
    centre: the centre's distance. A solid of revolution about its axis z (cylinder, capsule,
    cone) also allows subtracting the rotation (a·z) z about its own axis, which leaves its set
    in place: the rest moves its points at most |a × (c - o)| + |a × z| ρ (ρ its bounding radius
    about c); the bound is the smaller of that and the largest distance from the line.
    """
    c = X[:3, 3]

    def perp(v: FloatArray) -> FloatArray:
        return v - np.outer(v @ a, a) if v.ndim == 2 else v - (v @ a) * a

    if info.kind == "points":
        w = info.points @ X[:3, :3].T + c - o
        return float(np.max(np.linalg.norm(perp(w), axis=1)))
    pc = perp(c - o)
    dc = float(np.linalg.norm(pc))
    if info.kind == "sphere":
        return dc
    z = X[:3, 2]
    pz = perp(z) * info.half_length
    far = max(float(np.linalg.norm(pc + pz)), float(np.linalg.norm(pc - pz))) + info.radius
    rho = (
        math.hypot(info.radius, info.half_length)
        if info.kind == "cylinder"
        else info.radius + info.half_length
    )
    return min(far, dc + float(np.linalg.norm(np.cross(a, z))) * rho)


def radius_table_reference(
    infos: Sequence[ShapeInfo],
    groups: Sequence[str],
    X0: FloatArray,
    S: FloatArray,
    W: FloatArray,
    lines: dict[str, tuple[FloatArray, FloatArray]],
) -> FloatArray:
    """Per robot geometry and line, its set's speed bound [m/rad] under a unit-rate rotation
    about the line, valid at every Ψ: `shape_line_radius` for lines fixed relative to the
    geometry, else its largest distance from S or W (fixed relative to it and on the line).

    Args:
        infos, groups: per robot geometry, its `ShapeInfo` and motion group.
        X0: (G, 4, 4) world placements at Ψ = 0; S, W: shoulder and wrist centres [m].
        lines: line name -> (point, unit direction) at Ψ = 0.

    Returns:
        (G, 7) in the order of `LINES`.
    """
    sw = float(np.linalg.norm(W - S))
    out = np.empty((len(infos), len(LINES)))
    for k, (info, g) in enumerate(zip(infos, groups, strict=True)):
        rs = shape_point_radius(info, X0[k], S)
        rw = shape_point_radius(info, X0[k], W)
        # the distance from a point not fixed relative to the member, through the other one
        rs_any = rs if g in HAS_S else sw + rw
        rw_any = rw if g in HAS_W else sw + rs
        for j, name in enumerate(LINES):
            cands = []
            if name in FIXED_LINES[g]:
                cands.append(shape_line_radius(info, X0[k], *lines[name]))
            if name in THROUGH_S:
                cands.append(rs_any)
            if name in THROUGH_W:
                cands.append(rw_any)
            out[k, j] = min(cands)
    return out


class ShapeArrays(NamedTuple):
    """`ShapeInfo` of every robot geometry as arrays, and the line masks of their groups.

    Attributes:
        kind: (G,) 0 sphere, 1 cylinder, 2 capsule, 3 points.
        radius, half, rho: (G,) radius, half length, bounding radius about the centre [m].
        points: (G, 8, 3) hull points of kind 3 (zeros otherwise) [m].
        fixed, has_s, has_w: (G, 7) / (G,) whether each line / S / W is fixed relative to it.
    """

    kind: np.ndarray
    radius: FloatArray
    half: FloatArray
    rho: FloatArray
    points: FloatArray
    fixed: np.ndarray
    has_s: np.ndarray
    has_w: np.ndarray


_KINDS = {"sphere": 0, "cylinder": 1, "capsule": 2, "points": 3}
_S_LINE = np.array([n in THROUGH_S for n in LINES])
_W_LINE = np.array([n in THROUGH_W for n in LINES])


def shape_arrays(infos: Sequence[ShapeInfo], groups: Sequence[str]) -> ShapeArrays:
    """The `ShapeArrays` of robot geometries with the given infos and motion groups."""
    G = len(infos)
    points = np.zeros((G, 8, 3))
    for k, info in enumerate(infos):
        if info.kind == "points":
            points[k, : len(info.points)] = info.points
            points[k, len(info.points) :] = info.points[0]
    r = np.array([i.radius for i in infos], dtype=float)
    h = np.array([i.half_length for i in infos], dtype=float)
    kind = np.array([_KINDS[i.kind] for i in infos], dtype=np.int64)
    return ShapeArrays(
        kind,
        r,
        h,
        np.where(kind == 1, np.hypot(r, h), r + h),
        points,
        np.array([[n in FIXED_LINES[g] for n in LINES] for g in groups], dtype=bool).reshape(G, 7),
        np.array([g in HAS_S for g in groups], dtype=bool),
        np.array([g in HAS_W for g in groups], dtype=bool),
    )


def _norm(v: FloatArray) -> FloatArray:
    return np.sqrt(np.einsum("...i,...i->...", v, v))


def radius_table(
    sa: ShapeArrays,
    X0: FloatArray,
    S: FloatArray,
    W: FloatArray,
    origins: FloatArray,
    dirs: FloatArray,
    needed: np.ndarray | None = None,
) -> FloatArray:
    """`radius_table_reference` in one vectorised pass: (G, 7) [m].

    Args:
        sa: the geometries' `ShapeArrays`; X0: (G, 4, 4) world placements at Ψ = 0.
        S, W: shoulder and wrist centres [m]; origins, dirs: (7, 3) the lines of `LINES`.
        needed: indices of the lines to compute (None: all); the other columns are 0.
            When every needed line is fixed relative to every geometry, the shape radii about
            the lines are used alone (valid, and at most a little looser than the reference,
            which also tries the distances from S and W).
    """
    cols = np.arange(len(LINES)) if needed is None else np.asarray(needed, dtype=np.int64)
    out = np.zeros((X0.shape[0], len(LINES)))
    if cols.size == 0 or X0.shape[0] == 0:
        return out
    origins, dirs = origins[cols], dirs[cols]
    c, z, R = X0[:, :3, 3], X0[:, :3, 2], X0[:, :3, :3]
    sph, cyl, pnt = sa.kind == 0, sa.kind == 1, sa.kind == 3
    any_pnt = bool(pnt.any())
    pts = np.einsum("gij,gkj->gki", R, sa.points) + c[:, None] if any_pnt else None

    def point_radius(p: FloatArray) -> FloatArray:
        v = c - p
        vz = np.einsum("gi,gi->g", v, z)
        t = np.abs(vz) + sa.half
        perp = _norm(v - vz[:, None] * z)
        out = np.where(cyl, np.hypot(t, perp + sa.radius), np.hypot(t, perp) + sa.radius)
        out = np.where(sph, _norm(v), out)
        return np.where(pnt, _norm(pts - p).max(axis=1), out) if pts is not None else out

    # fixed lines: shape radii about (origins, dirs)
    v = c[:, None] - origins[None]  # (G, L, 3)
    pc = v - np.einsum("gli,li->gl", v, dirs)[..., None] * dirs[None]
    dc = _norm(pc)
    za = np.einsum("gi,li->gl", z, dirs)
    pz = (z[:, None] - za[..., None] * dirs[None]) * sa.half[:, None, None]
    far = np.maximum(_norm(pc + pz), _norm(pc - pz)) + sa.radius[:, None]
    sym = dc + np.sqrt(np.maximum(0.0, 1.0 - za * za)) * sa.rho[:, None]
    line = np.where(sph[:, None], dc, np.minimum(far, sym))
    if pts is not None:
        w = pts[:, :, None] - origins[None, None]  # (G, 8, L, 3)
        wp = w - np.einsum("gkli,li->gkl", w, dirs)[..., None] * dirs[None, None]
        line = np.where(pnt[:, None], _norm(wp).max(axis=1), line)
    fixed = sa.fixed[:, cols]
    if fixed.all():  # every line is fixed relative to every geometry (e.g. only swing motion)
        out[:, cols] = line
        return out
    rs, rw = point_radius(S), point_radius(W)
    sw = float(_norm(W - S))
    rs_any = np.where(sa.has_s, rs, sw + rw)
    rw_any = np.where(sa.has_w, rw, sw + rs)
    sub = np.where(fixed, line, np.inf)
    sub = np.where(_S_LINE[cols][None], np.minimum(sub, rs_any[:, None]), sub)
    out[:, cols] = np.where(_W_LINE[cols][None], np.minimum(sub, rw_any[:, None]), sub)
    return out
