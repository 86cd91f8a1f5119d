"""Checked pairs: robot-obstacle pairs and self pairs (adjacent, always-touching links skipped)."""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Any

import coal
import numpy as np

from planner.errors import InputError
from planner.sets.collision.geometry import _link_names, _rng_configs
from planner.sets.collision.memo import memo
from planner.sets.collision.world import _request, _transform

log = logging.getLogger(__name__)

#: Configurations sampled to find link pairs that always touch.
SELF_SAMPLES = 2000


class _PairError(InputError):
    """A bad entry of ``allowed_collision_pairs`` (field name kept for SceneError)."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(f"{field}: {message}")
        self.field = field
        self.message = message


@dataclass(frozen=True)
class Pair:
    """A checked pair. Objects 0..G-1 are robot geometries, G.. are obstacle parts.

    Attributes:
        a, b: object indices.
        kind: "obstacle" or "self".
        names: (link or obstacle name, link or obstacle name).
        geometry_names: the two geometry (or obstacle) names.
        surface_only: a member is a BVH (no penetration depth from coal).
    """

    a: int
    b: int
    kind: str
    names: tuple[str, str]
    geometry_names: tuple[str, str]
    surface_only: bool


def always_touching_pairs(
    robot: Any, n_samples: int = SELF_SAMPLES, seed: int = 0
) -> tuple[tuple[str, str], ...]:
    """Non-adjacent link pairs whose geometries touch in every sampled configuration.

    Args:
        robot: the arm.
        n_samples: random in-limit configurations to test (seeded).
        seed: random seed.

    Returns:
        (link name, link name) pairs, in joint order; such pairs are never checked.
    """
    return memo(
        robot, ("touching", n_samples, seed), lambda: _always_touching(robot, n_samples, seed)
    )


def _candidate_link_pairs(robot: Any) -> dict[tuple[int, int], list[tuple[int, int]]]:
    """Non-adjacent joint pairs (i < j, j - i > 1) -> geometry index pairs."""
    by_joint: dict[int, list[int]] = {}
    for k, go in enumerate(robot.collision_model.geometryObjects):
        by_joint.setdefault(int(go.parentJoint), []).append(k)
    joints = sorted(by_joint)
    out: dict[tuple[int, int], list[tuple[int, int]]] = {}
    for x, i in enumerate(joints):
        for j in joints[x + 1 :]:
            if j - i > 1:
                out[(i, j)] = [(a, b) for a in by_joint[i] for b in by_joint[j]]
    return out


def _always_touching(robot: Any, n_samples: int, seed: int) -> tuple[tuple[str, str], ...]:
    geoms = robot.collision_model.geometryObjects
    P = np.array([np.asarray(g.placement.homogeneous) for g in geoms])
    joint = [int(g.parentJoint) for g in geoms]
    Q = _rng_configs(robot, n_samples, seed)
    L = robot.link_placements(Q)
    req, res = _request(), coal.DistanceResult()
    names = _link_names(robot)
    touching = []
    for (i, j), gpairs in _candidate_link_pairs(robot).items():
        always = True
        for t in range(n_samples):
            dmin = math.inf
            for a, b in gpairs:
                res.clear()
                d = coal.distance(
                    geoms[a].geometry,
                    _transform(L[t, joint[a]] @ P[a]),
                    geoms[b].geometry,
                    _transform(L[t, joint[b]] @ P[b]),
                    req,
                    res,
                )
                dmin = min(dmin, d)
            if dmin > 0.0:
                always = False
                break
        if always:
            touching.append((names.get(i, f"link{i}"), names.get(j, f"link{j}")))
    if touching:
        log.info("link pairs touching in all %d samples (not checked): %s", n_samples, touching)
    return tuple(touching)
