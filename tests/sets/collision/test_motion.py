"""Tests for sets.collision.motion: the per-pair Ψ speed bounds are sound (finite differences)."""

from __future__ import annotations

import math

import coal
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.core.poses import pose_from_xyz_rpy
from planner.robot.model import Robot
from planner.sets.collision import CollisionModel
from planner.sets.collision.scan.motion import HUGE, LINES, pair_speeds, rate_table, relative_terms
from planner.sets.collision.scan.pose import PoseContext, placements, pose_context, scan_forms
from planner.sets.collision.scan.radii import (
    radius_table,
    radius_table_reference,
    shape_info,
    shape_line_radius,
    shape_point_radius,
)
from planner.sets.collision.static import StaticCollisionError
from planner.sets.obstacles import Obstacle

from .helpers import BruteForce


def _configs(robot: Robot, n: int, seed: int) -> np.ndarray:
    """n random in-limit configurations, a quarter with q2 near 0 and a quarter with q6 near 0."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(robot.lower, robot.upper, size=(n, 7)) * 0.9
    k = n // 4
    q[:k, 1] = rng.uniform(0.03, 0.12, k) * rng.choice([-1, 1], k)
    q[k : 2 * k, 5] = rng.uniform(0.03, 0.12, k) * rng.choice([-1, 1], k)
    return q


def _bound(m: CollisionModel, pose: PoseContext, psi: float, h: float) -> np.ndarray:
    """Speed bound [m/rad] of every scanned pair over [psi - h, psi + h]."""
    if pose.pair_speed is not None:
        return np.array([pose.pair_speed[i] for i in m.tables.scan_pairs])
    _, th_s, th_w = placements(m, pose, np.array([psi]))
    assert th_s is not None and th_w is not None
    rates = rate_table(pose.angles, th_s, th_w, np.array([psi]), np.array([[h]]))
    return pair_speeds(pose.forms, pose.weights, rates)[0, 0]


def _obstacles_near(robot: Robot, q: np.ndarray, rng: np.random.Generator) -> list[Obstacle]:
    """Small obstacles 2-8 cm outside the bounding balls of random robot geometries at q."""
    bf = BruteForce(robot, [], 0.0)
    X = bf.placements(q[None])[0]
    out = []
    for n, k in enumerate(rng.choice(X.shape[0], size=5, replace=False)):
        d = rng.normal(size=3)
        c = X[k, :3, 3] + d / np.linalg.norm(d) * (bf.grad[k] + rng.uniform(0.02, 0.08))
        pose = pose_from_xyz_rpy(c, rng.uniform(-math.pi, math.pi, 3))
        if n % 3 == 0:
            out.append(Obstacle(f"b{n}", "box", pose=pose, size=(0.04, 0.1, 0.03)))
        elif n % 3 == 1:
            out.append(Obstacle(f"c{n}", "cylinder", pose=pose, radius=0.02, length=0.15))
        else:
            out.append(Obstacle(f"s{n}", "sphere", pose=pose, radius=0.03))
    return out


def _model(robot: Robot, obstacles: list[Obstacle]) -> CollisionModel:
    """The model of the obstacles, less those inside a never-moving robot shape (a scene
    error: every configuration would collide)."""
    while True:
        try:
            return CollisionModel(robot, obstacles)
        except StaticCollisionError as exc:
            obstacles = [o for o in obstacles if o.name != exc.obstacle]


def _check_distance_rates(robot: Robot, n_poses: int, seed: int) -> None:
    """|Δd/ΔΨ| of every scanned pair (independent Pinocchio placements, coal distances) stays
    below the pair's bound over windows of half-width 0.02 rad."""
    rng = np.random.default_rng(seed)
    h, n = 0.02, 101
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    req.gjk_tolerance = 1e-9
    worst, tested = 0.0, 0
    for q in _configs(robot, n_poses, seed):
        obstacles = _obstacles_near(robot, q, rng)
        m = _model(robot, obstacles)
        obstacles = [o for o in obstacles if o.name in {p.name for p in m.parts}]
        bf = BruteForce(robot, obstacles, 0.0)
        G = len(m.geometries)
        shapes = [g.geometry for g in robot.collision_model.geometryObjects]
        shapes += [o.geometry() for o in obstacles]
        T = robot.fk(q)
        psi0, gc = robot.arm_angle(q)
        pose = pose_context(m, T, gc)
        for c in (psi0, psi0 + rng.uniform(-2.5, 2.5)):
            grid = c + np.linspace(-h, h, n)
            X = bf.placements(robot.ik(T, grid, gc))
            bound = _bound(m, pose, c, h)
            for col, i in enumerate(m.tables.scan_pairs):
                p = m.pairs[i]
                d = np.empty(n)
                for j in range(n):
                    ta = coal.Transform3s(X[j, p.a, :3, :3].copy(), X[j, p.a, :3, 3].copy())
                    if p.b < G:
                        tb = coal.Transform3s(X[j, p.b, :3, :3].copy(), X[j, p.b, :3, 3].copy())
                    else:
                        tb = obstacles[p.b - G].coal_transform()
                    res.clear()
                    d[j] = coal.distance(shapes[p.a], ta, shapes[p.b], tb, req, res)
                ok = (d[1:] > 1e-6) & (d[:-1] > 1e-6)  # GJK distances (EPA depths are 1e-6)
                if not ok.any() or d.min() > 0.3:
                    continue
                rate = np.abs(np.diff(d))[ok] / (grid[1] - grid[0])
                tested += 1
                assert rate.max() <= bound[col] * (1 + 1e-6) + 1e-5, (p.geometry_names, q)
                if 0.0 < bound[col] < HUGE:
                    worst = max(worst, float(rate.max() / bound[col]))
    assert tested > 20 * n_poses
    assert worst > 0.3  # the bounds are not vacuous


@pytest.mark.parametrize("which", ["iiwa", "drake"])
def test_pair_distance_rates_within_bound(which: str, iiwa: Robot, drake_robot: Robot) -> None:
    _check_distance_rates(iiwa if which == "iiwa" else drake_robot, 4, seed=5)


@pytest.mark.slow
@pytest.mark.parametrize("which", ["iiwa", "drake"])
def test_pair_distance_rates_within_bound_many(which: str, iiwa: Robot, drake_robot: Robot) -> None:
    _check_distance_rates(iiwa if which == "iiwa" else drake_robot, 24, seed=41)


def _surface(info_shape: coal.CollisionGeometry, n: int = 400) -> np.ndarray:
    """Points on the surface (and rims) of a coal primitive, local frame."""
    rng = np.random.default_rng(0)
    if isinstance(info_shape, coal.Sphere):
        v = rng.normal(size=(n, 3))
        return info_shape.radius * v / np.linalg.norm(v, axis=1, keepdims=True)
    if isinstance(info_shape, coal.Box):
        hs = np.asarray(info_shape.halfSide)
        return rng.choice([-1.0, 1.0], size=(n, 3)) * hs
    r, hl = info_shape.radius, info_shape.halfLength
    a = rng.uniform(0, 2 * math.pi, n)
    t = rng.choice([-hl, hl], n)
    pts = np.stack([r * np.cos(a), r * np.sin(a), t], axis=1)
    if isinstance(info_shape, coal.Capsule):
        v = rng.normal(size=(n, 3))
        v = r * v / np.linalg.norm(v, axis=1, keepdims=True)
        v[:, 2] += np.where(v[:, 2] > 0, hl, -hl)
        pts = np.concatenate([pts, v])
    return pts


@settings(deadline=None, max_examples=60)
@given(
    kind=st.sampled_from(["sphere", "cylinder", "capsule", "box"]),
    dims=st.tuples(st.floats(0.01, 0.3), st.floats(0.01, 0.3), st.floats(0.01, 0.3)),
    xyz=st.tuples(*[st.floats(-0.5, 0.5)] * 3),
    rpy=st.tuples(*[st.floats(-math.pi, math.pi)] * 3),
    axis=st.tuples(*[st.floats(-1, 1)] * 3).filter(lambda v: sum(x * x for x in v) > 0.01),
)
def test_shape_radii_bound_the_surface(kind, dims, xyz, rpy, axis) -> None:  # type: ignore[no-untyped-def]
    """Point radii are the exact largest distance (up to the surface sampling; a sphere's is its
    centre's), line radii bound the set's speed under a unit rotation about the line (measured
    as the Hausdorff displacement of surface points under a small rotation)."""
    shape = {
        "sphere": lambda: coal.Sphere(dims[0]),
        "cylinder": lambda: coal.Cylinder(dims[0], 2 * dims[1]),
        "capsule": lambda: coal.Capsule(dims[0], 2 * dims[1]),
        "box": lambda: coal.Box(*(2 * np.asarray(dims))),
    }[kind]()
    info = shape_info(shape)
    X = pose_from_xyz_rpy(list(xyz), list(rpy))
    pts = _surface(shape) @ X[:3, :3].T + X[:3, 3]
    p = np.array([0.1, -0.2, 0.3])
    got = shape_point_radius(info, X, p)
    if kind == "sphere":
        assert got == pytest.approx(float(np.linalg.norm(X[:3, 3] - p)), abs=1e-12)
    else:
        true = float(np.max(np.linalg.norm(pts - p, axis=1)))
        assert true <= got + 1e-12
        assert got <= true + 0.02 * max(dims)  # exact: only the sampling of the surface differs
    a = np.asarray(axis) / np.linalg.norm(axis)
    # distances to probe points change at most at the set's speed: turn the shape by eps
    eps = 1e-4
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    Rot = np.eye(3) + math.sin(eps) * K + (1 - math.cos(eps)) * K @ K
    Y = np.eye(4)
    Y[:3, :3] = Rot @ X[:3, :3]
    Y[:3, 3] = Rot @ (X[:3, 3] - p) + p
    bound = shape_line_radius(info, X, p, a)
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    req.gjk_tolerance = 1e-10
    probe = coal.Sphere(1e-3)
    rng = np.random.default_rng(int(1e6 * abs(xyz[0])))
    for c in X[:3, 3] + rng.normal(scale=0.4, size=(12, 3)):
        tp = coal.Transform3s(np.eye(3), c)
        d = []
        for Z in (X, Y):
            res.clear()
            tz = coal.Transform3s(Z[:3, :3].copy(), Z[:3, 3].copy())
            d.append(coal.distance(shape, tz, probe, tp, req, res))
        if min(d) > 1e-6:
            assert abs(d[1] - d[0]) / eps <= bound * (1 + 1e-3) + 1e-4


def test_relative_terms_cancel_common_motion() -> None:
    """Link 2 against the swing group moves by joint 3 alone, the swing group against link 5
    by joint 5 alone, link 5 against link 6 by joint 6 alone (one form each way)."""
    assert {("q3", "L3"): -1} in relative_terms("S", "2")
    assert {("q5", "L5"): 1} in relative_terms("S", "5")
    assert {("q6", "L6"): 1} in relative_terms("5", "6")
    assert relative_terms("F", "S") == [{("u", "SW"): 1}]


@pytest.mark.parametrize("which", ["iiwa", "drake"])
def test_rate_bounds_hold(which: str, iiwa: Robot, drake_robot: Robot) -> None:
    """Finite-difference canonical joint rates over a window stay below `rate_table`'s bounds,
    including poses near the shoulder (q2 = 0) and wrist (q6 = 0) singularities."""
    robot = iiwa if which == "iiwa" else drake_robot
    m = CollisionModel(robot, self_collision=False)
    rng = np.random.default_rng(8)
    worst = np.zeros(6)
    for q in _configs(robot, 24, seed=3):
        T = robot.fk(q)
        psi0, gc = robot.arm_angle(q)
        pose = pose_context(m, T, gc)
        for c, h in ((psi0, 0.01), (psi0 + rng.uniform(-3, 3), 0.05), (psi0, 0.2)):
            grid = c + np.linspace(-h, h, 401)
            qc = np.unwrap(robot.srs.to_canonical(robot.ik(T, grid, gc)), axis=0)
            th = np.abs(robot.srs.to_canonical(robot.ik(T, np.array([c]), gc)))
            R = rate_table(pose.angles, th[:, 1], th[:, 5], np.array([c]), np.array([[h]]))[0, 0]
            rates = np.abs(np.diff(qc, axis=0)).max(axis=0) / (grid[1] - grid[0])
            for col, j in enumerate((0, 1, 2, 4, 5, 6)):  # q1 q2 q3 q5 q6 q7
                bound = R[col + 1]
                assert rates[j] <= bound * (1 + 1e-3) + 1e-6, (j + 1, q, c, h)
                if bound < HUGE:
                    worst[col] = max(worst[col], rates[j] / bound)
    assert np.all(worst > 0.5), worst  # every bound is approached somewhere


def test_compiled_speed_table_equals_reference(drake_robot: Robot) -> None:
    """`kernels.speed_table` equals `rate_table` + `pair_speeds` (numpy) to 1e-12 relative,
    including windows next to the singularities (fast joint rates)."""
    from planner.sets.collision.scan.kernels import speed_table

    robot = drake_robot
    obstacles = _obstacles_near(robot, np.zeros(7), np.random.default_rng(2))
    m = CollisionModel(robot, obstacles)
    rng = np.random.default_rng(9)
    n_fast = 0
    for q in _configs(robot, 8, seed=13):
        psi0, gc = robot.arm_angle(q)
        pose = pose_context(m, robot.fk(q), gc)
        qc = np.abs(robot.srs.to_canonical(q))
        # random windows, and windows about the configuration itself (q2 or q6 near 0)
        th_s = np.concatenate([rng.uniform(0, math.pi, 20), [1e-4, qc[1], qc[1]]])
        th_w = np.concatenate([rng.uniform(0, math.pi, 20), [0.2, qc[5], qc[5]]])
        h = rng.uniform(1e-5, 0.3, size=(th_s.size, 4))
        psi = np.concatenate([rng.uniform(-math.pi, math.pi, 21), [psi0, psi0]])
        rates = rate_table(pose.angles, th_s, th_w, psi, h)
        ref = pair_speeds(pose.forms, pose.weights, rates)
        every = np.arange(pose.forms.n_pairs)
        ang, w, st = pose.angles.flat(), pose.weights, pose.forms.starts
        got = speed_table(ang, th_s, th_w, psi, h, w, st, every)
        np.testing.assert_allclose(got, ref.transpose(0, 2, 1), rtol=1e-12, atol=0)
        some = every[::3][::-1].copy()  # a subset, in any order
        part = speed_table(ang, th_s, th_w, psi, h, w, st, some)
        np.testing.assert_array_equal(part, got[:, some])
        n_fast += int((rates[:, :, 1:].max(axis=-1) > 5.0).sum())
    assert n_fast > 0  # near-singular windows (fast joint rates) were exercised


@pytest.mark.parametrize("kind", ["cylinder", "capsule", "sphere"])
def test_nearly_coaxial_shape_moves_slowly(kind: str) -> None:
    """A solid of revolution 1 cm off a line (axis parallel to it) moves as a set at 1 cm/rad
    when turned about the line, though its points move up to ~9 cm/rad: the bound is 1 cm/rad
    and coal distances to probes confirm both the bound and that it is attained."""
    shape = {"cylinder": coal.Cylinder(0.08, 0.3), "capsule": coal.Capsule(0.08, 0.3)}.get(
        kind, coal.Sphere(0.08)
    )
    X = np.eye(4)
    X[:3, 3] = [0.01, 0.0, 0.0]
    o, a = np.zeros(3), np.array([0.0, 0.0, 1.0])
    bound = shape_line_radius(shape_info(shape), X, o, a)
    assert bound == pytest.approx(0.01, abs=1e-12)
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    req.gjk_tolerance = 1e-10
    eps, worst = 1e-4, 0.0
    Y = np.eye(4)
    Y[:3, :3] = [[math.cos(eps), -math.sin(eps), 0], [math.sin(eps), math.cos(eps), 0], [0, 0, 1]]
    Y[:3, 3] = Y[:3, :3] @ X[:3, 3]
    for ang in np.linspace(0, 2 * math.pi, 24, endpoint=False):
        c = np.array([0.3 * math.cos(ang), 0.3 * math.sin(ang), 0.05])
        d = []
        for Z in (X, Y):
            res.clear()
            tz = coal.Transform3s(Z[:3, :3].copy(), Z[:3, 3].copy())
            tp = coal.Transform3s(np.eye(3), c)
            d.append(coal.distance(shape, tz, coal.Sphere(1e-3), tp, req, res))
        rate = abs(d[1] - d[0]) / eps
        assert rate <= bound * (1 + 1e-3) + 1e-5
        worst = max(worst, rate / bound)
    assert worst > 0.9


@pytest.mark.parametrize("which", ["iiwa", "drake"])
def test_radius_table_equals_reference(which: str, iiwa: Robot, drake_robot: Robot) -> None:
    """The vectorised radius table equals the per-shape loop (every kind: the Drake cylinders,
    the packaged spheres and cylinders, a box and a mesh-like hull via obstacles' robots)."""
    robot = iiwa if which == "iiwa" else drake_robot
    m = CollisionModel(robot)
    sf = scan_forms(m)
    rng = np.random.default_rng(4)
    for _ in range(5):
        X0 = np.array([pose_from_xyz_rpy(rng.uniform(-1, 1, 3), rng.uniform(-3, 3, 3))
                       for _ in m.geometries])  # fmt: skip
        S, W = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
        dirs = rng.normal(size=(len(LINES), 3))
        dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
        origins = np.array([S if n in ("L1", "L2", "L3", "SW") else W for n in LINES])
        lines = {n: (origins[j], dirs[j]) for j, n in enumerate(LINES)}
        G = len(m.geometries)
        ref = radius_table_reference(sf.shapes, sf.groups[:G], X0, S, W, lines)
        got = radius_table(sf.arrays, X0, S, W, origins, dirs)
        np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-14)


def test_radius_table_box_and_hull_kinds() -> None:
    """Box ("points") shapes go through the same vectorised path as the reference."""
    from planner.sets.collision.scan.radii import shape_arrays

    shapes = [
        coal.Box(0.1, 0.2, 0.3),
        coal.Sphere(0.1),
        coal.Cylinder(0.05, 0.4),
        coal.Capsule(0.05, 0.2),
    ]
    infos = [shape_info(s) for s in shapes]
    groups = ["F", "1", "5", "S"]
    rng = np.random.default_rng(6)
    X0 = np.array([pose_from_xyz_rpy(rng.uniform(-1, 1, 3), rng.uniform(-3, 3, 3)) for _ in shapes])
    S, W = np.zeros(3), np.array([0.2, 0.1, 0.5])
    dirs = rng.normal(size=(len(LINES), 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    origins = np.array([S if n in ("L1", "L2", "L3", "SW") else W for n in LINES])
    lines = {n: (origins[j], dirs[j]) for j, n in enumerate(LINES)}
    ref = radius_table_reference(infos, groups, X0, S, W, lines)
    got = radius_table(shape_arrays(infos, groups), X0, S, W, origins, dirs)
    np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-14)


def test_radius_table_fixed_lines_path(iiwa: Robot) -> None:
    """When only lines fixed relative to every geometry are needed (the packaged iiwa: the S-W
    line only), the table is each shape's own radius about the line (`shape_line_radius`)."""
    m = CollisionModel(iiwa)
    sf = scan_forms(m)
    assert sf.forms.lines.tolist() == [LINES.index("SW")]
    rng = np.random.default_rng(5)
    X0 = np.array([pose_from_xyz_rpy(rng.uniform(-1, 1, 3), rng.uniform(-3, 3, 3))
                   for _ in m.geometries])  # fmt: skip
    S, W = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
    u = (W - S) / np.linalg.norm(W - S)
    dirs = np.tile(u, (len(LINES), 1))
    origins = np.tile(S, (len(LINES), 1))
    got = radius_table(sf.arrays, X0, S, W, origins, dirs, sf.forms.lines)
    j = LINES.index("SW")
    want = [shape_line_radius(sf.shapes[k], X0[k], S, u) for k in range(len(m.geometries))]
    np.testing.assert_allclose(got[:, j], want, rtol=1e-12, atol=1e-14)
    assert np.all(np.delete(got, j, axis=1) == 0.0)
