"""Robot-obstacle and self-collision distances per arm angle, and certified collision-free Ψ sets.

Modules, each importing only those before it: `memo` (the per-robot cache), `cloud` (point-cloud
obstacles as balls about voxel centres: a compiled branch and bound, in `cloud.kernels`),
`world` (obstacles as coal pieces, coal query helpers, per-thread scratch objects), `geometry`
(how each robot geometry moves with Ψ: carriers), `srdf` (disabled pairs from an SRDF), `pairs`
(which pairs are checked), `checker` (distances over joint vectors), `motion` (per-pair Ψ speed
bounds: relative twists, joint-rate windows), `radii` (set speeds of shapes about lines), `pose`
(per-pose context, placements at any Ψ), `kernels` (compiled placements and speed tables for
general carriers, loaded only for them), `evaluate` (one level of samples of the scan), `scan`
(the certified Ψ scan), `cloud.check` (yes/no checks of the cloud pairs, compiled), `pin_world`
(the scene as a Pinocchio GeometryModel: yes/no checks of joint vectors in C++), `tables`
(the pairs' index tables and the frozen data the queries read), `model` (`CollisionModel`, the
static data of a scene).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from planner.sets.collision.checker import Clearance
    from planner.sets.collision.geometry import (
        INVARIANCE_TOL,
        GeometryInfo,
        arm_points,
        classify_geometry,
        link_motion,
    )
    from planner.sets.collision.model import CollisionModel
    from planner.sets.collision.pairs import SELF_SAMPLES, Pair, always_touching_pairs
    from planner.sets.collision.scan import (
        DEFAULT_TOL,
        INITIAL_STEP,
        SPLIT,
        CollisionFreeResult,
        ScanStats,
    )
    from planner.sets.collision.world import (
        CONTACT_EPS,
        GJK_TOLERANCE,
        ObstaclePart,
        obstacle_parts,
    )

__all__ = [
    "CONTACT_EPS",
    "Clearance",
    "CollisionFreeResult",
    "CollisionModel",
    "DEFAULT_TOL",
    "GJK_TOLERANCE",
    "GeometryInfo",
    "INITIAL_STEP",
    "INVARIANCE_TOL",
    "ObstaclePart",
    "Pair",
    "SELF_SAMPLES",
    "SPLIT",
    "ScanStats",
    "always_touching_pairs",
    "arm_points",
    "classify_geometry",
    "link_motion",
    "obstacle_parts",
]

# The names are loaded on first use (PEP 562): importing a submodule, e.g. the compiled kernels
# that the wheel build compiles without coal and Pinocchio, does not import them all.
_WHERE = {
    "CONTACT_EPS": "planner.sets.collision.world",
    "Clearance": "planner.sets.collision.checker",
    "CollisionFreeResult": "planner.sets.collision.scan",
    "CollisionModel": "planner.sets.collision.model",
    "DEFAULT_TOL": "planner.sets.collision.scan",
    "GJK_TOLERANCE": "planner.sets.collision.world",
    "GeometryInfo": "planner.sets.collision.geometry",
    "INITIAL_STEP": "planner.sets.collision.scan",
    "INVARIANCE_TOL": "planner.sets.collision.geometry",
    "ObstaclePart": "planner.sets.collision.world",
    "Pair": "planner.sets.collision.pairs",
    "SELF_SAMPLES": "planner.sets.collision.pairs",
    "SPLIT": "planner.sets.collision.scan",
    "ScanStats": "planner.sets.collision.scan",
    "always_touching_pairs": "planner.sets.collision.pairs",
    "arm_points": "planner.sets.collision.geometry",
    "classify_geometry": "planner.sets.collision.geometry",
    "link_motion": "planner.sets.collision.geometry",
    "obstacle_parts": "planner.sets.collision.world",
}


def __getattr__(name: str) -> Any:
    import importlib

    try:
        where = _WHERE[name]
    except KeyError:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    return getattr(importlib.import_module(where), name)
