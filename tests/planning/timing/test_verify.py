"""Tests for planning.timing.verify: the final step-by-step check rejects each kind of violation."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from planner.errors import InternalError, TrajectoryCheck, VerificationError
from planner.planning.paths.spec import LinePath
from planner.planning.timing.verify import verify_trajectory
from planner.robot.model import Robot


def _case(robot: Robot) -> tuple[LinePath, SimpleNamespace, np.ndarray, np.ndarray]:
    """A 3-step 'trajectory' standing still at q0, and a line path from fk(q0) 1 cm along x."""
    q0 = np.array([0.1, 0.5, 0.0, -1.2, 0.0, 0.9, 0.0])
    T0 = robot.fk(q0)
    T1 = T0.copy()
    T1[0, 3] += 0.01
    q = np.tile(q0, (3, 1))
    traj = SimpleNamespace(
        t=np.array([0.0, 0.01, 0.02]), s=np.zeros(3), q=q, dq=np.zeros((3, 7)), ddq=np.zeros((3, 7))
    )
    return LinePath(T0, T1), traj, robot.velocity_limits, np.full(7, 8.0)


class _NoObstacles:
    margin = 0.0
    self_margin = 0.0

    def clearance_q(self, q: np.ndarray) -> SimpleNamespace:
        n = len(q)
        return SimpleNamespace(
            distance=np.full(n, 1.0),
            obstacle_distance=np.full(n, 1.0),
            self_distance=np.full(n, 1.0),
            pair=[("a", "b")] * n,
        )


def test_accepts_a_trajectory_on_the_path(iiwa: Robot) -> None:
    path, traj, vel, acc = _case(iiwa)
    clear, (pos_err, rot_err) = verify_trajectory(iiwa, _NoObstacles(), path, traj, vel, acc)
    assert clear == 1.0 and pos_err < 1e-9 and rot_err < 1e-9


@pytest.mark.parametrize(
    ("edit", "message", "check", "t", "joint"),
    [
        (
            lambda tr, r: tr.q.__setitem__((1, 3), r.upper[3] + 1e-6),
            "joint 4 position limit",
            TrajectoryCheck.POSITION_LIMIT,
            0.01,
            4,
        ),
        (
            lambda tr, r: tr.dq.__setitem__((1, 0), 1.1 * r.velocity_limits[0]),
            "joint 1 velocity limit",
            TrajectoryCheck.VELOCITY_LIMIT,
            0.01,
            1,
        ),
        (
            lambda tr, r: tr.ddq.__setitem__((2, 6), 9.0),
            "joint 7 acceleration limit",
            TrajectoryCheck.ACCELERATION_LIMIT,
            0.02,
            7,
        ),
        (
            lambda tr, r: tr.s.__setitem__(2, 1.0),
            "leaves the path",
            TrajectoryCheck.PATH,
            0.02,
            None,
        ),
    ],
)
def test_rejects_each_violation(iiwa: Robot, edit, message: str, check, t, joint) -> None:  # type: ignore[no-untyped-def]
    """Each failure is a typed VerificationError (an InternalError: exit code 1) with its data."""
    path, traj, vel, acc = _case(iiwa)
    edit(traj, iiwa)
    with pytest.raises(VerificationError, match=message) as info:
        verify_trajectory(iiwa, _NoObstacles(), path, traj, vel, acc)
    err = info.value
    assert isinstance(err, InternalError) and err.exit_code == 1
    assert err.check is check and err.t == t and err.joint == joint


def test_rejects_clearance_below_the_margin(iiwa: Robot) -> None:
    path, traj, vel, acc = _case(iiwa)
    tight = _NoObstacles()
    tight.margin = 2.0
    with pytest.raises(
        VerificationError,
        match=r"obstacle clearance 1\.0000 m below the margin 2 m at t = 0\.000 s \(a / b\)",
    ) as info:
        verify_trajectory(iiwa, tight, path, traj, vel, acc)
    err = info.value
    assert err.check is TrajectoryCheck.CLEARANCE and err.pair == ("a", "b")
    assert err.value == 1.0 and err.bound == 2.0
