"""Point-cloud obstacles as balls around voxel centres: the geometry every collision query sees.

Soundness (why a plan that clears the balls clears every point of the file)
---------------------------------------------------------------------------
A cloud is downsampled on a grid of cubes of side ``resolution`` in its own frame
(`planner.sets.voxels.voxel_centres`): each occupied cube is kept as its centre c. Every point
p of the file lies in its cube, so ``|p - c| <= resolution * sqrt(3) / 2 =: r``. The obstacle
is the union of the balls B(c, r); for any robot shape S, ``dist(S, p) >= dist(S, c) - |p - c|
>= dist(S, c) - r``, so the distance to the union of balls (what every Python query reports:
`CloudShape.distance`, exact for sphere, cylinder, capsule and box robot shapes, a lower bound
through the shape's local box for others) never exceeds the distance to any point of the file.
Cropping is sound too: the points dropped (`cloud_shape`) lie farther than `CROP_SLACK_M` (at
least any margin a scene may ask) beyond a ball containing the whole robot in every
configuration (`reach_ball`).

The distance is the minimum of point-to-shape signed distances, each Lipschitz in the shape's
placement with the speed of the shape's points, so the certified Ψ scan's speed bounds (which
bound the robot shape, `scan.radii`) hold unchanged.

The yes/no checks of joint vectors (`CollisionModel.free_q`) decide robot-cloud pairs over the
same balls, compiled (`cloud.check`); the C++ checks (`pin_world`) decide the other pairs.
"""

from __future__ import annotations

import logging
import math
import threading
from typing import Any

import coal
import numpy as np

from planner.core.types import FloatArray
from planner.sets.collision.cloud.kernels import BOX, CAPSULE, CYLINDER, SPHERE, build_tree
from planner.sets.collision.cloud.kernels import nearest_world as _nearest_world
from planner.sets.voxels import BALL_FACTOR

log = logging.getLogger(__name__)

__all__ = ["CROP_SLACK_M", "CloudShape", "cloud_shape", "reach_ball"]

#: Points farther than this [m] beyond the robot's reach ball are dropped (>= the largest
#: margin a scene may ask, 1 m; clearances beyond it, which only the margin objective could
#: tell apart, are not seen).
CROP_SLACK_M = 1.0


def reach_ball(robot: Any) -> tuple[FloatArray, float]:
    """(centre (3,), radius [m]) of a world ball holding every robot collision shape in every
    configuration: the URDF root, and per geometry the lengths of the joint offsets up to its
    joint, its offset in that joint and its bounding radius, summed (rotations keep lengths)."""
    model = robot.model
    offs = [0.0] + [float(np.linalg.norm(p.translation)) for p in list(model.jointPlacements)[1:]]
    parents = list(model.parents)
    radius = 0.0
    for go in robot.collision_model.geometryObjects:
        j, r = int(go.parentJoint), 0.0
        while j > 0:
            r += offs[j]
            j = parents[j]
        go.geometry.computeLocalAABB()
        r += float(np.linalg.norm(go.placement.translation)) + float(go.geometry.aabb_radius)
        r += float(np.linalg.norm(go.geometry.aabb_center))
        radius = max(radius, r)
    return np.asarray(robot.base, dtype=float)[:3, 3].copy(), radius


def shape_params(shape: Any) -> tuple[int, FloatArray, float, FloatArray]:
    """(kind, dims (5,), bounding radius [m], centre offset (3,) in the shape frame) of a robot
    shape for `nearest_ball`; shapes other than sphere, cylinder, cone, capsule and box are
    replaced by their local axis-aligned box (which contains them)."""
    dims = np.zeros(5)
    off = np.zeros(3)
    if isinstance(shape, coal.Sphere):
        dims[0] = shape.radius
        return SPHERE, dims, float(shape.radius), off
    if isinstance(shape, (coal.Cylinder, coal.Cone)):
        dims[:2] = shape.radius, shape.halfLength
        return CYLINDER, dims, math.hypot(shape.radius, shape.halfLength), off
    if isinstance(shape, coal.Capsule):
        dims[:2] = shape.radius, shape.halfLength
        return CAPSULE, dims, float(shape.radius + shape.halfLength), off
    if isinstance(shape, coal.Box):
        h = np.asarray(shape.halfSide, dtype=float)
    else:
        shape.computeLocalAABB()
        lo = np.asarray(shape.aabb_local.min_, dtype=float)
        hi = np.asarray(shape.aabb_local.max_, dtype=float)
        h, off = (hi - lo) / 2.0, (hi + lo) / 2.0
    dims[2:] = h
    return BOX, dims, float(np.linalg.norm(h)), off


class _Box:
    """The ``min_`` / ``max_`` of a local box, as coal's AABB offers them."""

    def __init__(self, lo: FloatArray, hi: FloatArray) -> None:
        self.min_, self.max_ = lo, hi


class CloudShape:
    """Balls of one radius around voxel centres, in the cloud's frame: a collision geometry.

    Offers what the collision model reads of a coal geometry (``computeLocalAABB``,
    ``aabb_local``) and `distance`, the query `world.query` sends here. Read-only after
    construction; the coal objects a query mutates are kept per thread.

    Args:
        centres: (M, 3) voxel centres [m], cloud frame (M >= 1).
        resolution: voxel side [m].
        placement: (4, 4) the cloud frame in the world.

    Attributes:
        centres, resolution, placement: as given.
        ball: radius of every ball [m] (resolution * sqrt(3) / 2).
        contact_allowance: how far [m] a never-moving robot link may reach into the balls and
            still count as resting on the cloud (`static`): a voxel centre up to one voxel inside
            it, so a scanned floor under the base is accepted, points deeper inside are not.
    """

    def __init__(self, centres: FloatArray, resolution: float, placement: FloatArray) -> None:
        self.centres = np.asarray(centres, dtype=float)
        self.resolution = float(resolution)
        self.placement = np.ascontiguousarray(placement, dtype=float)
        self.ball = BALL_FACTOR * self.resolution
        self.contact_allowance = self.resolution + self.ball
        self._pts, self._lo, self._hi = build_tree(self.centres)
        lo = self.centres.min(axis=0) - self.ball
        hi = self.centres.max(axis=0) + self.ball
        self.aabb_local = _Box(lo, hi)
        self._R_inv = np.ascontiguousarray(self.placement[:3, :3].T)
        self._t_inv = -self._R_inv @ self.placement[:3, 3]
        self._sphere = coal.Sphere(self.ball)
        self._params: dict[int, tuple[Any, tuple[int, FloatArray, float, FloatArray]]] = {}
        self._local = threading.local()

    @property
    def tree(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The balls' tree (`cloud.kernels.build_tree`): centres, node box lows and highs."""
        return self._pts, self._lo, self._hi

    @property
    def world_to_cloud(self) -> tuple[FloatArray, FloatArray]:
        """(rotation (3, 3), translation (3,)) taking world points to the cloud frame."""
        return self._R_inv, self._t_inv

    def computeLocalAABB(self) -> None:
        """Nothing to do: the box (``aabb_local``) is computed at construction."""

    @property
    def stand_in(self) -> Any:
        """A coal sphere (radius `ball`, at the cloud frame's origin) holding the cloud's place
        in the C++ checks' geometry model (`pin_world`): no pair uses it, `cloud.check`
        decides the cloud's pairs."""
        return self._sphere

    def _shape(self, shape: Any) -> tuple[int, FloatArray, float, FloatArray]:
        got = self._params.get(id(shape))
        if got is None or got[0] is not shape:
            got = (shape, shape_params(shape))
            self._params[id(shape)] = got  # keeps the shape alive: ids are not reused
        return got[1]

    def nearest(self, shape: Any, R: FloatArray, t: FloatArray) -> tuple[float, FloatArray]:
        """(signed distance [m] of the shape at world rotation R, translation t to the
        balls, world centre (3,) of the nearest ball)."""
        kind, dims, rho, off = self._shape(shape)
        where = np.empty(3)
        d = _nearest_world(
            self._pts, self._lo, self._hi, self.ball, self.placement, self._R_inv, self._t_inv,
            R, t, off, kind, dims, rho, where,
        )  # fmt: skip
        return float(d), where

    def distance(self, shape: Any, tf: Any, req: Any, res: Any) -> float:
        """Signed distance [m] from a robot shape placed at the coal transform tf (world) to
        the balls; ``res`` gets coal's nearest points of the shape and the nearest ball."""
        d, where = self.nearest(shape, tf.getRotation(), tf.getTranslation())
        loc = self._local
        try:
            tf_ball = loc.tf
        except AttributeError:
            tf_ball = loc.tf = coal.Transform3s()
        tf_ball.setTranslation(where)
        res.clear()
        coal.distance(shape, tf, self._sphere, tf_ball, req, res)
        return d


def cloud_shape(obstacle: Any, keep: tuple[FloatArray, float] | None) -> CloudShape | None:
    """The geometry of a point-cloud obstacle's piece (None if no point is near the robot).

    Args:
        obstacle: has ``name``, ``placement`` (4, 4), ``points`` (M, 3) voxel centres in its
            frame and ``resolution`` [m] (as `planner.sets.obstacles.Obstacle`).
        keep: (centre, radius) of the robot's reach ball (`reach_ball`), or None to keep all;
            centres farther than radius + CROP_SLACK_M + the ball radius are dropped.
    """
    pts = np.asarray(obstacle.points, dtype=float)
    res = float(obstacle.resolution)
    T = np.asarray(obstacle.placement, dtype=float)
    if keep is not None and len(pts):
        world = pts @ T[:3, :3].T + T[:3, 3]
        near = np.linalg.norm(world - keep[0], axis=1) <= keep[1] + CROP_SLACK_M + BALL_FACTOR * res
        if not near.all():
            log.info(
                "obstacle %s: %d of %d voxels beyond the robot's reach dropped",
                obstacle.name,
                int((~near).sum()),
                len(pts),
            )
        pts = pts[near]
    if not len(pts):
        log.warning("obstacle %s: no point of the cloud within the robot's reach", obstacle.name)
        return None
    return CloudShape(pts, res, T)
