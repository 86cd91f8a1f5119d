"""verify_trajectory's checks at their edges: the violations the mutation run showed untested.

Each test feeds one deliberately bad trajectory (a lower limit, a negative velocity or
acceleration, a tool rotated but not moved off the path, self clearance below the self margin,
a tool off the path by 2x its tolerance) and a good one just inside the same bound, so that a
check dropped, a sign lost or a tolerance loosened fails a test.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest

from planner.errors import TrajectoryCheck, VerificationError
from planner.planning.paths.spec import LinePath
from planner.planning.timing.verify import verify_trajectory
from planner.robot.model import Robot

# The documented tolerances (planning/verify.py, README), written out: a test that read them from
# the module would move with a loosened constant instead of catching it.
PATH_TOL_M, PATH_TOL_RAD, LIMIT_TOL_REL = 1e-4, 1e-3, 1e-6

Q0 = np.array([0.1, 0.5, 0.0, -1.2, 0.0, 0.9, 0.0])


def _still(robot: Robot) -> SimpleNamespace:
    q = np.tile(Q0, (3, 1))
    return SimpleNamespace(
        t=np.array([0.0, 0.01, 0.02]), s=np.zeros(3), q=q, dq=np.zeros((3, 7)), ddq=np.zeros((3, 7))
    )


class _Clear:
    """A collision stand-in: clearance to obstacles and between links as given [m]."""

    def __init__(self, obstacle: float, self_: float, margin: float, self_margin: float) -> None:
        self.margin, self.self_margin = margin, self_margin
        self._o, self._s = obstacle, self_

    def clearance_q(self, q: np.ndarray) -> SimpleNamespace:
        n = len(q)
        return SimpleNamespace(
            distance=np.full(n, min(self._o, self._s)),
            obstacle_distance=np.full(n, self._o),
            self_distance=np.full(n, self._s),
            pair=[("iiwa_link_2", "iiwa_link_6")] * n,
        )


FREE = _Clear(1.0, 1.0, 0.0, 0.0)


def _run(robot: Robot, traj: SimpleNamespace, path: LinePath | None = None, coll=FREE):  # type: ignore[no-untyped-def]
    return verify_trajectory(robot, coll, path, traj, robot.velocity_limits, np.full(7, 8.0))


def test_lower_position_limit(iiwa: Robot) -> None:
    traj = _still(iiwa)
    traj.q[1, 2] = iiwa.lower[2] - 1e-6
    with pytest.raises(VerificationError, match="joint 3 position limit") as info:
        _run(iiwa, traj)
    assert info.value.bound == pytest.approx(iiwa.lower[2] - 1e-9, abs=1e-15)
    traj.q[1, 2] = iiwa.lower[2] - 0.5e-9  # within the 1e-9 rad rounding allowance
    _run(iiwa, traj)


@pytest.mark.parametrize(
    ("attr", "limit", "what"), [("dq", "vel", "velocity"), ("ddq", "acc", "acceleration")]
)
def test_negative_rates_are_checked(iiwa: Robot, attr: str, limit: str, what: str) -> None:
    bound = iiwa.velocity_limits[4] if limit == "vel" else 8.0
    traj = _still(iiwa)
    getattr(traj, attr)[2, 4] = -bound * (1 + 10 * LIMIT_TOL_REL)
    with pytest.raises(VerificationError, match=f"joint 5 {what} limit") as info:
        _run(iiwa, traj)
    assert info.value.check in (TrajectoryCheck.VELOCITY_LIMIT, TrajectoryCheck.ACCELERATION_LIMIT)
    getattr(traj, attr)[2, 4] = -bound * (1 + 0.1 * LIMIT_TOL_REL)  # within the tolerance
    _run(iiwa, traj)


def _path_from(T0: np.ndarray) -> LinePath:
    T1 = T0.copy()
    T1[0, 3] += 0.01
    return LinePath(T0, T1)


def test_tool_rotated_on_the_path_position(iiwa: Robot) -> None:
    """Same tool position, rotation off by 2x the tolerance: rejected; by half of it: accepted."""
    T0 = iiwa.fk(Q0)
    for factor, bad in ((2.0, True), (0.5, False)):
        Tr = T0.copy()
        Tr[:3, :3] = T0[:3, :3] @ pin.exp3(np.array([0.0, 0.0, factor * PATH_TOL_RAD]))
        traj = _still(iiwa)
        if bad:
            with pytest.raises(VerificationError, match="leaves the path") as info:
                _run(iiwa, traj, _path_from(Tr))
            assert info.value.check is TrajectoryCheck.PATH
        else:
            _, (pe, re) = _run(iiwa, traj, _path_from(Tr))
            assert pe < 1e-12 and re == pytest.approx(factor * PATH_TOL_RAD, rel=1e-6)


def test_tool_off_the_path_by_twice_the_tolerance(iiwa: Robot) -> None:
    T0 = iiwa.fk(Q0)
    for factor, bad in ((2.0, True), (0.5, False)):
        Tp = T0.copy()
        Tp[1, 3] += factor * PATH_TOL_M  # sideways, off the line
        traj = _still(iiwa)
        if bad:
            with pytest.raises(VerificationError, match="leaves the path"):
                _run(iiwa, traj, _path_from(Tp))
        else:
            _, (pe, _) = _run(iiwa, traj, _path_from(Tp))
            assert pe == pytest.approx(factor * PATH_TOL_M, rel=1e-6)


def test_obstacle_clearance_is_reported_when_a_self_pair_is_nearer(iiwa: Robot) -> None:
    # the obstacles fail their margin while the nearest pair overall is a (clear) self pair:
    # the error gives the obstacle clearance and bound, and names no pair it does not know
    low_obs = _Clear(obstacle=0.015, self_=0.004, margin=0.02, self_margin=0.0)
    with pytest.raises(VerificationError, match=r"obstacle clearance 0\.0150 m below") as info:
        _run(iiwa, _still(iiwa), coll=low_obs)
    assert info.value.value == 0.015 and info.value.bound == 0.02
    assert info.value.pair == ("", "")


def test_self_clearance_below_the_self_margin(iiwa: Robot) -> None:
    low_self = _Clear(obstacle=1.0, self_=0.004, margin=0.02, self_margin=0.005)
    with pytest.raises(VerificationError, match="below the margin") as info:
        _run(iiwa, _still(iiwa), coll=low_self)
    assert info.value.check is TrajectoryCheck.CLEARANCE
    assert info.value.pair == ("iiwa_link_2", "iiwa_link_6")
    assert info.value.value == 0.004 and info.value.bound == 0.005
    assert "self clearance 0.0040 m below the margin 0.005 m" in str(info.value)
    ok_self = _Clear(obstacle=1.0, self_=0.006, margin=0.02, self_margin=0.005)
    clear, _ = _run(iiwa, _still(iiwa), coll=ok_self)
    assert clear == 1.0  # the reported clearance is to obstacles
