"""The compiled chain: joint frames and geometry placements equal Pinocchio's."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from planner.robot.model import load_robot
from planner.sets.collision import CollisionModel
from planner.sets.collision.chain import chain_of

from .helpers import DRAKE_URDF


@pytest.mark.parametrize("urdf", [None, DRAKE_URDF])
def test_compiled_frames_and_placements_equal_pinocchio(urdf: Path | None) -> None:
    """The packaged and the Drake iiwa, with a base placement: joint frames equal Pinocchio's
    oMi and Robot.link_placements, geometry placements Pinocchio's oMg (1e-12)."""
    base = np.eye(4)
    base[:3, :3] = pin.rpy.rpyToMatrix(0.3, -0.2, 1.1)
    base[:3, 3] = [0.1, -0.4, 0.25]
    robot = load_robot(urdf, base=base)
    chain = chain_of(robot)
    assert chain is not None
    model = CollisionModel(robot)
    assert model.chain is not None
    q = np.random.default_rng(5).uniform(-3.0, 3.0, size=(40, 7))
    got = chain.frames(q)
    F, X = model.chain.placements_of(q, model.tables.joint_index, model.tables.placement)
    assert np.array_equal(F, got)
    data = robot.model.createData()
    gdata = robot.collision_model.createData()
    for n in range(q.shape[0]):
        pin.forwardKinematics(robot.model, data, q[n])
        pin.updateGeometryPlacements(robot.model, data, robot.collision_model, gdata)
        for j in range(8):
            ref = base @ data.oMi[j].homogeneous
            assert np.allclose(got[n, j], ref[:3], atol=1e-12, rtol=0)
        for g in range(len(gdata.oMg)):
            ref = base @ gdata.oMg[g].homogeneous
            assert np.allclose(X[n, g], ref, atol=1e-12, rtol=0)
    assert np.allclose(got, robot.link_placements(q)[..., :3, :], atol=1e-12, rtol=0)
