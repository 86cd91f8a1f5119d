"""The scene's obstacles for mplib: FCL shape specs grown by the clearance margin (JSON-ready).

mplib's collision checks are binary (FCL ``collide``): it has no clearance margin. The nearest a
peer can come to the project's rule (every obstacle at least ``margin`` away) is to plan among
obstacles grown by the margin, i.e. shapes that contain each obstacle's Minkowski sum with a
ball of radius ``margin``:

- sphere and capsule: radius + margin (exactly the Minkowski sum);
- cylinder: radius + margin, length + 2 margin (contains it; the rims are not rounded);
- box: every side + 2 margin (contains it; the edges and corners are not rounded, so up to
  (√3 - 1) margin more is taken there);
- mesh: one convex piece per triangle, the hull of the triangle's corners moved by
  margin x (±1, ±1, ±1) (the triangle's Minkowski sum with a cube, which contains the ball);
  with a zero margin, the mesh itself (an FCL BVH model).

The grown shapes are conservative (they never let mplib pass closer than the margin at the
configurations it checks); the project's own check of every mplib result, with coal and the
true margin, stays the judge (`bench.mplib_runners`).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planner.errors import InputError

__all__ = ["CUBE_CORNERS", "grown_shapes", "grown_triangle"]

#: The eight corners of the cube [-1, 1]^3.
CUBE_CORNERS = np.array(list(itertools.product((-1.0, 1.0), repeat=3)))


def grown_triangle(
    corners: NDArray[np.float64], margin: float
) -> tuple[NDArray[np.float64], NDArray[np.int32]]:
    """The convex hull of a triangle's Minkowski sum with the cube of half side `margin`.

    Args:
        corners: (3, 3) triangle corners [m].
        margin: half side of the cube [m], >= 0.

    Returns:
        (vertices (V, 3), faces (F, 3)): the hull's vertices and its triangles, each wound
        counter-clockwise seen from outside (outward normals, as FCL's Convex expects).
    """
    from scipy.spatial import ConvexHull

    pts = (np.asarray(corners, dtype=float)[:, None, :] + margin * CUBE_CORNERS[None]).reshape(
        -1, 3
    )
    if margin == 0.0:
        raise InputError("grown_triangle: a zero margin leaves a flat triangle, not a solid")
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


def grown_shapes(obstacles: Sequence[Any], margin: float) -> list[dict[str, Any]]:
    """JSON-ready FCL shape specs of the scene's obstacles, grown by `margin`.

    Args:
        obstacles: the scene's `planner.sets.obstacles.Obstacle` objects.
        margin: the scene's obstacle clearance margin [m], >= 0.

    Returns:
        One dict per FCL shape: ``name``, ``type`` (box, sphere, cylinder, capsule, convex,
        mesh), ``pose`` (4x4 world pose of the shape's frame, as nested lists) and its
        dimensions (``size``; ``radius``; ``radius, length``; ``vertices, faces``) [m].

    Raises:
        InputError: a negative margin or an obstacle type this mapping does not know.
    """
    m = float(margin)
    if not m >= 0.0:
        raise InputError(f"margin: expected a clearance >= 0 m, got {margin!r}")
    out: list[dict[str, Any]] = []
    for ob in obstacles:
        base = {"name": ob.name, "pose": np.asarray(ob.pose, dtype=float).tolist()}
        if ob.type == "box":
            out.append(dict(base, type="box", size=[float(v) + 2 * m for v in ob.size]))
        elif ob.type == "sphere":
            out.append(dict(base, type="sphere", radius=float(ob.radius) + m))
        elif ob.type == "cylinder":
            out.append(
                dict(
                    base,
                    type="cylinder",
                    radius=float(ob.radius) + m,
                    length=float(ob.length) + 2 * m,
                )
            )
        elif ob.type == "capsule":
            out.append(
                dict(base, type="capsule", radius=float(ob.radius) + m, length=float(ob.length))
            )
        elif ob.type == "mesh":
            vertices = np.asarray(ob.vertices, dtype=float)
            faces = np.asarray(ob.faces, dtype=int)
            if m == 0.0:  # nothing to grow: the mesh itself
                out.append(
                    dict(base, type="mesh", vertices=vertices.tolist(), faces=faces.tolist())
                )
                continue
            for tri in faces:
                v, f = grown_triangle(vertices[tri], m)
                out.append(dict(base, type="convex", vertices=v.tolist(), faces=f.tolist()))
        else:
            raise InputError(
                f"obstacle {ob.name!r}: type {ob.type!r} has no FCL shape here "
                "(expected box, sphere, cylinder, capsule or mesh)"
            )
    return out
