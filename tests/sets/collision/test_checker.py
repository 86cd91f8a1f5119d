"""Tests for sets.collision.checker: distances over joint vectors, exact pruned minima."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from planner.robot.model import Robot, load_robot
from planner.sets.collision import CollisionModel
from planner.sets.collision.checker import distances_at
from planner.sets.obstacles import Obstacle

from .helpers import BruteForce, T_at, scene_and_model


def test_folded_configuration_is_self_colliding(iiwa: Robot) -> None:
    m = CollisionModel(iiwa)
    folded = np.array([0.0, 2.0, 0.0, 2.09, 0.0, 2.0, 0.0])  # hand folded back into the base
    c = m.clearance_q(folded)
    assert c.self_distance[0] < -0.05 and not c.free[0]
    assert c.pair[0] == ("iiwa_link_0", "iiwa_link_7")
    assert m.clearance_q(np.zeros(7)).free[0]


@pytest.mark.parametrize("name", ["tabletop", "mesh_bin"])
def test_pruned_minimum_is_exact(name: str) -> None:
    """Bounding-volume pruning in clearance_q returns the exhaustive minimum and its pair."""
    _, m = scene_and_model(name)
    robot = m.robot
    q = np.random.default_rng(31).uniform(robot.lower, robot.upper, size=(150, 7))
    c = m.clearance_q(q)
    X = BruteForce(robot, [], 0.0).placements(q)
    is_obs = np.array([p.kind == "obstacle" for p in m.pairs])
    ids = list(range(len(m.pairs)))
    for n in range(q.shape[0]):
        d = np.array(distances_at(m, ids, X[n]))
        assert c.obstacle_distance[n] == pytest.approx(d[is_obs].min(), abs=1e-12)
        assert c.self_distance[n] == pytest.approx(d[~is_obs].min(), abs=1e-12)
        assert c.distance[n] == pytest.approx(d.min(), abs=1e-12)
        assert d[c.pair_index[n]] == pytest.approx(d.min(), abs=1e-12)
    assert (c.distance < 0).any() and (c.distance > 0.01).any()


def test_robot_base_placement(obstacles3: list[Obstacle]) -> None:
    base = T_at(0.1, -0.05, 0.02, (0.0, 0.0, 0.4))
    robot = load_robot(base=base)
    m = CollisionModel(robot, obstacles3, margin=0.02)
    bf = BruteForce(robot, obstacles3, 0.02)
    rng = np.random.default_rng(23)
    psi = np.linspace(-math.pi, math.pi, 30)
    for qk in rng.uniform(robot.lower, robot.upper, size=(4, 7)):
        T = robot.fk(qk)
        gc = robot.arm_angle(qk)[1]
        Q = robot.ik(T, psi, gc)
        a, b = m.clearance(T, gc, psi), m.clearance_q(Q)
        np.testing.assert_allclose(a.distance, b.distance, atol=2e-6)
        np.testing.assert_array_equal(a.free, bf.classify(Q)[0])


def test_penetration_is_negative(iiwa: Robot) -> None:
    q = np.array([0.2, 0.7, -0.3, -1.4, 0.5, 0.8, 0.1])
    E = iiwa.link_placements(q)[4, :3, 3]  # elbow: centre of link 4's 0.08 m ball
    ball = Obstacle("ball", "sphere", pose=T_at(*E), radius=0.05)
    m = CollisionModel(iiwa, [ball], self_collision=False)
    c = m.clearance_q(q)
    assert c.distance[0] == pytest.approx(-0.13, abs=1e-6)
    assert c.pair[0] == ("iiwa_link_4", "ball") and not c.free[0]
    T = iiwa.fk(q)
    psi, gc = iiwa.arm_angle(q)
    assert m.clearance(T, gc, psi).distance[0] == pytest.approx(-0.13, abs=1e-6)
    # a deeply penetrating box: signed distance (EPA), not zero
    box = Obstacle("box", "box", pose=T_at(*E), size=(0.3, 0.3, 0.3))
    assert CollisionModel(iiwa, [box], self_collision=False).clearance_q(q).distance[0] < -0.1


def test_brute_force_placements_match_pinocchio(iiwa: Robot) -> None:
    bf = BruteForce(iiwa, [], 0.0)
    q = np.random.default_rng(2).uniform(iiwa.lower, iiwa.upper, size=(6, 7))
    X = bf.placements(q)
    gd = pin.GeometryData(iiwa.collision_model)
    data = iiwa.model.createData()
    for n in range(q.shape[0]):
        pin.forwardKinematics(iiwa.model, data, q[n])
        pin.updateGeometryPlacements(iiwa.model, data, iiwa.collision_model, gd)
        for k in range(len(gd.oMg)):
            np.testing.assert_allclose(iiwa.base @ gd.oMg[k].homogeneous, X[n, k], atol=1e-12)


@pytest.mark.parametrize("name", ["tabletop", "mesh_bin", "shelf"])
def test_compiled_sorted_bounds_equal_numpy_bounds(name: str) -> None:
    """The compiled, sorted lower bounds are `bounds` (numpy) with the overlapping ones at
    -inf, each row in stable increasing order."""
    from planner.sets.collision.checker import bounds, placements_q, sorted_bounds_of

    _, m = scene_and_model(name)
    q = np.random.default_rng(8).uniform(m.robot.lower, m.robot.upper, size=(200, 7))
    X = placements_q(m, q)[1]
    n = len(m.tables.all_pairs)
    ref = bounds(X[..., :3, 3], m.tables.bounds_all, n)
    ref[ref <= 0.0] = -math.inf
    order, lbs = sorted_bounds_of(X, m.tables.bounds_all, n)
    want = np.argsort(ref, axis=1, kind="stable")
    assert np.array_equal(order, want)
    assert np.allclose(lbs, np.take_along_axis(ref, want, axis=1), atol=1e-12, rtol=0)
    assert np.isneginf(lbs).any() and np.isfinite(lbs).any()
