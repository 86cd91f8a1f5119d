"""CollisionModel: the static collision data of one scene (geometry, obstacle pieces, pairs).

The model only holds data that does not change after it is built; the queries are functions
of `checker` (joint vectors) and `scan` (arm angles) that take it. The coal objects a query
mutates (transforms, results) are kept per thread (`world.PerThread`), so several threads may
query one model.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner.core.intervals import IntervalSet
from planner.core.types import FloatArray
from planner.errors import InputError, SceneError
from planner.robot.ik import GC
from planner.sets.collision.chain import Chain, chain_of
from planner.sets.collision.checker import (
    BoundTables,
    Clearance,
    ObstacleClearance,
    bound_tables,
    check_joints,
)
from planner.sets.collision.checker import clearance_q as _clearance_q
from planner.sets.collision.checker import obstacle_clearance_q as _obstacle_clearance_q
from planner.sets.collision.geometry import classify_geometry
from planner.sets.collision.pairs import SELF_SAMPLES, Pair, PairError, build_pairs, self_pairs
from planner.sets.collision.pin_world import PinWorld
from planner.sets.collision.scan import DEFAULT_TOL, CollisionFreeResult
from planner.sets.collision.scan import clearance as _clearance
from planner.sets.collision.scan import collision_free as _collision_free
from planner.sets.collision.static import StaticClearance, StaticCollisionError, static_pairs
from planner.sets.collision.world import (
    PerThread,
    QueryScratch,
    is_bvh,
    world_aabb,
    world_parts,
)

log = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class PairTables:
    """Index tables derived from the pairs once per model (read by the checker and the scan).

    Lists rather than tuples where numpy indexes with them (a tuple index is not fancy).

    Attributes:
        required: per pair, the clearance it needs [m] (margin or self margin).
        constant: per pair, whether its distance does not vary with Ψ (both ends move alike).
        scan_pairs: indices of the pairs that vary with Ψ; all_pairs: every pair index.
        moving: robot geometries that move with Ψ (column order of `pose.placements`).
        swing, general: the moving ones that swing rigidly, resp. ride on a general carrier.
        all_swing: every moving geometry swings.
        slot: geometry index -> its column in ``moving``.
        column: pair index -> its column in ``scan_pairs``.
        movers: per pair, (geometry index, slot) of its moving members.
        surface: per pair, whether a member is surface-only (BVH).
        joint: per robot geometry, its Pinocchio joint (also as an array, joint_index);
            placement: (G, 4, 4) in that joint.
        bounds_scan, bounds_all: `checker.bound_tables` of scan_pairs and of all pairs.
    """

    required: list[float]
    constant: list[bool]
    scan_pairs: list[int]
    all_pairs: list[int]
    moving: list[int]
    swing: list[int]
    general: list[int]
    all_swing: bool
    slot: dict[int, int]
    column: dict[int, int]
    movers: list[tuple[tuple[int, int], ...]]
    surface: list[bool]
    joint: list[int]
    joint_index: NDArray[np.int64]
    placement: FloatArray
    bounds_scan: BoundTables
    bounds_all: BoundTables


@dataclass(frozen=True, eq=False)
class CollisionData:
    """What the low-level queries (`checker`, `scan`, `pose`, `evaluate`) read of a collision
    model: its static data, fixed when the model is built (`CollisionModel.data`).

    Attributes:
        robot: the `planner.robot.model.Robot` the geometry belongs to.
        margin, self_margin: required clearance to obstacles and between links [m].
        geometries: `GeometryInfo` of every robot geometry.
        parts: obstacle pieces (`ObstaclePart`).
        pairs: every checked `Pair` (obstacle pairs first, then self pairs).
        tables: `PairTables` derived from the pairs.
        data: the same, frozen (`CollisionData`): what the low-level queries take.
        chain: the compiled placements' chain (`chain.Chain`) or None.
        scratch: () -> the calling thread's coal objects (`world.QueryScratch`).
    """

    robot: Any
    margin: float
    self_margin: float
    geometries: tuple[Any, ...]
    parts: tuple[Any, ...]
    pairs: tuple[Pair, ...]
    tables: PairTables
    chain: Chain | None
    scratch: Callable[[], QueryScratch]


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
        self.parts = world_parts(obstacles)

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
        self.tables = self._tables()
        self.chain: Chain | None = chain_of(robot)
        fixed: list[FloatArray | None] = [None] * G + [p.placement for p in self.parts]
        self._scratch = PerThread(shapes, fixed, [(p.a, p.b) for p in self.pairs])
        self._pin = PinWorld(robot, self.parts, self.pairs, self.margin, self.self_margin)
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

    def _tables(self) -> PairTables:
        geoms, pairs = self.geometries, self.pairs
        group = [g.motion for g in geoms] + ["fixed"] * len(self.parts)
        constant = [group[p.a] == group[p.b] for p in pairs]
        scan_pairs = [i for i, c in enumerate(constant) if not c]
        moving = [g.index for g in geoms if g.motion != "fixed"]
        slot = {k: s for s, k in enumerate(moving)}
        radius = np.array([g.radius for g in geoms])
        boxes = [world_aabb(p.geometry, p.placement) for p in self.parts]
        lo = np.array([b[0] for b in boxes]).reshape(-1, 3)
        hi = np.array([b[1] for b in boxes]).reshape(-1, 3)
        all_pairs = list(range(len(pairs)))
        swing = [g.index for g in geoms if g.motion == "swing"]
        gobj = self.robot.collision_model.geometryObjects
        return PairTables(
            required=[self.margin if p.kind == "obstacle" else self.self_margin for p in pairs],
            constant=constant,
            scan_pairs=scan_pairs,
            all_pairs=all_pairs,
            moving=moving,
            swing=swing,
            general=[g.index for g in geoms if g.motion not in ("fixed", "swing")],
            all_swing=swing == moving,
            slot=slot,
            column={i: c for c, i in enumerate(scan_pairs)},
            movers=[tuple((k, slot[k]) for k in (p.a, p.b) if k in slot) for p in pairs],
            surface=[p.surface_only for p in pairs],
            joint=[int(g.parentJoint) for g in gobj],
            joint_index=np.array([int(g.parentJoint) for g in gobj], dtype=np.int64),
            placement=np.array([np.asarray(g.placement.homogeneous) for g in gobj]).reshape(
                -1, 4, 4
            ),
            bounds_scan=bound_tables(pairs, scan_pairs, len(geoms), radius, lo, hi),
            bounds_all=bound_tables(pairs, all_pairs, len(geoms), radius, lo, hi),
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
        ``clearance_q(q).free``, decided in C++ by Pinocchio and coal (`pin_world.PinWorld`),
        conservatively: a configuration called free has every pair above its required
        clearance; one whose every pair is more than ``pin_world.FREE_SLACK +
        pin_world.BOUNDARY_TOL`` (12 um) above it is called free.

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
        return self._pin.free(check_joints(q), margin)

    def first_collision_q(self, q: ArrayLike) -> int:
        """Index of the first row of q (N, 7) [rad] that is not collision-free (as `free_q`), or
        -1 if every row is free.

        One C++ loop over the rows in order, stopping at the first collision (later rows are
        not checked): put the rows most likely to collide first (e.g. a motion's states coarse
        to fine).

        Raises:
            InputError: q is not (N, 7) (or (7,)) finite joint angles.
        """
        return self._pin.first_collision(check_joints(q))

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
