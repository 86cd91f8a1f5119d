"""Tests for sets.collision.geometry: what moves with Ψ, carriers, arm points."""

from __future__ import annotations

import coal
import numpy as np
import pytest

from planner.robot.model import Robot
from planner.sets.collision import arm_points, classify_geometry, link_motion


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
