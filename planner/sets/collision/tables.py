"""The index tables a collision model derives from its pairs; the frozen data its queries read."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planner.core.types import FloatArray
from planner.sets.collision.chain import Chain
from planner.sets.collision.checker import (
    BoundTables,
    bound_tables,
)
from planner.sets.collision.pairs import Pair
from planner.sets.collision.world import (
    QueryScratch,
    world_aabb,
)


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


def pair_tables(
    robot: Any,
    geometries: Sequence[Any],
    parts: Sequence[Any],
    pairs: Sequence[Pair],
    margin: float,
    self_margin: float,
) -> PairTables:
    """The index tables of a model's pairs (`PairTables`), derived once when it is built."""
    geoms = geometries
    group = [g.motion for g in geoms] + ["fixed"] * len(parts)
    constant = [group[p.a] == group[p.b] for p in pairs]
    scan_pairs = [i for i, c in enumerate(constant) if not c]
    moving = [g.index for g in geoms if g.motion != "fixed"]
    slot = {k: s for s, k in enumerate(moving)}
    radius = np.array([g.radius for g in geoms])
    boxes = [world_aabb(p.geometry, p.placement) for p in parts]
    lo = np.array([b[0] for b in boxes]).reshape(-1, 3)
    hi = np.array([b[1] for b in boxes]).reshape(-1, 3)
    all_pairs = list(range(len(pairs)))
    swing = [g.index for g in geoms if g.motion == "swing"]
    gobj = robot.collision_model.geometryObjects
    return PairTables(
        required=[margin if p.kind == "obstacle" else self_margin for p in pairs],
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
        placement=np.array([np.asarray(g.placement.homogeneous) for g in gobj]).reshape(-1, 4, 4),
        bounds_scan=bound_tables(pairs, scan_pairs, len(geoms), radius, lo, hi),
        bounds_all=bound_tables(pairs, all_pairs, len(geoms), radius, lo, hi),
    )
