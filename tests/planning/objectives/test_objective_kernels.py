"""The compiled joint term equals the numpy formula it replaced."""

from __future__ import annotations

import numpy as np
import pytest

from planner.planning.objectives.objective import Objective, joint_margins, with_joint_margin
from planner.robot.model import load_robot


def reference(robot, q, objective, joint_margin):
    out = np.full(q.shape[0], -np.inf)
    ok = np.all(np.isfinite(q), axis=1)
    qq = q[ok]
    d = np.minimum(qq - robot.lower, robot.upper - qq).min(axis=1)
    out[ok] = np.where(d >= 0.0, (d + joint_margin) / objective.joint_scale, -np.inf)
    return out


@pytest.mark.parametrize("joint_margin", [0.0, 0.07])
def test_joint_term_equals_numpy(joint_margin):
    robot = with_joint_margin(load_robot(), joint_margin)  # limits reduced, the margin carried
    rng = np.random.default_rng(4)
    q = rng.uniform(robot.lower - 0.3, robot.upper + 0.3, size=(5000, 7))
    q[rng.random(5000) < 0.1, 3] = np.nan
    q[rng.random(5000) < 0.02, 0] = np.inf
    q[:3] = robot.lower, robot.upper, 0.5 * (robot.lower + robot.upper)  # on the limits
    obj = Objective(joint_scale=0.13)
    got = joint_margins(robot, q, obj)
    want = reference(robot, q, obj, joint_margin)
    assert np.array_equal(got, want)
    assert np.isfinite(got).sum() > 100 and np.isneginf(got).sum() > 100
    assert got[0] == got[1] == joint_margin / 0.13
