"""The broad phase of the yes/no checks: its balls contain the robot, its primitives contain the
obstacles, and it never decides a configuration that coal does not see clear (free_q is the same
with and without it, on the shipped scenes and on obstacles grazing the links at the margin)."""

from __future__ import annotations

import math

import coal
import numpy as np
import pytest

from planner.robot.model import Robot, load_robot
from planner.sets.collision import CollisionModel
from planner.sets.collision.broad import SLACK
from planner.sets.collision.broad.kernels import lower_distance
from planner.sets.collision.broad.spheres import obstacle_primitive, shape_balls
from planner.sets.collision.geometry import random_configs
from planner.sets.collision.pin_world import FREE_SLACK
from planner.sets.collision.static import StaticCollisionError
from planner.sets.collision.world import request
from planner.sets.obstacles import Obstacle

from .helpers import SHIPPED, T_at, scene_and_model

SCENES = (*SHIPPED, "tabletop_reach", "pick_place")
RNG_SEED = 7


def _samples(shape: coal.CollisionGeometry, n: int, rng: np.random.Generator) -> np.ndarray:
    """n points (n, 3) in the shape's frame, in it and on its boundary."""
    u = rng.uniform(-1.0, 1.0, size=(n, 3))
    edge = rng.random(n) < 0.5  # half on the boundary
    if isinstance(shape, coal.Sphere):
        d = u / np.linalg.norm(u, axis=1, keepdims=True)
        rad = np.where(edge, 1.0, rng.random(n) ** (1 / 3))
        return d * rad[:, None] * shape.radius
    if isinstance(shape, (coal.Cylinder, coal.Capsule, coal.Cone)):
        r, h = float(shape.radius), float(shape.halfLength)
        th = rng.uniform(0, 2 * math.pi, n)
        rho = np.where(edge, r, r * np.sqrt(rng.random(n)))
        z = h * u[:, 2]
        if isinstance(shape, coal.Cone):
            rho = rho * (h - z) / (2 * h)
        p = np.stack([rho * np.cos(th), rho * np.sin(th), z], axis=1)
        if isinstance(shape, coal.Capsule):  # caps: points of the end balls
            cap = rng.random(n) < 0.3
            d = rng.normal(size=(n, 3))
            d /= np.linalg.norm(d, axis=1, keepdims=True)
            ends = np.where(u[:, :1] > 0, h, -h) * np.array([0.0, 0.0, 1.0])
            p[cap] = ends[cap] + r * d[cap]
        return p
    if isinstance(shape, coal.Box):
        half = np.asarray(shape.halfSide, dtype=float)
        p = u * half
        axis = rng.integers(0, 3, n)
        p[edge, axis[edge]] = np.sign(u[edge, axis[edge]]) * half[axis[edge]]
        return p
    pts = np.asarray(shape.points(), dtype=float)  # convex: convex combinations of vertices
    w = rng.dirichlet(np.full(len(pts), 0.3), size=n)
    return np.vstack([pts, w @ pts])


def _covered(points: np.ndarray, centres: np.ndarray, radii: np.ndarray) -> np.ndarray:
    d = np.linalg.norm(points[:, None, :] - centres[None], axis=2) - radii[None]
    return d.min(axis=1) <= 1e-12


def test_balls_contain_every_robot_geometry() -> None:
    rng = np.random.default_rng(RNG_SEED)
    robot = load_robot()
    for go in robot.collision_model.geometryObjects:
        c, r = shape_balls(go.geometry)
        assert len(r) <= 8
        pts = _samples(go.geometry, 20_000, rng)
        assert _covered(pts, c, r).all(), go.name


@pytest.mark.parametrize(
    "shape",
    [
        coal.Box(0.3, 0.1, 0.05),
        coal.Box(0.02, 0.02, 0.02),
        coal.Capsule(0.04, 0.3),
        coal.Cylinder(0.1, 0.01),
        coal.Cone(0.05, 0.4),
        "convex",
    ],
)
def test_balls_contain_other_shapes(shape: object) -> None:
    rng = np.random.default_rng(RNG_SEED)
    if shape == "convex":
        pts = rng.normal(size=(40, 3)) * [0.2, 0.05, 0.03] + [0.1, -0.2, 0.05]
        vec = coal.StdVec_Vec3s()
        for v in pts:
            vec.append(v)
        shape = coal.Convex.convexHull(vec, True, None)
    c, r = shape_balls(shape)
    assert _covered(_samples(shape, 20_000, rng), c, r).all()


@pytest.mark.parametrize("name", SCENES)
def test_primitives_contain_every_obstacle_piece(name: str) -> None:
    rng = np.random.default_rng(RNG_SEED)
    _, model = scene_and_model(name)
    for part in model.parts:
        if not hasattr(part.geometry, "radius") and not isinstance(
            part.geometry, (coal.Box, coal.Convex)
        ):
            continue  # a point cloud: not the broad phase's
        kind, par = obstacle_primitive(part.geometry, part.placement)
        local = _samples(part.geometry, 5_000, rng)
        world = local @ part.placement[:3, :3].T + part.placement[:3, 3]
        d = np.array([lower_distance(kind, par, *p) for p in world])
        assert (d <= 1e-12).all(), part.name


def _brute_force(model: CollisionModel, q: np.ndarray, margin: float) -> np.ndarray:
    """(N,) per configuration whether every pair clears its need by more than FREE_SLACK, by
    coal distances at Pinocchio's placements."""
    robot = model.robot
    gobj = robot.collision_model.geometryObjects
    L = robot.link_placements(q)
    G = len(gobj)
    req, res = request(), coal.DistanceResult()
    out = np.ones(len(q), dtype=bool)
    for n in range(len(q)):
        X = [L[n, int(go.parentJoint)] @ np.asarray(go.placement.homogeneous) for go in gobj]
        for p in model.pairs:
            if p.kind == "obstacle":
                part = model.parts[p.b - G]
                shape_b, Xb, need = part.geometry, part.placement, margin
            else:
                shape_b, Xb, need = gobj[p.b].geometry, X[p.b], model.self_margin
            res.clear()
            tf = [coal.Transform3s(T[:3, :3].copy(), T[:3, 3].copy()) for T in (X[p.a], Xb)]
            d = coal.distance(gobj[p.a].geometry, tf[0], shape_b, tf[1], req, res)
            if d <= need + FREE_SLACK:
                out[n] = False
                break
    return out


def _same_with_and_without(
    model: CollisionModel, q: np.ndarray, margin: float | None
) -> np.ndarray:
    broad = model.broad
    assert broad is not None
    decided = broad.decided(q, margin)
    with_ = model.free_q(q, margin=margin)
    model.broad = None
    try:
        without = model.free_q(q, margin=margin)
        k0 = model.first_collision_q(q)
    finally:
        model.broad = broad
    np.testing.assert_array_equal(with_, without)
    assert model.first_collision_q(q) == k0
    assert not (decided & ~without).any()
    return decided


@pytest.mark.parametrize("name", SCENES)
def test_broad_phase_only_skips_work_on_the_shipped_scenes(name: str) -> None:
    _, model = scene_and_model(name)
    q = random_configs(model.robot, 2000, RNG_SEED)
    for margin in (0.05, 0.0, None):
        decided = _same_with_and_without(model, q, margin)
    assert decided.mean() > 0.1  # at the scene's margin: the broad phase decides something
    rows = np.flatnonzero(decided)[:150]
    assert _brute_force(model, q[rows], model.margin).all()
    clear = model.clearance_q(q[rows])
    assert (clear.obstacle_distance > model.margin + SLACK).all()
    assert (clear.self_distance > model.self_margin + SLACK).all()


def _surface_point(
    model: CollisionModel, q: np.ndarray, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """A world point on a random moving robot geometry at q and its outward normal: on the
    shape (side or end cap) or on one of its broad-phase balls."""
    robot = model.robot
    gobj = robot.collision_model.geometryObjects
    L = robot.link_placements(q[None])[0]
    k = int(rng.choice([k for k, go in enumerate(gobj) if int(go.parentJoint) > 0]))
    go = gobj[k]
    X = L[int(go.parentJoint)]
    if rng.random() < 0.5:  # on a ball of the broad phase
        assert model.broad is not None
        c, r = model.broad.balls[k]
        i = int(rng.integers(len(r)))
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        return X[:3, :3] @ (c[i] + r[i] * n) + X[:3, 3], X[:3, :3] @ n
    X = X @ np.asarray(go.placement.homogeneous)
    shape = go.geometry
    th = rng.uniform(0, 2 * math.pi)
    side = np.array([math.cos(th), math.sin(th), 0.0])
    if isinstance(shape, coal.Sphere):
        surf, normal = shape.radius * side, side
    elif rng.random() < 0.5:  # an end cap
        s = float(rng.choice([-1.0, 1.0]))
        rad = rng.uniform(0, shape.radius)
        surf = np.array([rad * side[0], rad * side[1], s * shape.halfLength])
        normal = np.array([0.0, 0.0, s])
    else:
        z = rng.uniform(-1, 1) * shape.halfLength
        surf, normal = np.array([shape.radius * side[0], shape.radius * side[1], z]), side
    return X[:3, :3] @ surf + X[:3, 3], X[:3, :3] @ normal


def _grazing(p: np.ndarray, n: np.ndarray, dist: float, rng: np.random.Generator) -> Obstacle:
    """A small ball or a box face at distance dist from the point p along its normal n."""
    if rng.random() < 0.5:
        rho = float(rng.choice([0.005, 0.05]))
        return Obstacle("ball", "sphere", pose=T_at(*(p + (dist + rho) * n)), radius=rho)
    half = 0.1
    R = np.linalg.qr(np.column_stack([n, rng.normal(size=(3, 2))]))[0]
    R[:, 0] *= np.sign(R[:, 0] @ n)
    if np.linalg.det(R) < 0:
        R[:, 2] *= -1
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p + (dist + half) * n
    return Obstacle("box", "box", pose=T, size=(2 * half, 0.15, 0.15))


def test_broad_phase_only_skips_work_on_grazing_obstacles() -> None:
    """An obstacle at margin + gap from a link or from one of its balls, gaps straddling the
    C++ check's band and the broad phase's slack: the answers with and without the broad phase
    are equal at q and at configurations near it."""
    rng = np.random.default_rng(RNG_SEED)
    robot = load_robot()
    probe = CollisionModel(robot, [], self_collision=False)
    n_decided = n_rows = 0
    for trial in range(120):
        q = random_configs(robot, 1, 100 + trial)[0]
        margin = [0.0, 0.02][trial % 2]
        p, n = _surface_point(probe, q, rng)
        for gap in (-1e-4, 0.0, 1e-6, FREE_SLACK, SLACK - 1e-7, SLACK + 1e-7, 1e-4, 0.01):
            try:
                model = CollisionModel(robot, [_grazing(p, n, margin + gap, rng)], margin=margin,
                                       self_collision=trial % 4 == 0)  # fmt: skip
            except StaticCollisionError:  # the obstacle met the base: not a case of this test
                continue
            Q = np.vstack([q, q + rng.normal(scale=2e-4, size=(10, 7))])
            decided = _same_with_and_without(model, Q, None)
            n_decided, n_rows = n_decided + int(decided.sum()), n_rows + len(Q)
            _same_with_and_without(model, Q, margin + 1e-3)
    assert 0.1 * n_rows < n_decided < 0.9 * n_rows


def test_broad_phase_only_skips_work_on_the_drake_model(
    drake_robot: Robot, obstacles3: list[Obstacle]
) -> None:
    """Drake's iiwa (cylinders off the joint axes): balls contain its shapes, answers equal."""
    rng = np.random.default_rng(RNG_SEED)
    for go in drake_robot.collision_model.geometryObjects:
        c, r = shape_balls(go.geometry)
        assert _covered(_samples(go.geometry, 20_000, rng), c, r).all(), go.name
    model = CollisionModel(drake_robot, obstacles3, margin=0.01)
    q = random_configs(drake_robot, 2000, RNG_SEED)
    for margin in (0.05, None):
        decided = _same_with_and_without(model, q, margin)
    assert decided.any()
    rows = np.flatnonzero(decided)[:100]
    assert _brute_force(model, q[rows], model.margin).all()
