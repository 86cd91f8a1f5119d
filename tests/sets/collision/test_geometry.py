"""Tests for sets.collision.geometry: what moves with Ψ, carriers, speed bounds, arm points."""

from __future__ import annotations

import math
from typing import Any

import coal
import numpy as np
import pytest

from planner.robot.model import Robot
from planner.sets.collision import CollisionModel, arm_points, classify_geometry, link_motion
from planner.sets.collision.geometry import member_speed_table, pair_speed_bound
from planner.sets.collision.pose import placements, pose_context
from planner.sets.obstacles import Obstacle

from .helpers import T_at


def test_link_motion_fixed_base_and_hand(iiwa: Robot, drake_robot: Robot) -> None:
    expected = (False, True, True, True, True, True, True, False)
    assert link_motion(iiwa) == expected
    assert link_motion(drake_robot) == expected


def test_link_placements_at_two_arm_angles(iiwa: Robot) -> None:
    rng = np.random.default_rng(3)
    q = rng.uniform(iiwa.lower, iiwa.upper, size=(20, 7))
    for qk in q:
        T = iiwa.fk(qk)
        psi, gc = iiwa.arm_angle(qk)
        L = iiwa.link_placements(iiwa.ik(T, np.array([psi, psi + 0.4]), gc))
        diff = np.max(np.abs(L[1] - L[0]), axis=(1, 2))
        assert diff[0] < 1e-9 and diff[7] < 1e-9  # base and hand fixed by the pose
        assert np.all(diff[1:7] > 1e-6)


def test_iiwa_geometry_carriers(iiwa: Robot) -> None:
    info = {g.name: (g.carrier, g.motion) for g in classify_geometry(iiwa)}
    assert info == {
        "iiwa_link_0_0": (0, "fixed"),
        "iiwa_link_1_0": (0, "fixed"),  # cylinder coaxial with joint 1
        "iiwa_link_2_0": (0, "fixed"),  # sphere centred at the shoulder
        "iiwa_link_2_1": (3, "swing"),  # cylinder coaxial with joint 3
        "iiwa_link_3_0": (3, "swing"),
        "iiwa_link_4_0": (3, "swing"),  # sphere at the elbow
        "iiwa_link_4_1": (4, "swing"),
        "iiwa_link_5_0": (4, "swing"),  # cylinder coaxial with joint 5
        "iiwa_link_6_0": (7, "fixed"),  # sphere centred at the wrist
        "iiwa_link_7_0": (7, "fixed"),
    }


def test_drake_geometry_has_general_carriers(drake_robot: Robot) -> None:
    motions = {g.joint: g.motion for g in classify_geometry(drake_robot)}
    assert motions == {
        0: "fixed",
        1: "link1",
        2: "link2",
        3: "swing",
        4: "swing",
        5: "link5",
        6: "link6",
        7: "fixed",
    }


@pytest.mark.parametrize("which", ["iiwa", "drake"])
def test_carrier_placement_gives_the_same_set(which: str, iiwa: Robot, drake_robot: Robot) -> None:
    """Distances from the set-equivalent placement equal those from the true placement."""
    robot = iiwa if which == "iiwa" else drake_robot
    rng = np.random.default_rng(5)
    q = rng.uniform(robot.lower, robot.upper, size=(12, 7))
    L = robot.link_placements(q)
    probes = [(coal.Box(0.3, 0.1, 0.2), rng.uniform(-0.6, 0.6, size=3)) for _ in range(4)]
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    req.gjk_tolerance = 1e-9
    gobj = robot.collision_model.geometryObjects
    for g in classify_geometry(robot):
        P_true = gobj[g.index].placement.homogeneous
        for n in range(q.shape[0]):
            Xt = L[n, g.joint] @ P_true
            Xc = L[n, g.carrier] @ g.placement
            for shape, c in probes:
                tp = coal.Transform3s(np.eye(3), c)
                d = []
                for X in (Xt, Xc):
                    res.clear()
                    tx = coal.Transform3s(X[:3, :3].copy(), X[:3, 3].copy())
                    d.append(coal.distance(gobj[g.index].geometry, tx, shape, tp, req, res))
                tol = 1e-8 if min(d) > 0 else 2e-6  # EPA (penetration) tolerance is 1e-6
                assert d[0] == pytest.approx(d[1], abs=tol), g.name


def test_arm_points(iiwa: Robot) -> None:
    q = np.random.default_rng(4).uniform(iiwa.lower, iiwa.upper, size=(5, 7))
    pts = arm_points(iiwa, q)
    L = iiwa.link_placements(q)
    np.testing.assert_allclose(pts[:, 0], L[:, 2, :3, 3], atol=1e-12)  # S: joint 2 origin
    np.testing.assert_allclose(pts[:, 1], L[:, 4, :3, 3], atol=1e-12)  # E: joint 4 origin
    np.testing.assert_allclose(pts[:, 2], L[:, 6, :3, 3], atol=1e-12)  # W: joint 6 origin
    np.testing.assert_allclose(pts[:, 3], iiwa.fk_batch(q)[:, :3, 3], atol=1e-12)


def _surface_points(shape: Any) -> np.ndarray:
    """Points of a shape's surface that include its extreme points (local frame)."""
    a = np.linspace(0, 2 * math.pi, 24, endpoint=False)
    ring = np.stack([np.cos(a), np.sin(a), np.zeros_like(a)], axis=1)
    if isinstance(shape, coal.Sphere):
        u = np.random.default_rng(0).normal(size=(200, 3))
        return shape.radius * u / np.linalg.norm(u, axis=1, keepdims=True)
    if isinstance(shape, (coal.Cylinder, coal.Capsule)):
        h, r = shape.halfLength, shape.radius
        extra = (
            [np.array([[0, 0, h + r], [0, 0, -h - r]])] if isinstance(shape, coal.Capsule) else []
        )
        return np.concatenate([r * ring + [0, 0, h], r * ring - [0, 0, h], *extra])
    shape.computeLocalAABB()
    lo, hi = np.asarray(shape.aabb_local.min_), np.asarray(shape.aabb_local.max_)
    return np.array(
        [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    )


@pytest.mark.parametrize("which", ["iiwa", "drake"])
def test_speed_bound_holds(which: str, iiwa: Robot, drake_robot: Robot) -> None:
    """Measured point speeds of every moving geometry's set stay below the speed bound."""
    robot = iiwa if which == "iiwa" else drake_robot
    far = Obstacle("far", "sphere", pose=T_at(5.0, 5.0, 5.0), radius=0.1)
    m = CollisionModel(robot, [far], self_collision=False)  # pair k = (geometry k, far ball)
    rng = np.random.default_rng(17)
    delta = 1e-5
    gobj = robot.collision_model.geometryObjects
    worst = 0.0
    for qk in rng.uniform(robot.lower, robot.upper, size=(10, 7)):
        T = robot.fk(qk)
        gc = robot.arm_angle(qk)[1]
        pose = pose_context(m, T, gc)
        psi = rng.uniform(-math.pi, math.pi, size=6)
        X0, ths, thw = placements(m, pose, psi)
        X1, _, _ = placements(m, pose, psi + delta)
        for j in range(psi.size):
            speed = (
                pair_speed_bound(m.geometries, m.pairs, pose.speed, float(ths[j]), float(thw[j]))
                if ths is not None and thw is not None
                else None
            )
            for k in m.tables.moving:
                g = m.geometries[k]
                pts = _surface_points(gobj[k].geometry)
                a = X0[j, m.tables.slot[k]]
                b = X1[j, m.tables.slot[k]]
                moved = np.linalg.norm(
                    (pts @ b[:3, :3].T + b[:3, 3]) - (pts @ a[:3, :3].T + a[:3, 3]), axis=1
                )
                if g.motion == "swing":
                    bound = pose.speed[k]
                else:
                    assert speed is not None and m.pairs[k].a == k
                    bound = speed(k, 2 * delta)
                ratio = float(moved.max() / delta) / bound
                worst = max(worst, ratio)
                assert ratio <= 1.0 + 1e-4, (g.name, ratio)
    assert worst > 0.3  # the bound is not vacuous


def test_member_speed_table_equals_scalar_bound(drake_robot: Robot) -> None:
    """The batched speed terms add up to `pair_speed_bound` for every pair and window,
    including windows that reach the shoulder/wrist singularity (infinite bound)."""
    far = Obstacle("far", "sphere", pose=T_at(5.0, 5.0, 5.0), radius=0.1)
    m = CollisionModel(drake_robot, [far])
    rng = np.random.default_rng(3)
    G = len(m.geometries)
    th_s = np.concatenate([rng.uniform(0, math.pi, 20), [1e-4, math.pi - 1e-4, 0.3]])
    th_w = np.concatenate([rng.uniform(0, math.pi, 20), [0.2, 1e-4, math.pi - 1e-3]])
    h = rng.uniform(1e-5, 0.3, size=(th_s.size, 3))
    speed = rng.uniform(0.0, 1.0, size=G).tolist()
    table = member_speed_table(m.geometries, speed, th_s, th_w, h)
    n_inf = 0
    for j in range(th_s.size):
        f = pair_speed_bound(m.geometries, m.pairs, speed, float(th_s[j]), float(th_w[j]))
        for i, p in enumerate(m.pairs):
            for c in range(h.shape[1]):
                want = f(i, float(h[j, c]))
                got = table[j, min(p.a, G), c] + table[j, min(p.b, G), c]
                if math.isinf(want):
                    n_inf += 1
                    assert math.isinf(got)
                else:
                    assert got == pytest.approx(want, rel=1e-12, abs=1e-15)
    assert n_inf > 0  # the singular windows were exercised


def test_speed_bound_holds_near_singularity(drake_robot: Robot) -> None:
    """Drake's off-axis link geometries near q2 = 0 and q6 = 0 (where the rate bound's 1/sin
    terms matter): measured set speeds stay below the bound."""
    robot = drake_robot
    far = Obstacle("far", "sphere", pose=T_at(5.0, 5.0, 5.0), radius=0.1)
    m = CollisionModel(robot, [far], self_collision=False)
    rng = np.random.default_rng(29)
    delta = 1e-6
    gobj = robot.collision_model.geometryObjects
    worst = 0.0
    qs = rng.uniform(robot.lower, robot.upper, size=(12, 7)) * 0.8
    qs[:6, 1] = rng.uniform(0.02, 0.1, 6) * rng.choice([-1, 1], 6)  # q2 near 0
    qs[6:, 5] = rng.uniform(0.02, 0.1, 6) * rng.choice([-1, 1], 6)  # q6 near 0
    for qk in qs:
        T = robot.fk(qk)
        psi0, gc = robot.arm_angle(qk)
        pose = pose_context(m, T, gc)
        psi = psi0 + np.array([0.0, 1e-3, -1e-3])
        X0, ths, thw = placements(m, pose, psi)
        X1, _, _ = placements(m, pose, psi + delta)
        assert ths is not None and thw is not None
        for j in range(psi.size):
            speed = pair_speed_bound(
                m.geometries, m.pairs, pose.speed, float(ths[j]), float(thw[j])
            )
            for k in m.tables.moving:
                if m.geometries[k].motion == "swing":
                    continue
                pts = _surface_points(gobj[k].geometry)
                a, b = X0[j, m.tables.slot[k]], X1[j, m.tables.slot[k]]
                moved = np.linalg.norm(
                    (pts @ b[:3, :3].T + b[:3, 3]) - (pts @ a[:3, :3].T + a[:3, 3]), axis=1
                )
                ratio = float(moved.max() / delta) / speed(k, 2 * delta)
                worst = max(worst, ratio)
                assert ratio <= 1.0 + 1e-3, (m.geometries[k].name, ratio)
    assert worst > 0.1  # the bound is not vacuous near the singularity
