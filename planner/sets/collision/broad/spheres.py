"""Bounding spheres of robot shapes and bounding primitives of obstacle pieces (broad phase).

Robot shapes (each in its own frame, then placed in its joint's frame by the caller):

* a sphere is itself;
* a cylinder (radius r, half length h; a cone is inside its cylinder) gets k balls centred on
  the axis at z_i = -h + (2i + 1) h / k, radius sqrt(r^2 + (h / k)^2): a point (x, y, z) of
  the cylinder has x^2 + y^2 <= r^2 and lies in the slab |z - z_i| <= h / k of some i, so it is
  within that radius of (0, 0, z_i);
* a capsule (the points within r of its segment) gets the same centres, radius r + h / k: the
  segment point nearest a capsule point is within h / k of some centre (triangle inequality);
* a box (half sides a >= b >= c along its longest axis) gets k balls on that axis, radius
  sqrt((a / k)^2 + b^2 + c^2), by the slab argument of the cylinder;
* anything else (meshes, convex hulls) is replaced by its local axis-aligned box (coal's box
  contains every vertex, hence their convex hull, hence the whole shape, surface and inside),
  then covered as a box.

k is the fewest balls whose slab half width h / k is at most `SLAB_RATIO` times the cross
section's radius (at most `MAX_BALLS`).

Obstacle pieces, in the world frame, by a primitive whose distance from a point the kernel
computes exactly (so ``distance(centre) - ball radius`` is a lower bound of the distance from
every point of the ball): a sphere is itself; a box is itself (oriented); a cylinder, cone or
capsule is its bounding capsule (the cylinder's axis segment, its radius); anything else is
its world axis-aligned box (`world.world_aabb`, which contains it).
"""

from __future__ import annotations

import math
from typing import Any

import coal
import numpy as np

from planner.core.types import FloatArray
from planner.sets.collision.broad.kernels import AABB, BOX, CAPSULE, SPHERE
from planner.sets.collision.world import world_aabb

#: Largest slab half width of a ball chain, relative to the cross section's radius.
SLAB_RATIO = 0.5
#: Most balls per robot shape.
MAX_BALLS = 8


def _chain(half: float, cross: float, axis: int, inflate: float) -> tuple[FloatArray, FloatArray]:
    """Ball centres (k, 3) along `axis` over [-half, half] and radii (k,) covering a shape whose
    cross section has radius `cross` (capsule: ``inflate`` = 1 adds r to the slab half width
    instead of squaring)."""
    k = 1
    if half > 0.0:
        k = min(MAX_BALLS, max(1, math.ceil(half / (SLAB_RATIO * max(cross, 1e-9)))))
    w = half / k
    z = -half + (2.0 * np.arange(k) + 1.0) * w
    centres = np.zeros((k, 3))
    centres[:, axis] = z
    r = cross + w if inflate else math.hypot(cross, w)
    return centres, np.full(k, r)


def shape_balls(shape: Any) -> tuple[FloatArray, FloatArray]:
    """(centres (k, 3) in the shape's frame, radii (k,)) of balls whose union contains the
    shape (module docstring)."""
    if isinstance(shape, coal.Sphere):
        return np.zeros((1, 3)), np.array([float(shape.radius)])
    if isinstance(shape, (coal.Cylinder, coal.Cone)):
        return _chain(float(shape.halfLength), float(shape.radius), 2, False)
    if isinstance(shape, coal.Capsule):
        return _chain(float(shape.halfLength), float(shape.radius), 2, True)
    if isinstance(shape, coal.Box):
        h, off = np.asarray(shape.halfSide, dtype=float), np.zeros(3)
    else:
        shape.computeLocalAABB()
        lo = np.asarray(shape.aabb_local.min_, dtype=float)
        hi = np.asarray(shape.aabb_local.max_, dtype=float)
        h, off = (hi - lo) / 2.0, (hi + lo) / 2.0
    axis = int(np.argmax(h))
    cross = float(np.linalg.norm(np.delete(h, axis)))
    centres, radii = _chain(float(h[axis]), cross, axis, False)
    return centres + off, radii


def obstacle_primitive(shape: Any, placement: FloatArray) -> tuple[int, FloatArray]:
    """(kind, params (15,)) of a primitive containing an obstacle piece placed at `placement`
    (4, 4) in the world (module docstring; params as `kernels.lower_distance` reads them)."""
    P = np.asarray(placement, dtype=float)
    par = np.zeros(15)
    if isinstance(shape, coal.Sphere):
        par[:3], par[3] = P[:3, 3], float(shape.radius)
        return SPHERE, par
    if isinstance(shape, (coal.Cylinder, coal.Cone, coal.Capsule)):
        h = float(shape.halfLength)
        par[:3] = P[:3, 3] - h * P[:3, 2]
        par[3:6] = P[:3, 3] + h * P[:3, 2]
        par[6] = float(shape.radius)
        return CAPSULE, par
    if isinstance(shape, coal.Box):
        par[:9] = P[:3, :3].ravel()
        par[9:12] = P[:3, 3]
        par[12:15] = np.asarray(shape.halfSide, dtype=float)
        return BOX, par
    lo, hi = world_aabb(shape, P)
    par[:3], par[3:6] = lo, hi
    return AABB, par
