"""The collision model in Pinocchio: yes/no collision checks of joint vectors in C++.

`PinWorld` is a Pinocchio ``GeometryModel`` holding the robot's collision geometries (on their
joints, at their placements) and the scene's obstacle pieces (`world.obstacle_parts`, fixed on
the universe joint), with exactly the `CollisionModel`'s checked pairs, in the same order, and
per pair the security margin the model requires (``margin`` for obstacle pairs,
``self_margin`` for self pairs). `PinWorld.free` answers "every pair's clearance >= its margin"
for a batch of joint vectors in one C++ call: ``pin.computeCollisionsInParallel`` over a
broad-phase manager pool (forward kinematics, placements, a dynamic AABB tree whose boxes
Pinocchio inflates by the margins, and the narrow phase of the surviving pairs; the first
colliding pair ends a configuration).

Semantics, checked against per-pair ``coal.distance`` in the tests. The check is conservative
by `FREE_SLACK`: each pair's security margin is its required clearance plus `FREE_SLACK`, and
coal reports a collision when ``distance - security_margin <= 1e-12``. So a configuration
`PinWorld.free` calls free has every pair's distance above its required clearance (the
`CollisionModel`'s test ``distance >= margin``), and one whose every pair is more than
``FREE_SLACK + BOUNDARY_TOL`` above it is called free; only the band in between may differ
from ``clearance_q(q).free``. The slack absorbs the GJK's distance estimate near contact: for
penetrating curved shapes without EPA, GJK can stop at a distance of ~1e-12 while the true
signed distance is a few micrometres below zero.

- A surface-only (BVH) mesh collides where a robot part comes within the margin of its
  surface, as in `world.query`; a part wholly inside a closed non-convex mesh is not seen.
- No penetration depth is computed (no EPA), so EPA failures do not arise.
- Pinocchio enables coal's cached GJK guess on its collision requests; with coal 3.0.3 that
  guess, carried from one configuration to the next, makes GJK report penetrating cylinders
  (up to 1.6 cm deep, seen on the iiwa) as separated. It is switched off here.

The broad-phase pool (Pinocchio data and geometry data inside) is mutated by every query, so
each thread gets its own (`threading.local`): several threads may query one world.
"""

from __future__ import annotations

import logging
import threading
import warnings
from collections.abc import Sequence
from typing import Any

import coal
import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from planner.core.types import FloatArray
from planner.sets.collision.pairs import Pair
from planner.sets.collision.world import GJK_TOLERANCE, ObstaclePart

log = logging.getLogger(__name__)

#: Extra clearance [m] `PinWorld.free` demands of every pair (see the module docstring).
FREE_SLACK = 1e-5
#: Distance [m] above ``required + FREE_SLACK`` from which a pair is certainly seen as clear
#: (GJK tolerance `world.GJK_TOLERANCE`, Pinocchio's early stop at ``margin + 1e-6``).
BOUNDARY_TOL = 2e-6
#: Configurations per batch from which `PinWorld.free` splits a batch over
#: `PARALLEL_THREADS` OpenMP threads (below it: one thread, a plain C++ loop). Large: on the
#: shared 2-core machine (load 9) two threads were 2-20 times slower per configuration than one
#: (scripts/bench_checker.py), and the planner's batches are a few hundred configurations.
PARALLEL_MIN = 4096
#: OpenMP threads of a large batch (each thread's pool holds this many managers).
PARALLEL_THREADS = 2
#: Obstacle margins whose geometry data each thread keeps (`PinWorld.free`'s ``margin``).
MARGINS_KEPT = 8

_Pool = pin.BroadPhaseManagerPool_DynamicAABBTreeCollisionManager


def _coal_geometry(geometry: Any) -> Any:
    """The coal geometry of an obstacle piece; a point cloud (`cloud.CloudShape`) is held by a
    stand-in: its pairs are left to `cloud.check` (the model passes none here)."""
    return getattr(geometry, "stand_in", geometry)


class PinWorld:
    """A Pinocchio GeometryModel of a collision model's robot, obstacle pieces and pairs.

    Args:
        robot: the arm (`planner.robot.model.Robot`): its Pinocchio ``model`` and
            ``collision_model`` (geometry objects copied; the model is not modified) and its
            ``base`` (4, 4) in the world frame.
        parts: the obstacle pieces, placed in the world frame.
        pairs: the checked pairs (objects 0..G-1 robot geometries, G.. obstacle pieces).
        margin: required obstacle clearance [m]; self_margin: required self clearance [m].

    Attributes:
        model: the robot's Pinocchio model (shared, read only).
        geometry_model: robot geometries, then obstacle pieces (placed in the URDF root frame:
            the world placement premultiplied by the inverse base); pair k is ``pairs[k]``.
        required: per pair, its required clearance [m] (its security margin is that plus
            `FREE_SLACK`).
    """

    def __init__(
        self,
        robot: Any,
        parts: Sequence[ObstaclePart],
        pairs: Sequence[Pair],
        margin: float,
        self_margin: float,
    ) -> None:
        self.model = robot.model
        gm = pin.GeometryModel()
        for go in robot.collision_model.geometryObjects:
            gm.addGeometryObject(pin.GeometryObject(go))
        root_from_world = np.linalg.inv(np.asarray(robot.base, dtype=float))
        for k, part in enumerate(parts):
            X = root_from_world @ np.asarray(part.placement, dtype=float)
            placement = pin.SE3(np.array(X[:3, :3]), np.array(X[:3, 3]))
            gm.addGeometryObject(
                pin.GeometryObject(
                    f"obstacle{k}:{part.name}", 0, 0, placement, _coal_geometry(part.geometry)
                )
            )
        for go in gm.geometryObjects:
            go.geometry.computeLocalAABB()  # the broad phase reads the local boxes
        for p in pairs:
            gm.addCollisionPair(pin.CollisionPair(p.a, p.b))
        got = [(int(cp.first), int(cp.second)) for cp in gm.collisionPairs]
        if got != [(p.a, p.b) for p in pairs]:
            raise ValueError("PinWorld: Pinocchio reordered or dropped collision pairs")
        self.geometry_model = gm
        self.margin = float(margin)
        self.self_margin = float(self_margin)
        self.obstacle = [p.kind == "obstacle" for p in pairs]
        self.required = [self.margin if o else self.self_margin for o in self.obstacle]
        # Pinocchio's default request (no contact, one contact at most) without the cached guess
        req = coal.CollisionRequest(coal.CollisionRequestFlag.NO_REQUEST, 1)
        req.gjk_tolerance = GJK_TOLERANCE
        req.gjk_initial_guess = coal.GJKInitialGuess.DefaultGuess
        with warnings.catch_warnings():  # deprecated, but coal 3.0.3 still reads it
            warnings.simplefilter("ignore", DeprecationWarning)
            req.enable_cached_gjk_guess = False
        self._request = req
        self._local = threading.local()

    def geometry_data(self, margin: float | None = None) -> Any:
        """A fresh GeometryData: every pair active, at its required clearance (obstacle pairs
        at `margin` [m] if given) plus `FREE_SLACK`, without cached GJK guesses."""
        gd = self.geometry_model.createData()
        # placements at q = 0 (a fresh GeometryData's are uninitialised; the broad phase reads
        # them when it is built)
        pin.updateGeometryPlacements(
            self.model, self.model.createData(), self.geometry_model, gd, np.zeros(self.model.nq)
        )
        reqs = gd.collisionRequests
        for i, need in enumerate(self.required):
            reqs[i] = self._request  # copied
            reqs[i].security_margin = (
                margin if margin is not None and self.obstacle[i] else need
            ) + FREE_SLACK
        return gd

    def _pool(self, margin: float | None = None) -> Any:
        """This thread's broad-phase manager pool, set to an obstacle margin [m] (None: the
        model's). One pool per thread; the geometry data of the `MARGINS_KEPT` most recently
        used margins are kept, so switching between them costs a copy."""
        key = self.margin if margin is None else float(margin)
        loc = self._local
        try:
            pool, current, datas = loc.pool, loc.current, loc.datas
        except AttributeError:
            pool, current, datas = None, None, {}
            loc.datas = datas
        if key == current:
            return pool
        gd = datas.pop(key, None)
        if gd is None:
            log.debug("pin world: geometry data for obstacle margin %g m", key)
            gd = self.geometry_data(key)
            while len(datas) >= MARGINS_KEPT:
                datas.pop(next(iter(datas)))  # the least recently used
        datas[key] = gd  # most recently used last
        if pool is None:
            pool = loc.pool = _Pool(self.model, self.geometry_model, PARALLEL_THREADS)
        pool.update(gd)
        loc.current = key
        return pool

    def free(self, q: FloatArray, margin: float | None = None) -> NDArray[np.bool_]:
        """(N,) whether each joint vector of q (N, 7) [rad] clears every pair's margin
        (obstacle pairs: `margin` [m] if given, else the model's).

        q must be finite (the caller validates it).
        """
        n = q.shape[0]
        if n == 0 or not self.required:
            return np.ones(n, dtype=bool)
        threads = PARALLEL_THREADS if n >= PARALLEL_MIN else 1
        hit = pin.computeCollisionsInParallel(
            threads, self._pool(margin), np.asfortranarray(q.T, dtype=float), True, False
        )
        return ~np.asarray(hit, dtype=bool)

    def first_collision(self, q: FloatArray) -> int:
        """Index of the first joint vector of q (N, 7) [rad] that is not free (`free`), or -1;
        one C++ loop over the rows in order that stops there (later rows are not checked).

        q must be finite (the caller validates it).
        """
        if q.shape[0] == 0 or not self.required:
            return -1
        hit = np.asarray(
            pin.computeCollisionsInParallel(
                1, self._pool(), np.asfortranarray(q.T, dtype=float), True, True
            ),
            dtype=bool,
        )
        return int(np.argmax(hit)) if hit.any() else -1
