"""Point-cloud obstacles: voxel balls against brute force over the points, scans, C++ checks."""

from __future__ import annotations

import math

import coal
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from planner.core.poses import pose_from_xyz_rpy
from planner.errors import SceneError
from planner.robot.ik import GC
from planner.robot.model import load_robot
from planner.sets.collision import CollisionModel
from planner.sets.collision.cloud import CloudShape, reach_ball
from planner.sets.collision.geometry import random_configs
from planner.sets.obstacles import Obstacle
from planner.sets.voxels import BALL_FACTOR, voxel_centres

from .cloud_oracle import _shape_distance, min_point_distance

RES = 0.02


def _wall_points(rng: np.random.Generator, n: int = 20_000) -> np.ndarray:
    """A wall at x = 0.45 m (y in [-0.6, 0.6], z in [0, 1.1]) with a ball of points before it."""
    wall = np.c_[0.45 + rng.normal(0, 0.003, n), rng.uniform(-0.6, 0.6, n), rng.uniform(0, 1.1, n)]
    v = rng.normal(size=(n // 4, 3))
    ball = 0.08 * v / np.linalg.norm(v, axis=1)[:, None] + [0.3, 0.3, 0.6]
    return np.vstack([wall, ball])


def _cloud(pts: np.ndarray, res: float = RES, pose: np.ndarray | None = None) -> Obstacle:
    T = np.eye(4) if pose is None else pose
    local = (pts - T[:3, 3]) @ T[:3, :3]
    return Obstacle(
        "scan", "pointcloud", pose=T, resolution=res, points=voxel_centres(local, res),
        cloud_counts=(len(pts), 0),
    )  # fmt: skip


def test_voxel_balls_hold_every_point() -> None:
    rng = np.random.default_rng(0)
    pts = rng.uniform(-0.3, 0.3, (5000, 3))
    c = voxel_centres(pts, 0.05)
    assert len(c) < len(pts)
    d = np.linalg.norm(pts[:, None] - c[None], axis=2).min(axis=1)
    assert d.max() <= BALL_FACTOR * 0.05 + 1e-12
    # every centre is the centre of a cube holding a point
    k = np.floor(pts / 0.05).astype(int)
    assert len(np.unique(k, axis=0)) == len(c)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_distance_matches_brute_force_over_balls_and_bounds_points(seed: int) -> None:
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-0.2, 0.2, (3000, 3)) * [1, 1, 0.1] + [0.5, 0, 0.5]
    pose = pose_from_xyz_rpy([0.1, -0.2, 0.05], [0.3, -0.2, 1.0])
    ob = _cloud(pts @ pose[:3, :3].T + pose[:3, 3], 0.01, pose)
    shape = CloudShape(ob.points, 0.01, pose)
    centres_w = ob.points @ pose[:3, :3].T + pose[:3, 3]
    pts_w = pts @ pose[:3, :3].T + pose[:3, 3]
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    shapes = [coal.Sphere(0.05), coal.Cylinder(0.05, 0.2), coal.Capsule(0.04, 0.1),
              coal.Box(0.1, 0.05, 0.2), coal.Cone(0.05, 0.2)]  # fmt: skip
    signs = set()
    for k in range(60):
        s = shapes[k % len(shapes)]
        R = Rotation.random(random_state=seed * 100 + k).as_matrix()
        t = pose[:3, :3] @ [0.5, 0, 0.5] + pose[:3, 3] + rng.uniform(-0.35, 0.35, 3)
        X = np.eye(4)
        X[:3, :3], X[:3, 3] = R, t
        d = shape.distance(s, coal.Transform3s(R, t), req, res)
        kind = coal.Cylinder(s.radius, 2 * s.halfLength) if isinstance(s, coal.Cone) else s
        brute = float(_shape_distance(kind, X, centres_w).min()) - shape.ball
        assert d == pytest.approx(brute, abs=1e-9)
        signs.add(d > 0)
        # never above the distance to a point of the cloud
        assert d <= float(_shape_distance(kind, X, pts_w).min()) + 1e-9
        if d > 1e-4 and not isinstance(s, coal.Cone):  # coal agrees (and gives the witness)
            assert res.min_distance == pytest.approx(d, abs=1e-6)
    assert signs == {True, False}  # clear and penetrating placements both checked


@pytest.fixture(scope="module")
def iiwa():
    return load_robot()


@pytest.fixture(scope="module")
def wall(iiwa):
    rng = np.random.default_rng(7)
    pts = _wall_points(rng)
    model = CollisionModel(iiwa, [_cloud(pts)], margin=0.03, self_collision=False)
    return pts, model, frozenset(g.index for g in model.geometries if g.carrier == 0)


def test_certified_free_sets_keep_the_margin_to_every_point(iiwa, wall) -> None:
    pts, model, static = wall
    margin = model.margin
    n_free = n_blocked = 0
    for k, x in enumerate(np.linspace(0.25, 0.35, 4)):
        T = pose_from_xyz_rpy([x, 0.1 * k - 0.1, 0.55], [math.pi, 0, 0])
        for gc in (GC(1, 1, 1), GC(1, -1, 1), GC(-1, 1, -1)):
            free = model.collision_free_intervals(T, gc)
            grid = np.linspace(-math.pi, math.pi, 181)
            inside = np.array([free.contains(p) for p in grid])
            n_free += int(inside.sum())
            n_blocked += int((~inside).sum())
            if inside.any():
                q = iiwa.ik(T, grid[inside], gc)
                assert min_point_distance(iiwa, q, pts, static).min() >= margin - 1e-6
    assert n_free > 100 and n_blocked > 100  # the wall blocks some arm angles, not all


def test_clearance_q_and_cpp_check_are_conservative(iiwa, wall) -> None:
    pts, model, static = wall
    q = random_configs(iiwa, 150, seed=3)
    c = model.clearance_q(q)
    truth = min_point_distance(iiwa, q, pts, static)
    assert np.all(np.minimum(c.obstacle_distance, 0.25) <= truth + 1e-9)  # truth capped
    # balls: at most a ball radius and half a voxel diagonal below the points' distance
    near = truth < 0.2
    assert np.all(c.obstacle_distance[near] >= truth[near] - 2 * BALL_FACTOR * RES - 1e-9)
    free = model.free_q(q)
    assert np.all(truth[free] >= model.margin)
    assert np.all(c.obstacle_distance[free] >= model.margin)  # C++ as strict as the balls
    assert 10 < free.sum() < len(q) - 10


def test_witness_points_lie_on_the_balls(iiwa, wall) -> None:
    _, model, _ = wall
    oc = model.obstacle_clearance_q(random_configs(iiwa, 60, seed=5))
    ok = oc.witness.joint >= 0
    assert ok.sum() > 10
    part = model.parts[0].geometry
    d = np.linalg.norm(oc.witness.obstacle[ok][:, None] - part.centres[None], axis=2).min(axis=1)
    assert np.all(d <= part.ball + 1e-6)


def test_far_points_are_cropped_and_a_swallowed_base_is_refused(iiwa) -> None:
    _, radius = reach_ball(iiwa)
    assert 1.0 < radius < 2.0
    far = np.random.default_rng(0).uniform(-1, 1, (500, 3)) + [radius + 3.0, 0, 0]
    model = CollisionModel(iiwa, [_cloud(far)], self_collision=False)
    assert model.parts == [] and all(p.kind == "self" for p in model.pairs)
    blob = np.random.default_rng(1).uniform(-0.3, 0.3, (20_000, 3)) + [0, 0, 0.1]
    with pytest.raises(SceneError, match="inside obstacle 'scan'"):
        CollisionModel.from_scene(
            type("S", (), {"robot": type("R", (), {"margin": 0.0, "self_collision": False,
                 "allowed_collision_pairs": None})(), "obstacles": (_cloud(blob),)})(),
            robot=iiwa,
        )  # fmt: skip
    # a scanned floor the base stands on is accepted
    rng = np.random.default_rng(2)
    floor = np.c_[rng.uniform(-0.5, 0.5, (20_000, 2)), rng.normal(0, 0.002, 20_000)]
    CollisionModel(iiwa, [_cloud(floor, 0.01)], self_collision=False)


def test_first_collision_sees_the_cloud(iiwa, wall) -> None:
    _, model, _ = wall
    q = random_configs(iiwa, 80, seed=11)
    free = model.free_q(q)
    assert not free.all() and free.any()
    assert model.first_collision_q(q) == int(np.argmin(free))
    assert model.first_collision_q(q[free]) == -1
    assert not model.all_free_q(q[~free][:1])


def test_other_robot_shapes_count_as_their_box() -> None:
    """A shape the kernel has no formula for (an ellipsoid) is measured through its local box:
    never above coal's distance to the balls."""
    rng = np.random.default_rng(4)
    pts = rng.uniform(-0.15, 0.15, (2000, 3)) + [0.4, 0, 0.4]
    centres = voxel_centres(pts, 0.02)
    cloud = CloudShape(centres, 0.02, np.eye(4))
    ell = coal.Ellipsoid(0.05, 0.08, 0.03)
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    ball = coal.Sphere(cloud.ball)
    n_close = 0
    for k in range(20):
        R = Rotation.random(random_state=40 + k).as_matrix()
        t = np.array([0.4, 0, 0.4]) + rng.uniform(-0.4, 0.4, 3)
        tf = coal.Transform3s(R, t)
        d = cloud.distance(ell, tf, req, res)
        exact = min(
            coal.distance(ell, tf, ball, coal.Transform3s(np.eye(3), c), req, coal.DistanceResult())
            for c in centres
        )
        assert d <= exact + 1e-9
        if exact > 0:
            n_close += int(exact - d < 0.05)  # the box is near the ellipsoid's size
    assert n_close >= 5


def test_certified_sets_on_general_carriers(drake_robot) -> None:
    """Drake's iiwa (cylinders on general carriers: Ψ-window speed bounds) against a cloud."""
    rng = np.random.default_rng(8)
    pts = _wall_points(rng, 8000)
    model = CollisionModel(drake_robot, [_cloud(pts)], margin=0.02, self_collision=False)
    static = frozenset(g.index for g in model.geometries if g.carrier == 0)
    n_free = n_blocked = 0
    for y in (-0.1, 0.1):
        T = pose_from_xyz_rpy([0.3, y, 0.55], [math.pi, 0, 0])
        for gc in (GC(1, 1, 1), GC(1, -1, -1)):
            free = model.collision_free_intervals(T, gc)
            grid = np.linspace(-math.pi, math.pi, 121)
            inside = np.array([free.contains(p) for p in grid])
            n_free += int(inside.sum())
            n_blocked += int((~inside).sum())
            if inside.any():
                q = drake_robot.ik(T, grid[inside], gc)
                d = min_point_distance(drake_robot, q, pts, static)
                assert d.min() >= model.margin - 1e-6
    assert n_free > 20 and n_blocked > 20
