"""The obstacle world in coal: obstacle pieces, coal query helpers and distance conventions.

Two coal 3.0.3 facts this module relies on: ``coal.distance`` does not reset the
``DistanceResult`` (it returns the minimum over earlier queries for some shape pairs), so the
result is cleared before every query; and signed distances are returned for penetrating
primitives and convex meshes (GJK/EPA), not for BVH meshes.

Meshes
------
Mesh obstacles are split into connected components; a convex component becomes a
``coal.Convex`` (true signed distance), a non-convex one stays a BVH whose distance is the
distance to its surface: coal reports 0 (or a crossing depth) on contact, which is replaced by
``-CONTACT_EPS`` so that a contact always counts as a collision. A robot part wholly inside a
closed non-convex mesh component without touching its surface is not detected.
"""

from __future__ import annotations

import logging
import math
import threading
from collections.abc import Iterable, Sequence
from typing import Any, NamedTuple

import coal
import numpy as np

from planner.core.types import FloatArray
from planner.errors import SceneError
from planner.sets.collision.cloud import CROP_SLACK_M, CloudShape, cloud_shape

log = logging.getLogger(__name__)

#: Distance [m] reported for a contact with a non-convex mesh (coal gives no depth there).
CONTACT_EPS = 1e-9
#: coal GJK tolerance used for every distance query (EPA keeps coal's default 1e-6).
GJK_TOLERANCE = 1e-9
#: coal signals an EPA failure with -DBL_MAX; anything below -1e6 m is treated as one.
_EPA_FAIL = 1e6
#: Most obstacle pieces of a world (each is checked at every sample of the scans, as an
#: obstacle: a mesh counts one per separate piece).
MAX_PIECES = 1_000
_BVH_TYPES = tuple(
    getattr(coal, n)
    for n in (
        "BVHModelOBBRSS",
        "BVHModelOBB",
        "BVHModelAABB",
        "BVHModelRSS",
        "BVHModelkIOS",
        "BVHModelKDOP16",
        "BVHModelKDOP18",
        "BVHModelKDOP24",
    )
    if hasattr(coal, n)
)


class ObstaclePart(NamedTuple):
    """A convex (or surface-only) piece of an obstacle, placed in the world.

    Attributes:
        name: name of the obstacle it belongs to.
        geometry: coal collision geometry in the obstacle's local frame.
        placement: (4, 4) world placement.
        surface_only: True for a non-convex mesh piece (distance to its surface).
    """

    name: str
    geometry: Any
    placement: FloatArray
    surface_only: bool


def request() -> Any:
    """A coal distance request with the module's GJK tolerance."""
    req = coal.DistanceRequest()
    req.gjk_tolerance = GJK_TOLERANCE  # EPA keeps its default: at 1e-9 it fails (-DBL_MAX)
    return req


def transform(T: FloatArray) -> Any:
    """A coal transform of the rigid transform T (4, 4)."""
    return coal.Transform3s(np.array(T[:3, :3], dtype=float), np.array(T[:3, 3], dtype=float))


def world_aabb(shape: Any, placement: FloatArray) -> tuple[FloatArray, FloatArray]:
    """World axis-aligned box (lo, hi) containing a shape placed at `placement`."""
    shape.computeLocalAABB()
    lo = np.asarray(shape.aabb_local.min_, dtype=float)
    hi = np.asarray(shape.aabb_local.max_, dtype=float)
    corners = np.array(
        [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    )
    w = corners @ placement[:3, :3].T + placement[:3, 3]
    return w.min(axis=0), w.max(axis=0)


def is_bvh(shape: Any) -> bool:
    """Whether the coal shape is a BVH mesh (distances to its surface only)."""
    return isinstance(shape, _BVH_TYPES)


def world_parts(
    obstacles: Iterable[Any], keep: tuple[FloatArray, float] | None = None
) -> list[ObstaclePart]:
    """The pieces of all `obstacles` (`obstacle_parts` of each, `keep` passed on), at most
    :data:`MAX_PIECES`.

    Raises:
        SceneError: the obstacles make more than MAX_PIECES pieces (field ``obstacles``).
    """
    parts: list[ObstaclePart] = []
    for ob in obstacles:
        parts += obstacle_parts(ob, keep)
        if len(parts) > MAX_PIECES:
            raise SceneError(
                f"more than {MAX_PIECES:,} obstacle pieces in all (a mesh counts one per "
                f"separate piece; {len(parts):,} up to obstacle {str(ob.name)!r})",
                field="obstacles",
            )
    return parts


def obstacle_parts(
    obstacle: Any, keep: tuple[FloatArray, float] | None = None
) -> list[ObstaclePart]:
    """Split an obstacle into coal pieces: one per primitive, one per mesh component, one
    (or none) per point cloud (`cloud.cloud_shape`).

    Args:
        obstacle: has ``name``, ``placement`` (4, 4) and ``geometry()``; a mesh obstacle may
            also carry ``vertices`` (V, 3) and ``faces`` (F, 3) (as `sets.obstacles.Obstacle`).
        keep: the robot's reach ball (`cloud.reach_ball`): a cloud's points and the pieces
            lying wholly farther than `cloud.CROP_SLACK_M` beyond it are dropped; None keeps
            them all.
    """
    if getattr(obstacle, "type", None) == "pointcloud":
        shape = cloud_shape(obstacle, keep)
        placement = np.asarray(obstacle.placement, dtype=float)
        return [] if shape is None else [ObstaclePart(obstacle.name, shape, placement, False)]
    parts = _pieces(obstacle)
    if keep is None:
        return parts
    near = [p for p in parts if _gap(p, keep[0]) <= keep[1] + CROP_SLACK_M]
    if len(near) < len(parts):
        log.info("obstacle %s: %d of %d pieces beyond the robot's reach left out",
                 obstacle.name, len(parts) - len(near), len(parts))  # fmt: skip
    return near


def _gap(part: ObstaclePart, centre: FloatArray) -> float:
    """Distance [m] from `centre` (3,) to the piece's world axis-aligned box (0 inside)."""
    lo, hi = world_aabb(part.geometry, part.placement)
    return float(np.linalg.norm(np.maximum(np.maximum(lo - centre, centre - hi), 0.0)))


def _pieces(obstacle: Any) -> list[ObstaclePart]:
    """The coal pieces of a primitive or mesh obstacle (see `obstacle_parts`)."""
    name = str(obstacle.name)
    placement = np.asarray(obstacle.placement, dtype=float)
    vertices = getattr(obstacle, "vertices", None)
    faces = getattr(obstacle, "faces", None)
    if getattr(obstacle, "type", None) == "mesh" and vertices is None:
        geom = obstacle.geometry()
        vertices = np.array([geom.vertices(i) for i in range(geom.num_vertices)])
        faces = np.array(
            [[t[0], t[1], t[2]] for t in (geom.tri_indices(i) for i in range(geom.num_tris))]
        )
    if vertices is None or faces is None:
        return [ObstaclePart(name, obstacle.geometry(), placement, False)]
    import trimesh

    mesh = trimesh.Trimesh(np.asarray(vertices, float), np.asarray(faces, np.int64), process=True)
    parts = []
    for comp in mesh.split(only_watertight=False):
        if comp.is_watertight and comp.is_convex:
            pts = coal.StdVec_Vec3s()
            for v in np.asarray(comp.vertices, dtype=float):
                pts.append(v)
            geom = coal.Convex.convexHull(pts, True, None)
            parts.append(ObstaclePart(name, geom, placement, False))
        else:
            bvh = coal.BVHModelOBBRSS()
            bvh.beginModel(len(comp.faces), len(comp.vertices))
            bvh.addVertices(np.ascontiguousarray(comp.vertices, dtype=float))
            bvh.addTriangles(np.ascontiguousarray(comp.faces, dtype=np.int64))
            bvh.endModel()
            parts.append(ObstaclePart(name, bvh, placement, True))
    log.debug(
        "obstacle %s: %d piece(s), %d non-convex",
        name,
        len(parts),
        sum(p.surface_only for p in parts),
    )
    return parts


def query(args: tuple[Any, ...], req: Any, res: Any, surface_only: bool) -> float:
    """One coal distance query [m], signed; contact with a surface-only mesh or an EPA failure
    (penetration of unknown depth) counts as -CONTACT_EPS."""
    if type(args[2]) is CloudShape:  # a point cloud (robot shape first in every pair)
        return args[2].distance(args[0], args[1], req, res)
    res.clear()  # coal keeps the minimum of earlier queries otherwise
    d = coal.distance(*args, req, res)
    if surface_only and d <= 0.0:
        d = min(d, -CONTACT_EPS)
    if not -_EPA_FAIL < d < math.inf:
        d = -CONTACT_EPS
    return float(d)


class QueryScratch:
    """The coal objects one thread mutates while querying one model.

    Attributes:
        tfs: one coal transform per object (robot geometries first, then obstacle pieces at
            their world placements); the robot ones are set before each query.
        qargs: per pair, (shape a, transform a, shape b, transform b) for ``coal.distance``.
        req: the distance request (`request`); res: the distance result (cleared per query).
    """

    __slots__ = ("qargs", "req", "res", "tfs")

    def __init__(
        self,
        shapes: Sequence[Any],
        fixed: Sequence[FloatArray | None],
        pairs: Sequence[tuple[int, int]],
    ) -> None:
        self.tfs = [coal.Transform3s() if X is None else transform(X) for X in fixed]
        self.qargs = [(shapes[a], self.tfs[a], shapes[b], self.tfs[b]) for a, b in pairs]
        self.req, self.res = request(), coal.DistanceResult()


class PerThread:
    """A `QueryScratch` per thread, created on a thread's first use, so threads can share a model.

    Args:
        shapes: coal shape of every object (shared by all threads: coal only reads them).
        fixed: per object, its (4, 4) world placement if it never moves, else None.
        pairs: object indices (a, b) of every checked pair.
    """

    def __init__(
        self,
        shapes: Sequence[Any],
        fixed: Sequence[FloatArray | None],
        pairs: Sequence[tuple[int, int]],
    ) -> None:
        self._args = (tuple(shapes), tuple(fixed), tuple(pairs))
        self._local = threading.local()

    def get(self) -> QueryScratch:
        """This thread's scratch objects."""
        try:
            return self._local.scratch  # type: ignore[no-any-return]
        except AttributeError:
            scratch = QueryScratch(*self._args)
            self._local.scratch = scratch
            return scratch
