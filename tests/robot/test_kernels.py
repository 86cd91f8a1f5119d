"""The compiled kernels against the numpy / plain-Python reference they were ported from.

References (kept in the package for this purpose): `ik_scalar.terms_scalar` + `joints_scalar`
(scalar IK), `ik.arm_angle_terms` + `ik.joints_from_terms` (batched numpy IK) and
`limits.joint_limit_intervals` (closed-form sets in pure Python on `IntervalSet`). Independent
oracle on top: Pinocchio FK of the URDF (`robot.fk`) closes every kernel solution.
Tolerance 1e-12 [rad] throughout (angles compared modulo 2 pi, since +pi and -pi are one angle).
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
from conftest import random_in_limits
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.core.intervals import IntervalSet
from planner.robot import ik as _ik
from planner.robot import ik_scalar as _iks
from planner.robot import limits as _limits
from planner.robot.ik import GC
from planner.robot.model import Robot, load_robot, packaged_urdf

TOL = 1e-12


def ref_ik(robot: Robot, T: np.ndarray, psi: float, gc: GC) -> np.ndarray:
    """Scalar reference: the plain-float IK, the URDF map and the robot's polish / snap."""
    terms = _iks.terms_scalar(robot.canonical_pose_rows(T), robot.geometry, gc.elbow)
    qc = _iks.joints_scalar(terms, psi, gc.arm, gc.wrist)
    return robot._finish(T, robot.srs.from_canonical(np.array(qc)))


def ref_ik_batch(robot: Robot, T: np.ndarray, psi: np.ndarray, gc: GC) -> np.ndarray:
    """Batched numpy reference (the previous `Robot.ik_batch`)."""
    terms, _ = _ik.arm_angle_terms(robot.to_canonical_pose(T), robot.geometry, gc.elbow)
    qc = _ik.joints_from_terms(terms, psi, gc.arm, gc.wrist)
    return robot._finish(T, robot.srs.from_canonical(qc))


def ref_sets(robot: Robot, T: np.ndarray, gc: GC) -> dict[int, IntervalSet]:
    terms = _iks.terms_scalar(robot.canonical_pose_rows(T), robot.geometry, gc.elbow)
    return _limits.joint_limit_intervals(robot._joint_limits, terms, gc, per_joint=True)  # type: ignore[no-any-return]


def angle_diff(a: np.ndarray, b: np.ndarray) -> float:
    d = np.abs(np.asarray(a) - np.asarray(b))
    return float(np.max(np.minimum(d, 2.0 * math.pi - d)))


def assert_sets_equal(a: IntervalSet, b: IntervalSet, tol: float = TOL) -> None:
    assert len(a) == len(b), (a, b)
    if len(a):
        np.testing.assert_allclose(np.array(a.intervals), np.array(b.intervals), rtol=0, atol=tol)


def check_pose(robot: Robot, T: np.ndarray, psis: np.ndarray) -> None:
    """Every kernel path equals its reference at these psi, all 8 GC; FK closes."""
    sm = robot.self_motion(T)
    Tp = _ik.check_pose(T)  # T itself, or its rotation projected onto SO(3)
    for gc in GC.all():
        q_many = sm.ik(psis, gc)
        assert angle_diff(q_many, ref_ik_batch(robot, T, psis, gc)) <= TOL
        for k, psi in enumerate(psis):
            q = sm.ik(float(psi), gc)
            assert angle_diff(q, ref_ik(robot, T, float(psi), gc)) <= TOL
            assert angle_diff(q, q_many[k]) <= TOL
            assert np.abs(robot.fk(q) - Tp).max() <= 1e-9  # Pinocchio oracle
        got = sm.joint_limit_intervals(gc, per_joint=True)
        want = ref_sets(robot, T, gc)
        for j in range(1, 8):
            assert_sets_equal(got[j], want[j])
        assert_sets_equal(sm.joint_limit_intervals(gc), IntervalSet.intersect_all(want.values()))


@settings(max_examples=60, deadline=None)
@given(
    u=st.lists(st.floats(0.0, 1.0), min_size=7, max_size=7),
    psis=st.lists(st.floats(-math.pi, math.pi), min_size=1, max_size=4),
)
def test_kernels_equal_the_reference_on_random_poses(
    iiwa: Robot, u: list[float], psis: list[float]
) -> None:
    q = iiwa.lower + np.array(u) * (iiwa.upper - iiwa.lower)
    check_pose(iiwa, iiwa.fk(q), np.array(psis))


def canonical_pose(robot: Robot, qc: np.ndarray) -> np.ndarray:
    """World tip pose of canonical joint angles qc (through the URDF's Pinocchio FK)."""
    return robot.fk(robot.srs.from_canonical(qc))


def with_own_psi(robot: Robot, qc: np.ndarray, psis: np.ndarray) -> np.ndarray:
    """psis and the arm angle of qc itself, where the singular configuration is met."""
    return np.append(psis, robot.arm_angle(robot.srs.from_canonical(qc))[0])


def test_singular_q2_zero_and_q6_zero(iiwa: Robot, drake: Robot) -> None:
    rng = np.random.default_rng(20)
    psis = np.array([-3.0, -1.0, 0.0, 0.5, 2.9])
    for robot in (iiwa, drake):
        for _ in range(4):
            qc = rng.uniform(-1.5, 1.5, size=7)
            for zero in ((1,), (5,), (1, 5)):
                qz = qc.copy()
                qz[list(zero)] = 0.0
                check_pose(robot, canonical_pose(robot, qz), with_own_psi(robot, qz, psis))


def test_singular_wrist_centre_on_the_base_axis(iiwa: Robot, drake: Robot) -> None:
    psis = np.array([-2.0, 0.0, 1.0, 3.1])
    for robot in (iiwa, drake):
        g = robot.geometry
        for q2 in (0.3, -0.7):
            # W_x = d_se sin q2 + d_ew sin(q2 + q4) = 0 with q1 = q3 = 0: W on the base z axis
            q4 = math.asin(-g.d_se * math.sin(q2) / g.d_ew) - q2
            qc = np.array([0.4, q2, 0.0, q4, -0.8, 1.1, 0.3])
            T = canonical_pose(robot, qc)
            W = robot.to_canonical_pose(T)[:3, 3] - g.d_wt * robot.to_canonical_pose(T)[:3, 2]
            assert math.hypot(W[0], W[1]) < 1e-12
            check_pose(robot, T, with_own_psi(robot, qc, psis))


def test_singular_elbow_stretched(iiwa: Robot, drake: Robot) -> None:
    psis = np.array([-2.5, 0.0, 1.5])
    for robot in (iiwa, drake):
        for qc in ([0.3, 0.8, -0.4, 0.0, 0.6, -0.9, 0.2], [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]):
            T = canonical_pose(robot, np.array(qc))
            sm = robot.self_motion(T)
            assert abs(sm.reach_excess) < 1e-9
            check_pose(robot, T, with_own_psi(robot, np.array(qc), psis))


def test_batched_ik_over_poses_equals_the_reference(iiwa: Robot, drake: Robot) -> None:
    for robot in (iiwa, drake):
        Q = random_in_limits(robot, 30, seed=21)
        T = np.stack([robot.fk(q) for q in Q])
        grid = np.linspace(-3.0, 3.0, 11)
        for gc in GC.all():
            for psi in (np.broadcast_to(grid, (30, 11)), grid[:1] + Q[:, 0], grid[None, :]):
                got = robot.ik_batch(T, psi, gc)
                assert angle_diff(got, ref_ik_batch(robot, T, psi, gc)) <= TOL
        # two batch dimensions, one Ψ per pose
        T2 = T.reshape(5, 6, 4, 4)
        psi2 = np.linspace(-1, 1, 30).reshape(5, 6)
        got = robot.ik_batch(T2, psi2, (1, -1, 1))
        assert got.shape == (5, 6, 7)
        assert angle_diff(got, ref_ik_batch(robot, T2, psi2, GC(1, -1, 1))) <= TOL


def test_batched_ik_nan_rows_for_unreachable_poses(iiwa: Robot) -> None:
    Q = random_in_limits(iiwa, 4, seed=22)
    T = np.stack([iiwa.fk(q) for q in Q])
    T[2, :3, 3] = [3.0, 0.0, 0.5]
    q = iiwa.ik_batch(T, np.zeros((4, 3)), (1, 1, 1), on_unreachable="nan")
    assert np.isnan(q[2]).all() and np.isfinite(q[[0, 1, 3]]).all()
    ref = ref_ik_batch(iiwa, T[[0, 1, 3]], np.zeros((3, 3)), GC(1, 1, 1))
    assert angle_diff(q[[0, 1, 3]], ref) <= TOL


def rounded_rpy_urdf(tmp: Path) -> Path:
    """The packaged iiwa14 with every rpy printed to 4 decimals: near-SRS, polished."""

    def fmt(m: re.Match[str]) -> str:
        return 'rpy="' + " ".join(f"{float(v):.4f}" for v in m.group(1).split()) + '"'

    path = tmp / "iiwa14_rpy4.urdf"
    path.write_text(re.sub(r'rpy="([^"]*)"', fmt, packaged_urdf().read_text()))
    return path


def test_polished_robot_equals_the_reference(tmp_path: Path) -> None:
    near = load_robot(rounded_rpy_urdf(tmp_path))
    assert near.chain is not None
    rng = np.random.default_rng(23)
    for q in random_in_limits(near, 8, seed=24):
        T = near.fk(q)
        psis = rng.uniform(-math.pi, math.pi, 3)
        sm = near.self_motion(T)
        for gc in GC.all():
            got = sm.ik(psis, gc)
            assert angle_diff(got, ref_ik_batch(near, T, psis, gc)) <= TOL
            for k in range(3):
                q1 = near.ik(T, float(psis[k]), gc)
                assert angle_diff(q1, ref_ik(near, T, float(psis[k]), gc)) <= TOL
                assert np.abs(near.fk(q1) - T).max() <= 1e-10  # the URDF's own FK
            want = ref_sets(near, T, gc)
            assert_sets_equal(
                sm.joint_limit_intervals(gc), IntervalSet.intersect_all(want.values())
            )


def test_poses_needing_projection_take_the_reference_path(iiwa: Robot) -> None:
    """A rotation printed to 4 decimals (not orthonormal to 1e-13) is projected as before."""
    T = np.round(iiwa.fk(np.array([0.3, 0.7, -0.2, -1.1, 0.4, 0.8, -0.5])), 4)
    check_pose(iiwa, T, np.array([-1.0, 0.2, 2.0]))


def test_joint_limit_sets_equal_reference_with_asymmetric_and_reversed_limits(
    drake: Robot,
) -> None:
    """Drake's iiwa (joint 4 reversed in the canonical map): many poses, all GC."""
    rng = np.random.default_rng(25)
    for q in random_in_limits(drake, 40, seed=26):
        T = drake.fk(q)
        sm = drake.self_motion(T)
        for gc in GC.all():
            got = sm.joint_limit_intervals(gc, per_joint=True)
            want = ref_sets(drake, T, gc)
            for j in range(1, 8):
                assert_sets_equal(got[j], want[j])
        psi = float(rng.uniform(-math.pi, math.pi))
        assert angle_diff(sm.ik(psi, (1, 1, 1)), ref_ik(drake, T, psi, GC(1, 1, 1))) <= TOL


@pytest.mark.slow
def test_kernels_equal_the_reference_on_2000_poses(iiwa: Robot, drake: Robot) -> None:
    rng = np.random.default_rng(27)
    for robot in (iiwa, drake):
        for q in random_in_limits(robot, 1000, seed=28):
            check_pose(robot, robot.fk(q), rng.uniform(-math.pi, math.pi, 3))
