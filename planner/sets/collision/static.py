"""Robot geometry that never moves, against the obstacles: checked once, then never again.

A geometry fixed to the base (before the first joint), or a shape of link 1 symmetric about
the first joint axis, occupies the same space in every configuration (carrier 0 in
`planner.sets.collision.geometry`). Its distance to an obstacle is a constant of the scene:
it cannot make one arm angle better than another, so it must not drive the margin objective
or the plan's reported clearance, and the margin cannot be asked of it (a floor the base
stands on would make every configuration "in collision"). Such a pair is checked once when the
model is built: resting on the obstacle (touching) is allowed, being inside it is a scene
error naming the pair.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple

import coal
import numpy as np

from planner.errors import InputError
from planner.sets.collision.geometry import GeometryInfo
from planner.sets.collision.world import ObstaclePart, query, request, transform

__all__ = ["CONTACT_TOLERANCE_M", "StaticClearance", "StaticCollisionError", "static_pairs"]

#: Penetration [m] still read as resting on an obstacle (coal's EPA depth tolerance is 1e-6).
CONTACT_TOLERANCE_M = 1e-6


class StaticClearance(NamedTuple):
    """The constant distance of a never-moving robot geometry to an obstacle piece.

    Attributes:
        geometry: index of the robot geometry; part: index of the obstacle piece.
        link: the robot link's name; obstacle: the obstacle's name.
        distance: signed distance [m] (about 0 when resting on it).
    """

    geometry: int
    part: int
    link: str
    obstacle: str
    distance: float


class StaticCollisionError(InputError):
    """A robot link that cannot move lies inside an obstacle (every configuration collides).

    Attributes:
        link: the robot link; obstacle: the obstacle; depth: how deep [m].
    """

    def __init__(self, link: str, obstacle: str, depth: float) -> None:
        super().__init__(
            f"the robot's {link}, whose collision shape no joint moves, lies {1000 * depth:.1f}"
            f" mm inside obstacle {obstacle!r} (resting on it is allowed): move the obstacle "
            "or robot.base"
        )
        self.link, self.obstacle, self.depth = link, obstacle, depth


def static_pairs(
    robot: Any, geometries: Sequence[GeometryInfo], parts: Sequence[ObstaclePart]
) -> tuple[StaticClearance, ...]:
    """The never-moving robot geometries' distances to every obstacle piece, checked.

    Args:
        robot: the arm (its collision model and link placements).
        geometries: its classified geometries; parts: the obstacle pieces.

    Returns:
        One entry per (never-moving geometry, obstacle piece), geometry-major.

    Raises:
        StaticCollisionError: such a geometry lies inside an obstacle by more than
            CONTACT_TOLERANCE_M.
    """
    static = [g for g in geometries if g.carrier == 0]
    if not static or not parts:
        return ()
    gobj = robot.collision_model.geometryObjects
    L = robot.link_placements(np.zeros((1, 7)))[0]  # any configuration: these never move
    req, res = request(), coal.DistanceResult()
    out = []
    for g in static:
        X = L[g.joint] @ np.asarray(gobj[g.index].placement.homogeneous, dtype=float)
        for k, p in enumerate(parts):
            args = (gobj[g.index].geometry, transform(X), p.geometry, transform(p.placement))
            d = query(args, req, res, p.surface_only)
            allowed = CONTACT_TOLERANCE_M + getattr(p.geometry, "contact_allowance", 0.0)
            if d < -allowed and not p.surface_only:  # a mesh surface: contact only
                raise StaticCollisionError(g.link, p.name, -d)
            out.append(StaticClearance(g.index, k, g.link, p.name, d))
    return tuple(out)
