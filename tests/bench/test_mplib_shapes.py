"""bench.mplib_shapes: each grown obstacle is the set of points within the margin of it.

Oracle: coal's distance from a point (a tiny sphere) to the original obstacle; membership in
the union of FCL shapes is decided from their plain geometry (box / sphere / cylinder / capsule
extents, the convex pieces' outward face planes). Every point within the margin must be in
the union, and every point of the union within the margin (cylinders: plus the rim polygon's
sagitta).
"""

from __future__ import annotations

import math

import coal
import numpy as np
import pytest
from bench.mplib_shapes import RIM_SEGMENTS, grown_shapes, outward_hull

from planner.core.poses import pose_from_xyz_rpy
from planner.errors import InputError
from planner.sets.obstacles import Obstacle

MARGIN = 0.02
POSE = pose_from_xyz_rpy([0.4, -0.1, 0.3], [0.3, -0.5, 1.1])
TRIANGLE = np.array([[0.0, 0.0, 0.0], [0.3, 0.02, 0.0], [0.05, 0.2, 0.04]])

OBSTACLES = [
    Obstacle("box", "box", POSE, size=(0.3, 0.1, 0.2)),
    Obstacle("sphere", "sphere", POSE, radius=0.1),
    Obstacle("cylinder", "cylinder", POSE, radius=0.05, length=0.4),
    Obstacle("capsule", "capsule", POSE, radius=0.04, length=0.2),
    Obstacle("tri", "mesh", POSE, vertices=TRIANGLE, faces=np.array([[0, 1, 2]])),
]


def _distance(ob: Obstacle, points: np.ndarray) -> np.ndarray:
    """coal distance [m] from each world point to the obstacle (0 inside or touching)."""
    geom, tf = ob.geometry(), ob.coal_transform()
    probe = coal.Sphere(1e-9)
    out = np.empty(len(points))
    for i, p in enumerate(points):
        req, res = coal.DistanceRequest(), coal.DistanceResult()
        d = coal.distance(geom, tf, probe, coal.Transform3s(np.eye(3), p), req, res)
        out[i] = max(d + 1e-9, 0.0)
    return out


def _inside(shape: dict, points: np.ndarray) -> np.ndarray:
    """Whether each world point lies in the grown shape (its own geometry, 1e-9 slack)."""
    T = np.asarray(shape["pose"])
    local = (points - T[:3, 3]) @ T[:3, :3]
    t = shape["type"]
    if t == "box":
        return np.all(np.abs(local) <= np.asarray(shape["size"]) / 2 + 1e-9, axis=1)
    if t == "sphere":
        return np.linalg.norm(local, axis=1) <= shape["radius"] + 1e-9
    if t == "cylinder":
        return (np.linalg.norm(local[:, :2], axis=1) <= shape["radius"] + 1e-9) & (
            np.abs(local[:, 2]) <= shape["length"] / 2 + 1e-9
        )
    if t == "capsule":
        z = np.clip(local[:, 2], -shape["length"] / 2, shape["length"] / 2)
        axis = np.stack([np.zeros_like(z), np.zeros_like(z), z], axis=1)
        return np.linalg.norm(local - axis, axis=1) <= shape["radius"] + 1e-9
    v, f = np.asarray(shape["vertices"]), np.asarray(shape["faces"])
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    n = np.cross(b - a, c - a)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    side = np.einsum("pk,fk->pf", local, n) - np.einsum("fk,fk->f", a, n)[None]
    return np.all(side <= 1e-9, axis=1)


def _samples(ob: Obstacle, rng: np.random.Generator, n: int = 3000) -> np.ndarray:
    """World points drawn in the obstacle's local bounding box grown by 2.5 margins."""
    if ob.type == "box":
        lo, hi = -np.asarray(ob.size) / 2, np.asarray(ob.size) / 2
    elif ob.type == "mesh":
        lo, hi = TRIANGLE.min(axis=0), TRIANGLE.max(axis=0)
    else:
        r = float(ob.radius)
        h = 0.0 if ob.type == "sphere" else ob.length / 2 + (r if ob.type == "capsule" else 0.0)
        lo, hi = -np.array([r, r, h or r]), np.array([r, r, h or r])
    local = rng.uniform(lo - 2.5 * MARGIN, hi + 2.5 * MARGIN, size=(n, 3))
    return local @ ob.pose[:3, :3].T + ob.pose[:3, 3]


def _in_union(shapes: list[dict], points: np.ndarray) -> np.ndarray:
    return np.any([_inside(sh, points) for sh in shapes], axis=0)


@pytest.mark.parametrize("ob", OBSTACLES, ids=lambda o: o.type)
def test_grown_shapes_are_the_points_within_the_margin(ob: Obstacle) -> None:
    rng = np.random.default_rng(7)
    shapes = grown_shapes([ob], MARGIN)
    assert {s["name"] for s in shapes} == {ob.name}
    pts = _samples(ob, rng)
    d = _distance(ob, pts)
    near = d <= MARGIN
    assert near.sum() > 100 and (~near).sum() > 100  # both kinds were sampled
    inside = _in_union(shapes, pts)
    assert np.all(inside[near]), pts[near & ~inside][:3]
    extra = ob.radius * (1 - math.cos(math.pi / RIM_SEGMENTS)) if ob.type == "cylinder" else 0.0
    assert np.all(d[inside] <= MARGIN + extra + 1e-7), np.max(d[inside])


def test_a_zero_margin_keeps_the_obstacle() -> None:
    shapes = grown_shapes(OBSTACLES, 0.0)
    assert [s["type"] for s in shapes] == ["box", "sphere", "cylinder", "capsule", "mesh"]
    assert shapes[0]["size"] == pytest.approx([0.3, 0.1, 0.2])


def test_outward_hull_is_closed_and_faces_outward() -> None:
    v, f = outward_hull(np.vstack([TRIANGLE, TRIANGLE + [0.0, 0.0, 0.05]]))
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    normals = np.cross(b - a, c - a)
    assert np.all(np.einsum("ij,ij->i", normals, a - v.mean(axis=0)) > 0)
    # a closed surface: every edge is used once in each direction
    edges = {(int(i), int(j)) for tri in f for i, j in zip(tri, np.roll(tri, -1), strict=True)}
    assert all((j, i) in edges for i, j in edges)


def test_mesh_obstacles_and_bad_input() -> None:
    from bench_scenes import REPO

    from planner.app.scene import load_scene

    scene = load_scene(REPO / "configs" / "scenes" / "mesh_bin.yaml")
    shapes = grown_shapes(scene.obstacles, 0.01)
    n_tri = sum(len(o.faces) for o in scene.obstacles if o.type == "mesh")
    assert sum(s["type"] == "convex" for s in shapes) == n_tri > 0  # one prism per triangle
    assert [s["type"] for s in shapes if s["name"] == "floor"] == ["box"] * 3 + ["capsule"] * 12
    flat = grown_shapes(scene.obstacles, 0.0)  # no margin: the mesh itself
    assert [s["type"] for s in flat if s["name"] == "bin"] == ["mesh"]
    with pytest.raises(InputError, match="margin"):
        grown_shapes(scene.obstacles, -0.01)
    with pytest.raises(InputError, match="type 'cone'"):
        grown_shapes([Obstacle("c", "cone", POSE)], 0.01)
