"""Tests for sets.collision.pose: placements at any Ψ from one pose's context."""

from __future__ import annotations

import numpy as np
import pytest

from planner.robot.model import Robot
from planner.sets.collision import CollisionModel
from planner.sets.collision.pose import placements, pose_context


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
