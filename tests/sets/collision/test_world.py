"""Tests for sets.collision.world: obstacles as coal pieces (meshes split, BVH contacts)."""

from __future__ import annotations

from typing import Any

import coal
import numpy as np
import pytest
import trimesh

from planner.app.scene import load_scene
from planner.robot.model import Robot
from planner.sets.collision import CONTACT_EPS, CollisionModel, obstacle_parts
from planner.sets.obstacles import Obstacle

from .helpers import SCENES, T_at, make_bin_mesh


def test_mesh_obstacles(iiwa: Robot) -> None:
    sc = load_scene(SCENES / "mesh_bin.yaml")
    parts = obstacle_parts(sc.obstacle("bin"))
    assert len(parts) == 5 and not any(p.surface_only for p in parts)
    assert all(isinstance(p.geometry, coal.Convex) for p in parts)
    # a non-convex mesh (torus) stays a BVH; contact counts as collision
    tor = trimesh.creation.torus(major_radius=0.2, minor_radius=0.05)
    q = np.array([0.2, 0.7, -0.3, -1.4, 0.5, 0.8, 0.1])
    E = iiwa.link_placements(q)[4, :3, 3]
    ring = Obstacle(
        "ring",
        "mesh",
        pose=T_at(E[0] + 0.2, E[1], E[2]),
        vertices=np.asarray(tor.vertices),
        faces=np.asarray(tor.faces),
    )
    (part,) = obstacle_parts(ring)
    assert part.surface_only
    m = CollisionModel(iiwa, [ring], self_collision=False)
    assert m.clearance_q(q).obstacle_distance[0] <= -CONTACT_EPS
    far = Obstacle(
        "ring",
        "mesh",
        pose=T_at(E[0] + 0.6, E[1], E[2]),
        vertices=np.asarray(tor.vertices),
        faces=np.asarray(tor.faces),
    )
    assert CollisionModel(iiwa, [far], self_collision=False).clearance_q(q).distance[0] > 0.05


def test_shipped_bin_mesh_is_reproducible() -> None:
    shipped: Any = trimesh.load(SCENES / "meshes" / "bin.stl", force="mesh")
    made = make_bin_mesh()
    assert shipped.faces.shape == made.faces.shape
    np.testing.assert_allclose(shipped.bounds, made.bounds, atol=1e-6)
    assert shipped.volume == pytest.approx(made.volume, rel=1e-6)
