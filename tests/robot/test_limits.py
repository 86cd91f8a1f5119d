"""Closed-form joint-limit arm-angle sets: the paper's example and dense sampling of the IK."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import random_in_limits

from planner.core.intervals import IntervalSet
from planner.errors import UnreachableError
from planner.robot.ik import GC
from planner.robot.model import Robot

T43 = np.array(
    [
        [0.5336, -0.7707, 0.3481, -0.5840],
        [-0.8381, -0.5372, 0.0953, 0.0320],
        [0.1136, -0.3426, -0.9326, 0.2280],
        [0, 0, 0, 1],
    ]
)
PI = 3.1416  # the paper prints pi as 3.1416


def _close(s: IntervalSet, expected: list[tuple[float, float]], tol: float = 5e-4) -> None:
    got = s.intervals
    assert len(got) == len(expected), (got, expected)
    for (a, b), (c, d) in zip(got, expected, strict=True):
        assert abs(a - c) < tol and abs(b - d) < tol, (got, expected)


def test_paper_tables_5_6_and_eq44(iiwa: Robot) -> None:
    per = iiwa.joint_limit_intervals(T43, (1, 1, 1), per_joint=True)
    assert sorted(per) == [1, 2, 3, 4, 5, 6, 7]
    _close(per[2], [(-2.4483, 2.4483)])  # Table 5
    _close(per[6], [(-2.1080, 1.8828)])
    _close(per[1], [(-2.8833, -0.2680), (0.1828, 2.9654)])  # Table 6
    _close(per[3], [(-3.0076, 3.0076)])
    _close(per[5], [(-PI, 2.9363), (3.1216, PI)])
    _close(per[7], [(-PI, PI)])
    assert per[4].is_full
    _close(iiwa.joint_limit_intervals(T43, (1, 1, 1)), [(-2.1080, -0.2680), (0.1828, 1.8828)])


def _check_against_sampling(robot: Robot, T: np.ndarray, gc: GC, grid: np.ndarray) -> None:
    """Membership on a coarse grid and boundaries on a 1e-5 grid agree with the IK."""
    fine = 1e-5
    s = robot.joint_limit_intervals(T, gc)
    q = robot.ik(T, grid, gc)
    ok = robot.within_limits(q, tol=1e-9)
    inside = s.contains(grid)
    # every grid angle inside the set is within limits to 1e-9 rad ...
    assert np.all(ok[inside]), (gc, s, grid[inside & ~ok][:5])
    # ... and every grid angle within limits is in the set, except next to a boundary
    ends = np.array([e for piece in s.intervals for e in piece]) if s else np.empty(0)
    near = (
        np.min(np.abs(grid[:, None] - ends[None, :]), axis=1) < 2 * fine
        if ends.size
        else np.zeros(grid.shape, bool)
    )
    assert np.all(inside[ok & ~near] | near[ok & ~near]), (gc, s)
    assert not np.any(ok & ~inside & ~near), (gc, s, grid[ok & ~inside & ~near][:5])
    # each boundary: inside one fine step in, outside one fine step out (the 1e-5 grid flips)
    for lo, hi in s.intervals:
        for b, into in ((lo, +1.0), (hi, -1.0)):
            if abs(abs(b) - np.pi) < 1e-12 and s.contains(-b):
                continue  # a piece cut at +-pi, not a real boundary
            if hi - lo < 2 * fine:
                continue  # a touching point: checked by membership above
            qi = robot.ik(T, np.array([b + into * fine, b - into * fine]), gc)
            inn, out = robot.within_limits(qi, tol=1e-9)
            assert inn, (gc, b, s)
            assert not out, (gc, b, s)


def _check_poses_against_sampling(robot: Robot, n: int, seed: int) -> None:
    grid = np.linspace(-np.pi, np.pi, 3142)  # ~2e-3 rad apart
    qs = random_in_limits(robot, n, seed=seed)
    n_nonempty = n_partial = 0
    for q in qs:
        T = robot.fk(q)
        sets = [robot.joint_limit_intervals(T, gc) for gc in GC.all()]
        for gc in GC.all():
            _check_against_sampling(robot, T, gc, grid)
        n_nonempty += any(not s.is_empty for s in sets)
        n_partial += any(not (s.is_empty or s.is_full) for s in sets)
    # every pose comes from a joint vector within limits, so one of its sets holds its Ψ; and
    # most sets have boundaries (the boundary checks above are not vacuous)
    assert n_nonempty == n
    assert n_partial >= n // 2


@pytest.mark.slow
@pytest.mark.parametrize("which", ["iiwa", "drake"])
def test_against_dense_sampling(which: str, request: pytest.FixtureRequest) -> None:
    _check_poses_against_sampling(request.getfixturevalue(which), 500, seed=21)


@pytest.mark.parametrize("which", ["iiwa", "drake"])
def test_against_dense_sampling_quick(which: str, request: pytest.FixtureRequest) -> None:
    """The first poses of the slow oracle, so that `-m "not slow"` still checks some."""
    _check_poses_against_sampling(request.getfixturevalue(which), 12, seed=21)


def test_the_generating_configuration_is_inside(iiwa: Robot) -> None:
    for q in random_in_limits(iiwa, 300, seed=22, margin=1e-6):
        T = iiwa.fk(q)
        psi, gc = iiwa.arm_angle(q)
        assert iiwa.joint_limit_intervals(T, gc).contains(psi, tol=1e-9)


def test_degenerate_poses(iiwa: Robot) -> None:
    grid = np.linspace(-np.pi, np.pi, 6284)
    # wrist centre on the base axis
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])
    T[:3, 3] = [0.0, 0.0, 0.95 - 0.126]
    # an elbow-stretched pose and poses crossing q2 = 0 / q6 = 0 along the self-motion
    q_str = np.array([0.3, 0.5, 0.0, 0.0, 0.2, 0.4, 0.1])
    q_al = np.array([0.4, 0.0, 0.3, 1.2, 0.5, 0.0, 0.6])
    for pose in (T, iiwa.fk(q_str), iiwa.fk(q_al)):
        for gc in GC.all():
            s = iiwa.joint_limit_intervals(pose, gc)
            assert all(np.isfinite(v) for p in s.intervals for v in p)
            _check_against_sampling(iiwa, pose, gc, grid)
    # empty set: joint 4 beyond its limit (wrist very close to the shoulder)
    Tc = np.eye(4)
    Tc[:3, 3] = [0.05, 0.0, 0.36 + 0.126 + 0.05]
    assert iiwa.joint_limit_intervals(Tc, (1, 1, 1)).is_empty
    # whole circle: a pose whose self-motion keeps every joint well inside its limits
    mild = iiwa.fk(np.array([0.0, 0.25, 0.0, 1.0, 0.0, 0.3, 0.0]))
    per = iiwa.joint_limit_intervals(mild, (1, 1, 1), per_joint=True)
    assert all(per[j].is_full for j in (1, 2, 4, 6, 7)) and not per[3].is_full
    _check_against_sampling(iiwa, mild, GC(1, 1, 1), grid)


def test_unreachable_pose_raises(iiwa: Robot) -> None:
    T = np.eye(4)
    T[:3, 3] = [2.0, 0.0, 0.5]
    with pytest.raises(UnreachableError):
        iiwa.joint_limit_intervals(T, (1, 1, 1))


@pytest.fixture(scope="module")
def asym_robot(tmp_path_factory: pytest.TempPathFactory) -> Robot:
    """The packaged iiwa with asymmetric limits on joints 2 and 3."""
    from planner.robot.model import load_robot, packaged_urdf

    text = packaged_urdf().read_text()
    text = text.replace(
        'lower="-2.0943951023931953" upper="2.0943951023931953" effort="320"',
        'lower="-0.5" upper="1.9" effort="320"',
    )
    text = text.replace(
        'lower="-2.9670597283903604" upper="2.9670597283903604" effort="176"',
        'lower="-1.0" upper="2.5" effort="176"',
    )
    path = tmp_path_factory.mktemp("urdf") / "asym.urdf"
    path.write_text(text)
    return load_robot(path)


def _check_asymmetric(robot: Robot, n: int) -> None:
    assert robot.lower[1] == pytest.approx(-0.5) and robot.upper[2] == pytest.approx(2.5)
    grid = np.linspace(-np.pi, np.pi, 3142)
    for q in random_in_limits(robot, n, seed=23):
        T = robot.fk(q)
        for gc in GC.all():
            _check_against_sampling(robot, T, gc, grid)


@pytest.mark.slow
def test_asymmetric_limits(asym_robot: Robot) -> None:
    _check_asymmetric(asym_robot, 60)


def test_asymmetric_limits_quick(asym_robot: Robot) -> None:
    """The first poses of the slow oracle, so that `-m "not slow"` still checks some."""
    _check_asymmetric(asym_robot, 6)
