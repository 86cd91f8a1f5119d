"""CollisionModel: the static collision data of one scene (geometry, obstacle pieces, pairs).

The model only holds data that does not change after it is built; the queries are functions
of `checker` (joint vectors) and `scan` (arm angles) that take it. The coal objects a query
mutates (transforms, results) are kept per thread (`world.PerThread`), so several threads may
query one model.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner.core.intervals import IntervalSet
from planner.core.types import FloatArray
from planner.errors import InputError, SceneError
from planner.robot.ik import GC
from planner.sets.collision.broad import BroadPhase, supported
from planner.sets.collision.chain import Chain, chain_of
from planner.sets.collision.checker import (
    Clearance,
    ObstacleClearance,
    check_joints,
    placements_q,
)
from planner.sets.collision.checker import clearance_q as _clearance_q
from planner.sets.collision.checker import obstacle_clearance_q as _obstacle_clearance_q
from planner.sets.collision.cloud import reach_ball
from planner.sets.collision.cloud.check import CloudCheck
from planner.sets.collision.geometry import classify_geometry
from planner.sets.collision.pairs import SELF_SAMPLES, Pair, PairError, build_pairs, self_pairs
from planner.sets.collision.pin_world import PinWorld
from planner.sets.collision.scan import DEFAULT_TOL, CollisionFreeResult
from planner.sets.collision.scan import clearance as _clearance
from planner.sets.collision.scan import collision_free as _collision_free
from planner.sets.collision.static import StaticClearance, StaticCollisionError, static_pairs
from planner.sets.collision.tables import CollisionData, pair_tables
from planner.sets.collision.world import (
    PerThread,
    QueryScratch,
    is_bvh,
    world_parts,
)

log = logging.getLogger(__name__)

#: Whether new models decide configurations clear by far with the compiled broad phase
#: (`broad`) before the C++ check; the answers are the same either way.
BROAD_PHASE = True


class CollisionModel:
    """Robot collision geometry against obstacles and itself, with certified Ψ scans.

    Build once per scene, then query per pose. Distances are coal signed distances [m];
    obstacle pairs need ``margin``, self pairs ``self_margin``. Per pose and configuration:
    `clearance` (distances at given Ψ), `collision_free_intervals` / `collision_free`
    (certified set of clear Ψ; `planner.sets.feasible` intersects it with the joint limits);
    `clearance_q` for joint vectors (distances), `free_q` for joint vectors (yes/no, in C++,
    `pin_world`). Each `Clearance` says how many coal queries it took. Several threads may
    query one model.

    Args:
        robot: a `planner.robot.model.Robot` with collision geometry.
        obstacles: objects with ``name``, ``placement`` (4, 4) and ``geometry()`` (e.g.
            `planner.sets.obstacles.Obstacle`); meshes are split as in `obstacle_parts`.
        margin: required clearance between robot and obstacles [m], >= 0.
        self_margin: required clearance between robot links [m], >= 0.
        self_collision: check self-collisions at all.
        allowed_collision_pairs: link-name pairs never checked; when given (even empty) it
            replaces the pairs of the SRDF beside the URDF (``<stem>.srdf``) or, without one,
            the automatically found always-touching pairs (adjacent links are never checked).
        n_self_samples: configurations sampled to find always-touching link pairs (no SRDF).
        seed: seed of that sampling.

    Raises:
        PlannerError: the robot's collision meshes could not be loaded.
        InputError: a negative margin, an unknown link name in ``allowed_collision_pairs``, or
            a malformed SRDF; `StaticCollisionError`: a robot link that no joint moves lies
            inside an obstacle.

    Attributes:
        robot, margin, self_margin: as given.
        geometries: `GeometryInfo` of every robot geometry.
        parts: obstacle pieces (`ObstaclePart`).
        pairs: every checked `Pair` (obstacle pairs first, then self pairs); the pairs of a
            never-moving robot geometry and an obstacle are not among them (`static`).
        static: the constant distances of the never-moving robot geometries to the obstacle
            pieces, checked once (`planner.sets.collision.static`).
        skipped_link_pairs: non-adjacent link pairs not checked (override, SRDF or always
            touching).
        tables: `PairTables` derived from the pairs.
        chain: the robot's chain for the compiled placements of `clearance_q` (`chain.Chain`;
            None unless the model is a plain 7-R chain: `Robot.link_placements` then).
    """

    def __init__(
        self,
        robot: Any,
        obstacles: Iterable[Any] = (),
        margin: float = 0.0,
        *,
        self_margin: float = 0.0,
        self_collision: bool = True,
        allowed_collision_pairs: Sequence[Sequence[str]] | None = None,
        n_self_samples: int = SELF_SAMPLES,
        seed: int = 0,
    ) -> None:
        for label, value in (("margin", margin), ("self_margin", self_margin)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise InputError(f"{label}: expected a finite clearance >= 0 [m], got {value!r}")
        self.robot = robot
        self.margin = float(margin)
        self.self_margin = float(self_margin)
        self.geometries = classify_geometry(robot)
        self.parts = world_parts(obstacles, reach_ball(robot))

        G = len(self.geometries)
        gobj = robot.collision_model.geometryObjects
        shapes: list[Any] = [g.geometry for g in gobj] + [p.geometry for p in self.parts]
        surface = [is_bvh(s) for s in shapes]
        surface[G:] = [p.surface_only for p in self.parts]
        self.skipped_link_pairs: tuple[tuple[str, str], ...] = ()
        selfp: list[tuple[int, int]] = []
        if self_collision:
            selfp, self.skipped_link_pairs = self_pairs(
                robot, self.geometries, allowed_collision_pairs, n_self_samples, seed
            )
        self.static: tuple[StaticClearance, ...] = static_pairs(robot, self.geometries, self.parts)
        unchecked = frozenset((c.geometry, c.part) for c in self.static)
        self.pairs: tuple[Pair, ...] = build_pairs(
            self.geometries, self.parts, surface, selfp, unchecked
        )
        self.tables = pair_tables(robot, self.geometries, self.parts, self.pairs, self.margin,
                                  self.self_margin)  # fmt: skip
        self.chain: Chain | None = chain_of(robot)
        fixed: list[FloatArray | None] = [None] * G + [p.placement for p in self.parts]
        self._scratch = PerThread(shapes, fixed, [(p.a, p.b) for p in self.pairs])
        self._cloud = CloudCheck(shapes[:G], self.parts, self.pairs)
        in_cloud = set(self._cloud.pairs)
        pin_pairs = [p for i, p in enumerate(self.pairs) if i not in in_cloud]
        self._pin = PinWorld(robot, self.parts, pin_pairs, self.margin, self.self_margin)
        self.data = CollisionData(
            robot=robot,
            margin=self.margin,
            self_margin=self.self_margin,
            geometries=tuple(self.geometries),
            parts=tuple(self.parts),
            pairs=self.pairs,
            tables=self.tables,
            chain=self.chain,
            scratch=self._scratch.get,
        )
        #: the compiled broad phase of the yes/no checks (`broad.BroadPhase`), or None
        self.broad: BroadPhase | None = None
        if BROAD_PHASE and supported(self.data):
            self.broad = BroadPhase(self.data, in_cloud)
        log.debug(
            "collision model: %d geometries (%d moving, %d general), %d obstacle pieces, "
            "%d pairs (%d vary with psi)",
            G,
            len(self.tables.moving),
            len(self.tables.general),
            len(self.parts),
            len(self.pairs),
            len(self.tables.scan_pairs),
        )

    @classmethod
    def from_scene(cls, scene: Any, robot: Any | None = None, **kwargs: Any) -> CollisionModel:
        """Model of a `planner.app.scene.Scene` (robot loaded from the scene unless given).

        Raises:
            SceneError: ``robot.allowed_collision_pairs`` names an unknown link, or a robot
                link that no joint moves lies inside an obstacle.
        """
        spec = scene.robot
        if robot is None:
            from planner.robot.model import load_robot

            robot = load_robot(spec.urdf, tip=spec.tip, base=spec.base)
        kwargs.setdefault("margin", spec.margin)
        kwargs.setdefault("self_collision", spec.self_collision)
        kwargs.setdefault("allowed_collision_pairs", spec.allowed_collision_pairs)
        try:
            return cls(robot, scene.obstacles, **kwargs)
        except PairError as exc:
            raise SceneError(exc.message, field=f"robot.{exc.field}") from None
        except StaticCollisionError as exc:
            raise SceneError(str(exc), field="obstacles") from None

    def scratch(self) -> QueryScratch:
        """The calling thread's coal objects for querying this model (made on first use)."""
        return self._scratch.get()

    # ---------------------------------------------------------------- queries
    def clearance(self, T: ArrayLike, gc: ArrayLike | GC, psi: ArrayLike) -> Clearance:
        """Minimum signed distance over all checked pairs at arm angles psi (`scan.clearance`).

        Args:
            T: (4, 4) tip pose in the world frame [m].
            gc: configuration (arm, elbow, wrist).
            psi: (N,) arm angles [rad] (a scalar is treated as (1,)).

        Raises:
            UnreachableError: the pose is out of reach.
        """
        return _clearance(self.data, T, gc, psi)

    def clearance_q(self, q: ArrayLike) -> Clearance:
        """Minimum signed distance over all checked pairs for joint vectors q (N, 7) [rad].

        Uses the true (Pinocchio-equivalent) placements of every geometry
        (`checker.clearance_q`).
        """
        return _clearance_q(self.data, q)

    def obstacle_clearance_q(self, q: ArrayLike) -> ObstacleClearance:
        """Exact obstacle clearance of joint vectors q (N, 7) [rad], the free flag (as
        ``clearance_q(q).free``) and, per row, two points attaining the clearance
        (`checker.Witness`: an upper bound of the obstacle clearance at any other q); self
        pairs are only decided yes/no (`checker.obstacle_clearance_q`).

        Raises:
            InputError: q is not (N, 7) (or (7,)) finite joint angles.
        """
        return _obstacle_clearance_q(self.data, q)

    def free_q(self, q: ArrayLike, *, margin: float | None = None) -> NDArray[np.bool_]:
        """(N,) whether joint vectors q (N, 7) [rad] (or one (7,)) are collision-free.

        Free means obstacle clearance >= margin and self clearance >= self_margin, as
        ``clearance_q(q).free``, decided in C++ by Pinocchio and coal (`pin_world.PinWorld`)
        for the configurations the compiled broad phase (`broad`, attribute ``broad``) does not
        already know to be free by far (the answer is the same either way), conservatively: a
        configuration called free has every pair above its required clearance; one whose every
        pair is more than ``pin_world.FREE_SLACK + pin_world.BOUNDARY_TOL`` (12 um) above it is
        called free.

        Args:
            q: joint vectors [rad].
            margin: the obstacle clearance to require [m] instead of the model's (e.g. the
                model's plus a clearance objective's threshold); self pairs keep self_margin.
                A new margin costs ~1 ms once per thread (its geometry data; the 8 most
                recently used are kept).

        Raises:
            InputError: q is not (N, 7) (or (7,)) finite joint angles, or a margin < 0.
        """
        if margin is not None and not (math.isfinite(margin) and margin >= 0.0):
            raise InputError(f"margin: expected a finite clearance >= 0 [m], got {margin!r}")
        qa = check_joints(q)
        if self.broad is None:
            free = self._pin.free(qa, margin)
        else:  # configurations clear by far skip the C++ check (`broad`): the same answer
            free = self.broad.decided(qa, margin)
            rest = np.flatnonzero(~free)
            if rest.size:
                free[rest] = self._pin.free(qa[rest], margin)
        if self._cloud:  # robot-cloud pairs, compiled (`cloud.check`)
            rows = np.flatnonzero(free)
            if rows.size:
                X = placements_q(self.data, qa[rows])[1]
                free[rows] = self._cloud.free(X, self.margin if margin is None else margin)
        return free

    def first_collision_q(self, q: ArrayLike) -> int:
        """Index of the first row of q (N, 7) [rad] that is not collision-free (as `free_q`), or
        -1 if every row is free.

        One C++ loop over the rows in order, stopping at the first collision (later rows are
        not checked): put the rows most likely to collide first (e.g. a motion's states coarse
        to fine).

        Raises:
            InputError: q is not (N, 7) (or (7,)) finite joint angles.
        """
        qa = check_joints(q)
        if self.broad is None:
            k = self._pin.first_collision(qa)
        else:  # decided rows are free (`broad`): the first collision is among the others
            rest = np.flatnonzero(~self.broad.decided(qa))
            j = self._pin.first_collision(qa[rest]) if rest.size else -1
            k = -1 if j < 0 else int(rest[j])
        if self._cloud:  # robot-cloud pairs, compiled, up to the first C++ collision
            upto = qa if k < 0 else qa[:k]
            if len(upto):
                ok = self._cloud.free(placements_q(self.data, upto)[1], self.margin, True)
                if not ok.all():
                    return int(np.argmin(ok))
        return k

    def all_free_q(self, q: ArrayLike) -> bool:
        """Whether every row of q (N, 7) [rad] is collision-free (``first_collision_q(q) < 0``).

        Raises:
            InputError: q is not (N, 7) (or (7,)) finite joint angles.
        """
        return self.first_collision_q(q) < 0

    def collision_free_intervals(
        self,
        T: ArrayLike,
        gc: ArrayLike | GC,
        *,
        margin: float | None = None,
        tol: float = DEFAULT_TOL,
        within: IntervalSet | None = None,
    ) -> IntervalSet:
        """The set of Ψ where every pair is clear (see `scan` for the guarantees).

        Args:
            T: (4, 4) tip pose in the world frame [m].
            gc: configuration (arm, elbow, wrist).
            margin: obstacle clearance [m]; None for the model's.
            tol: width [rad] below which uncertified windows are not split further.
            within: scan only this set (e.g. the joint-limit set); None for the whole circle.

        Raises:
            UnreachableError: the pose is out of reach.
        """
        return _collision_free(self.data, T, gc, margin=margin, tol=tol, within=within).free

    def collision_free(
        self,
        T: ArrayLike,
        gc: ArrayLike | GC,
        *,
        margin: float | None = None,
        tol: float = DEFAULT_TOL,
        within: IntervalSet | None = None,
    ) -> CollisionFreeResult:
        """Like `collision_free_intervals`, with the scanned set, work counters and blocker."""
        return _collision_free(self.data, T, gc, margin=margin, tol=tol, within=within)
