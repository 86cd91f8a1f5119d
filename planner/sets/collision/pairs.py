"""Checked pairs: robot-obstacle pairs and self pairs (adjacent, always-touching links skipped).

Self pairs are the geometry pairs of links more than one joint apart, minus the link pairs
skipped: those of ``allowed_collision_pairs`` when given, else those of the SRDF beside the URDF
(`planner.sets.collision.srdf`), else the pairs found touching in every sampled configuration
(`always_touching_pairs`, computed once per robot).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import coal
import numpy as np

from planner.errors import InputError
from planner.sets.collision.geometry import GeometryInfo, joint_link_names, random_configs
from planner.sets.collision.memo import memo
from planner.sets.collision.srdf import read_disabled_pairs, srdf_path
from planner.sets.collision.world import ObstaclePart, request, transform

log = logging.getLogger(__name__)

#: Configurations sampled to find link pairs that always touch.
SELF_SAMPLES = 2000


class PairError(InputError):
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


def build_pairs(
    geometries: Sequence[GeometryInfo],
    parts: Sequence[ObstaclePart],
    surface: Sequence[bool],
    self_pairs: Sequence[tuple[int, int]],
    unchecked: frozenset[tuple[int, int]] = frozenset(),
) -> tuple[Pair, ...]:
    """Every robot-obstacle pair (geometry-major) but the unchecked ones, then the self pairs.

    Args:
        geometries: robot geometries (objects 0..G-1); parts: obstacle pieces (objects G..).
        surface: per object, whether it is surface-only (a BVH mesh).
        self_pairs: geometry index pairs (a, b) checked against each other.
        unchecked: (geometry index, obstacle piece index) pairs left out (never-moving
            geometry: `planner.sets.collision.static`).
    """
    G = len(geometries)
    pairs = [
        Pair(
            gi,
            G + pi,
            "obstacle",
            (g.link, p.name),
            (g.name, p.name),
            surface[gi] or surface[G + pi],
        )
        for gi, g in enumerate(geometries)
        for pi, p in enumerate(parts)
        if (gi, pi) not in unchecked
    ]
    for a, b in self_pairs:
        ga, gb = geometries[a], geometries[b]
        pairs.append(
            Pair(a, b, "self", (ga.link, gb.link), (ga.name, gb.name), surface[a] or surface[b])
        )
    return tuple(pairs)


def self_pairs(
    robot: Any,
    geometries: Sequence[GeometryInfo],
    allowed: Sequence[Sequence[str]] | None = None,
    n_samples: int = SELF_SAMPLES,
    seed: int = 0,
) -> tuple[list[tuple[int, int]], tuple[tuple[str, str], ...]]:
    """Geometry index pairs checked for self-collision, and the link pairs skipped.

    Args:
        robot: the arm; geometries: its `GeometryInfo` (for error messages).
        allowed: link-name pairs never checked; when given (even empty) it replaces the SRDF or
            the sampled always-touching pairs.
        n_samples, seed: the sampling of `always_touching_pairs` (used without an SRDF).

    Returns:
        (geometry pairs (a, b) in joint order, skipped link pairs: the override as given, else
        the non-adjacent pairs of the SRDF or of the sampling).

    Raises:
        PairError: an override entry is not two known link names.
        InputError: the SRDF is malformed or names an unknown link.
    """
    if allowed is not None:
        skipped = tuple((str(p[0]), str(p[1])) for p in allowed)
        where = [f"allowed_collision_pairs[{i}]" for i in range(len(skipped))]
        joints = _joint_pairs(robot, geometries, skipped, where, PairError)
    else:
        path = srdf_path(Path(robot.urdf_path))
        if path.is_file():
            entries = memo(robot, ("srdf", str(path)), lambda: read_disabled_pairs(path))
            names = [(e.link1, e.link2) for e in entries]
            where = [e.where for e in entries]
            joints = _joint_pairs(robot, geometries, names, where, _input_error)
            skipped = tuple(n for n, (i, j) in zip(names, joints, strict=True) if j - i > 1)
            log.debug("%s: %d link pair(s) skipped besides adjacent ones", path.name, len(skipped))
        else:
            skipped = always_touching_pairs(robot, n_samples, seed)
            joints = _joint_pairs(robot, geometries, skipped, [""] * len(skipped), _input_error)
    skip = set(joints)
    out: list[tuple[int, int]] = []
    for ij, gp in candidate_link_pairs(robot).items():
        if ij not in skip:
            out.extend(gp)
    return out, skipped


def _joint_pairs(
    robot: Any,
    geometries: Sequence[GeometryInfo],
    names: Sequence[Sequence[str]],
    where: Sequence[str],
    fail: Callable[[str, str], InputError],
) -> list[tuple[int, int]]:
    """Joint index pairs (i <= j) of link-name pairs; raises ``fail(where, message)`` if bad."""
    model = robot.model
    out = []
    for pair, at in zip(names, where, strict=True):
        if len(pair) != 2:
            raise fail(at, f"expected [linkA, linkB], got {list(pair)}")
        js = []
        for nm in pair:
            if not model.existFrame(nm):
                known = ", ".join(sorted({g.link for g in geometries}))
                raise fail(at, f"unknown link {nm!r} (links with geometry: {known})")
            js.append(int(model.frames[model.getFrameId(nm)].parentJoint))
        out.append((min(js), max(js)))
    return out


def _input_error(where: str, message: str) -> InputError:
    return InputError(f"{where}: {message}")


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


def candidate_link_pairs(robot: Any) -> dict[tuple[int, int], list[tuple[int, int]]]:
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
    """The sampling behind `always_touching_pairs` (coal queries, not cached)."""
    geoms = robot.collision_model.geometryObjects
    P = np.array([np.asarray(g.placement.homogeneous) for g in geoms])
    joint = [int(g.parentJoint) for g in geoms]
    Q = random_configs(robot, n_samples, seed)
    L = robot.link_placements(Q)
    req, res = request(), coal.DistanceResult()
    names = joint_link_names(robot)
    touching = []
    for (i, j), gpairs in candidate_link_pairs(robot).items():
        always = True
        for t in range(n_samples):
            dmin = math.inf
            for a, b in gpairs:
                res.clear()
                d = coal.distance(
                    geoms[a].geometry,
                    transform(L[t, joint[a]] @ P[a]),
                    geoms[b].geometry,
                    transform(L[t, joint[b]] @ P[b]),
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
