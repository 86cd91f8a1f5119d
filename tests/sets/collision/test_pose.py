"""Tests for sets.collision.pose: placements at any Ψ from one pose's context."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from planner.robot.ik import ArmAngleTerms
from planner.robot.model import Robot
from planner.sets.collision import CollisionModel
from planner.sets.collision.scan.pose import placements, pose_context


@pytest.mark.parametrize("which", ["iiwa", "drake"])
def test_fast_placements_match_ik(which: str, iiwa: Robot, drake_robot: Robot) -> None:
    """The swing rotation about S-W (and the IK path) reproduce the carrier placements."""
    robot = iiwa if which == "iiwa" else drake_robot
    m = CollisionModel(robot)
    rng = np.random.default_rng(11)
    psi = np.linspace(-3.0, 3.0, 13)
    for qk in rng.uniform(robot.lower, robot.upper, size=(8, 7)):
        T = robot.fk(qk)
        gc = robot.arm_angle(qk)[1]
        pose = pose_context(m, T, gc)
        X, _, _ = placements(m, pose, psi)
        L = robot.link_placements(robot.ik(T, psi, gc))
        for k in m.tables.moving:
            g = m.geometries[k]
            ref = L[:, g.carrier] @ g.placement
            np.testing.assert_allclose(X[:, m.tables.slot[k]], ref, atol=1e-9)


def test_compiled_placements_equal_reference(drake_robot: Robot) -> None:
    """The compiled general-carrier placements equal the numpy IK path to 1e-12, also next to
    the shoulder and wrist singularities."""
    robot = drake_robot
    m = CollisionModel(robot)
    assert m.tables.general
    rng = np.random.default_rng(12)
    q = rng.uniform(robot.lower, robot.upper, size=(10, 7))
    q[:3, 1] = [1e-7, -0.02, 0.05]
    q[3:6, 5] = [-1e-7, 0.02, -0.05]
    for qk in q:
        T = robot.fk(qk)
        psi0, gc = robot.arm_angle(qk)
        pose = pose_context(m, T, gc)
        assert pose.kernel_terms is not None
        # the same IK terms for both (near q2 = 0 the Euler split amplifies 1e-16 differences)
        kt = pose.kernel_terms
        ref = replace(pose, terms=ArmAngleTerms(np.float64(pose.q4), *kt))
        psi = np.concatenate([[psi0], rng.uniform(-np.pi, np.pi, 30)])
        X, ths, thw = placements(m, pose, psi)
        Xr, thsr, thwr = placements(m, ref, psi, compiled=False)
        np.testing.assert_allclose(X, Xr, rtol=0, atol=1e-12)
        assert ths is not None and thsr is not None and thw is not None and thwr is not None
        np.testing.assert_allclose(ths, thsr, rtol=0, atol=1e-12)
        np.testing.assert_allclose(thw, thwr, rtol=0, atol=1e-12)
