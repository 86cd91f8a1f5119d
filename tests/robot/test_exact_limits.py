"""Joints exactly on their limits: the IK returns them within the limits, the sets keep their Ψ.

Oracle: the joint vector itself. It is within its limits by construction; its pose (Pinocchio FK)
and its own arm angle and configuration must give back a joint vector within the limits, and the
joint-limit set of that pose and configuration must contain that arm angle.
"""

from __future__ import annotations

import numpy as np
import pytest

from planner.robot.limits import LIMIT_SLACK
from planner.robot.model import Robot


def on_limits(robot: Robot, n: int, seed: int) -> np.ndarray:
    """n joint vectors, each with one to three joints exactly on a limit (q4 on one in half)."""
    rng = np.random.default_rng(seed)
    Q = rng.uniform(robot.lower, robot.upper, size=(n, 7))
    for k, q in enumerate(Q):
        joints = rng.choice(7, size=rng.integers(1, 4), replace=False)
        if k % 2 == 0:
            joints = np.union1d(joints, [3])
        for j in joints:
            q[j] = robot.lower[j] if rng.random() < 0.5 else robot.upper[j]
    return Q


def check(robot: Robot, q: np.ndarray) -> None:
    T = robot.fk(q)
    psi, gc = robot.arm_angle(q)
    assert psi in robot.joint_limit_intervals(T, gc), (q.tolist(), psi, gc)
    for sol in (robot.ik(T, psi, gc), robot.ik_batch(T, np.array([psi]), gc)[0]):
        assert robot.within_limits(sol), (q.tolist(), (sol - q).tolist())
        assert np.abs(robot.fk(sol) - T).max() <= 1e-10


@pytest.mark.parametrize("which", ["iiwa", "drake"])
def test_exact_limit_vectors_keep_their_own_psi(which: str, request: pytest.FixtureRequest) -> None:
    robot: Robot = request.getfixturevalue(which)
    for q in on_limits(robot, 300, seed=11):
        check(robot, q)


@pytest.mark.parametrize("which", ["iiwa", "drake"])
@pytest.mark.parametrize("q4_deg", [-120.0, 120.0])
def test_elbow_exactly_on_its_limit(
    which: str, q4_deg: float, request: pytest.FixtureRequest
) -> None:
    """The issue's case: q4 = ±120 deg gave q4 one ulp past the limit and lost whole branches."""
    robot: Robot = request.getfixturevalue(which)
    rng = np.random.default_rng(12)
    for _ in range(40):
        q = rng.uniform(robot.lower, robot.upper)
        q[3] = robot.upper[3] if q4_deg > 0 else robot.lower[3]  # the URDF's limit, to the bit
        if which == "iiwa":
            assert q[3] == np.radians(q4_deg)
        else:  # Drake prints 11 decimals
            assert q[3] == pytest.approx(np.radians(q4_deg), abs=1e-11)
        check(robot, q)


def test_slack_is_rounding_not_motion(iiwa: Robot) -> None:
    """Beyond the slack a joint is outside: q4 just over the limit has an empty q4 set."""
    assert 0 < LIMIT_SLACK <= 1e-12
    q = np.array([0.3, 0.5, -0.2, 0.0, 0.4, 0.6, 0.1])
    q[3] = iiwa.upper[3] + 1e-9
    T = iiwa.fk(q)
    psi, gc = iiwa.arm_angle(q)
    assert iiwa.joint_limit_intervals(T, gc, per_joint=True)[4].is_empty
    assert not iiwa.within_limits(iiwa.ik(T, psi, gc))
