"""The scene's obstacles for mplib: FCL shapes of each obstacle grown by the margin (JSON-ready).

mplib's collision checks are binary (FCL ``collide``): it has no clearance margin. The nearest a
peer can come to the project's rule (every obstacle at least ``margin`` away) is to plan among
the obstacles grown by the margin: each obstacle's Minkowski sum with a ball of radius
``margin``, built as a union of FCL primitives:

- sphere, capsule: radius + margin (exact);
- box: three boxes, each grown by 2 margin along one axis, and a capsule of radius margin
  along each of the 12 edges (exact: the capsules' caps are the rounded corners);
- mesh: per triangle, the prism of the triangle moved by ± margin along its normal, and a
  capsule of radius margin along each (distinct) edge (exact);
- cylinder: the cylinder with radius + margin, the cylinder with length + 2 margin, and each
  rim's rounded edge as ``RIM_SEGMENTS`` capsules along a polygon inscribed in the rim, their
  radius margin + the polygon's sagitta (contains the exact sum, at most that sagitta more:
  0.5 mm for the 6 cm pillar);
- a zero margin: the obstacle itself (a mesh as an FCL BVH model).

The project's own check of every mplib result, with coal and the true margin, stays the judge
(`bench.mplib_runners`).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planner.errors import InputError

__all__ = ["RIM_SEGMENTS", "grown_shapes", "outward_hull"]

#: Capsules per rim of a grown cylinder.
RIM_SEGMENTS = 24


def outward_hull(points: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.int32]]:
    """The convex hull of points: (vertices (V, 3), triangles (F, 3) wound outward)."""
    from scipy.spatial import ConvexHull

    pts = np.asarray(points, dtype=float)
    hull = ConvexHull(pts)
    used = np.unique(hull.simplices)
    index = -np.ones(len(pts), dtype=int)
    index[used] = np.arange(used.size)
    vertices = pts[used]
    faces = index[hull.simplices]
    centre = vertices.mean(axis=0)
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    outward = np.einsum("ij,ij->i", np.cross(b - a, c - a), a - centre) > 0.0
    faces[~outward] = faces[~outward][:, ::-1]
    return vertices, faces.astype(np.int32)


def _frame(centre: NDArray[np.float64], axis: NDArray[np.float64]) -> NDArray[np.float64]:
    """A 4x4 pose at centre whose z axis is along axis (a unit vector)."""
    z = axis / np.linalg.norm(axis)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x, np.cross(z, x), z])
    T[:3, 3] = centre
    return T


def _edge_capsule(
    pose: NDArray[np.float64], a: NDArray[np.float64], b: NDArray[np.float64], radius: float
) -> dict[str, Any]:
    """A capsule of `radius` around the segment a-b (obstacle-local points) in world specs."""
    local = _frame((a + b) / 2, b - a)
    return {
        "type": "capsule",
        "pose": (pose @ local).tolist(),
        "radius": radius,
        "length": float(np.linalg.norm(b - a)),
    }


def _grown_box(pose: NDArray[np.float64], size: NDArray[np.float64], m: float) -> list[dict]:
    out: list[dict[str, Any]] = []
    for k in range(3):
        grown = size.copy()
        grown[k] += 2 * m
        out.append({"type": "box", "pose": pose.tolist(), "size": grown.tolist()})
    corners = np.array(list(itertools.product((-0.5, 0.5), repeat=3))) * size
    for i, j in itertools.combinations(range(8), 2):
        if np.count_nonzero(corners[i] != corners[j]) == 1:  # the 12 edges
            out.append(_edge_capsule(pose, corners[i], corners[j], m))
    return out


def _grown_cylinder(pose: NDArray[np.float64], r: float, length: float, m: float) -> list[dict]:
    out: list[dict[str, Any]] = [
        {"type": "cylinder", "pose": pose.tolist(), "radius": r + m, "length": length},
        {"type": "cylinder", "pose": pose.tolist(), "radius": r, "length": length + 2 * m},
    ]
    n = RIM_SEGMENTS
    sagitta = r * (1.0 - math.cos(math.pi / n))
    angles = 2 * math.pi * np.arange(n + 1) / n
    for z in (-length / 2, length / 2):
        ring = np.column_stack([r * np.cos(angles), r * np.sin(angles), np.full(n + 1, z)])
        for a, b in itertools.pairwise(ring):
            out.append(_edge_capsule(pose, a, b, m + sagitta))
    return out


def _grown_mesh(
    pose: NDArray[np.float64], vertices: NDArray[np.float64], faces: NDArray[np.int64], m: float
) -> list[dict]:
    out: list[dict[str, Any]] = []
    edges: set[tuple[int, int]] = set()
    for tri in faces:
        p = vertices[tri]
        normal = np.cross(p[1] - p[0], p[2] - p[0])
        area2 = float(np.linalg.norm(normal))
        if area2 > 1e-12:
            n = normal / area2
            v, f = outward_hull(np.vstack([p + m * n, p - m * n]))
            out.append(
                {
                    "type": "convex",
                    "pose": pose.tolist(),
                    "vertices": v.tolist(),
                    "faces": f.tolist(),
                }
            )
        for i, j in ((0, 1), (1, 2), (2, 0)):
            edges.add((min(tri[i], tri[j]), max(tri[i], tri[j])))
    for i, j in sorted(edges):
        if np.linalg.norm(vertices[j] - vertices[i]) > 0.0:
            out.append(_edge_capsule(pose, vertices[i], vertices[j], m))
        else:
            out.append(
                {
                    "type": "sphere",
                    "pose": (pose @ _frame(vertices[i], np.ones(3))).tolist(),
                    "radius": m,
                }
            )
    return out


def grown_shapes(obstacles: Sequence[Any], margin: float) -> list[dict[str, Any]]:
    """JSON-ready FCL shape specs whose union is the scene's obstacles grown by `margin`.

    Args:
        obstacles: the scene's `planner.sets.obstacles.Obstacle` objects.
        margin: the scene's obstacle clearance margin [m], >= 0.

    Returns:
        Dicts with ``name`` (the obstacle's), ``type`` (box, sphere, cylinder, capsule, convex,
        mesh), ``pose`` (4x4 world pose of the shape's frame, nested lists; cylinders and
        capsules along their local z) and the dimensions (``size``; ``radius``; ``radius,
        length``; ``vertices, faces``) [m].

    Raises:
        InputError: a negative margin or an obstacle type this mapping does not know.
    """
    m = float(margin)
    if not m >= 0.0:
        raise InputError(f"margin: expected a clearance >= 0 m, got {margin!r}")
    out: list[dict[str, Any]] = []
    for ob in obstacles:
        pose = np.asarray(ob.pose, dtype=float)
        if ob.type == "box":
            size = np.asarray(ob.size, dtype=float)
            specs = (
                _grown_box(pose, size, m)
                if m > 0
                else [{"type": "box", "pose": pose.tolist(), "size": size.tolist()}]
            )
        elif ob.type in ("sphere", "capsule"):
            specs = [{"type": ob.type, "pose": pose.tolist(), "radius": float(ob.radius) + m}]
            if ob.type == "capsule":
                specs[0]["length"] = float(ob.length)
        elif ob.type == "cylinder":
            r, length = float(ob.radius), float(ob.length)
            specs = (
                _grown_cylinder(pose, r, length, m)
                if m > 0
                else [{"type": "cylinder", "pose": pose.tolist(), "radius": r, "length": length}]
            )
        elif ob.type == "mesh":
            vertices = np.asarray(ob.vertices, dtype=float)
            faces = np.asarray(ob.faces, dtype=int)
            specs = (
                _grown_mesh(pose, vertices, faces, m)
                if m > 0
                else [
                    {
                        "type": "mesh",
                        "pose": pose.tolist(),
                        "vertices": vertices.tolist(),
                        "faces": faces.tolist(),
                    }
                ]
            )
        else:
            raise InputError(
                f"obstacle {ob.name!r}: type {ob.type!r} has no FCL shape here "
                "(expected box, sphere, cylinder, capsule or mesh)"
            )
        out += [dict(spec, name=ob.name) for spec in specs]
    return out
