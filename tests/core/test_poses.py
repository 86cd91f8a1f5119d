"""Tests for core.poses: rpy/quaternion conversions, SO(3) projection, slerp, pose errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from planner.core.poses import (
    invert_pose,
    make_pose,
    matrix_to_quat,
    matrix_to_rpy,
    pose_error,
    pose_from_xyz_rpy,
    project_to_so3,
    quat_to_matrix,
    rotation_distance,
    rpy_to_matrix,
    skew,
    slerp,
    so3_exp,
    so3_log,
)
from planner.errors import InputError

angle = st.floats(-math.pi, math.pi, allow_nan=False)
rpy_st = st.tuples(angle, st.floats(-1.5, 1.5), angle)


def rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def random_rotations(n: int, seed: int = 0) -> np.ndarray:
    return Rotation.random(n, random_state=np.random.default_rng(seed)).as_matrix()


@settings(deadline=None, max_examples=60)
@given(rpy_st)
def test_rpy_is_fixed_axis_rz_ry_rx(rpy: tuple[float, float, float]) -> None:
    r, p, y = rpy
    expected = rz(y) @ ry(p) @ rx(r)
    np.testing.assert_allclose(rpy_to_matrix(rpy), expected, atol=1e-14)
    # scipy lower-case "xyz" = extrinsic (fixed) axes
    np.testing.assert_allclose(
        rpy_to_matrix(rpy), Rotation.from_euler("xyz", rpy).as_matrix(), atol=1e-14
    )


@settings(deadline=None, max_examples=60)
@given(rpy_st)
def test_matrix_to_rpy_roundtrip(rpy: tuple[float, float, float]) -> None:
    out = matrix_to_rpy(rpy_to_matrix(rpy))
    np.testing.assert_allclose(rpy_to_matrix(out), rpy_to_matrix(rpy), atol=1e-12)
    assert abs(out[1] - rpy[1]) < 1e-9  # pitch in (-pi/2, pi/2) is unique


def test_matrix_to_rpy_gimbal_lock() -> None:
    for pitch in (math.pi / 2, -math.pi / 2):
        R = rpy_to_matrix([0.4, pitch, -1.1])
        out = matrix_to_rpy(R)
        assert out[0] == 0.0
        assert abs(out[1] - pitch) < 1e-12
        np.testing.assert_allclose(rpy_to_matrix(out), R, atol=1e-12)


def test_rpy_vectorised() -> None:
    rng = np.random.default_rng(1)
    rpy = rng.uniform(-3, 3, size=(4, 5, 3))
    R = rpy_to_matrix(rpy)
    assert R.shape == (4, 5, 3, 3)
    np.testing.assert_allclose(R[2, 3], rpy_to_matrix(rpy[2, 3]), atol=1e-15)
    back = matrix_to_rpy(R)
    assert back.shape == (4, 5, 3)
    np.testing.assert_allclose(rpy_to_matrix(back), R, atol=1e-12)


def test_quaternion_conversions_match_scipy() -> None:
    rng = np.random.default_rng(2)
    q = rng.normal(size=(20, 4)) * 3.0  # not normalised on purpose
    R = quat_to_matrix(q)
    np.testing.assert_allclose(R, Rotation.from_quat(q).as_matrix(), atol=1e-12)
    q2 = matrix_to_quat(R)
    assert np.all(q2[:, 3] >= 0.0)
    np.testing.assert_allclose(np.linalg.norm(q2, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(quat_to_matrix(q2), R, atol=1e-12)
    # [x, y, z, w] order: 90 deg about z
    np.testing.assert_allclose(
        quat_to_matrix([0, 0, math.sin(math.pi / 4), math.cos(math.pi / 4)]),
        rz(math.pi / 2),
        atol=1e-15,
    )


def test_quat_zero_norm_and_bad_shape() -> None:
    with pytest.raises(InputError, match="zero norm"):
        quat_to_matrix([0.0, 0.0, 0.0, 0.0])
    with pytest.raises(InputError, match="shape"):
        quat_to_matrix([1.0, 0.0, 0.0])
    with pytest.raises(InputError, match="non-finite"):
        quat_to_matrix([np.nan, 0.0, 0.0, 1.0])


def test_make_pose_and_inverse() -> None:
    R = rpy_to_matrix([0.1, 0.2, 0.3])
    T = make_pose([1.0, 2.0, 3.0], R)
    assert T.shape == (4, 4)
    np.testing.assert_array_equal(T[3], [0, 0, 0, 1])
    np.testing.assert_array_equal(T[:3, :3], R)
    np.testing.assert_array_equal(T[:3, 3], [1, 2, 3])
    np.testing.assert_allclose(pose_from_xyz_rpy([1.0, 2.0, 3.0], [0.1, 0.2, 0.3]), T)
    np.testing.assert_allclose(T @ invert_pose(T), np.eye(4), atol=1e-15)
    np.testing.assert_array_equal(make_pose([1.0, 0.0, 0.0])[:3, :3], np.eye(3))
    batch = make_pose(np.zeros((6, 3)), random_rotations(6))
    assert batch.shape == (6, 4, 4)
    np.testing.assert_allclose(
        batch @ invert_pose(batch), np.broadcast_to(np.eye(4), (6, 4, 4)), atol=1e-14
    )


def test_invert_pose_is_batched_and_exact() -> None:
    rng = np.random.default_rng(5)
    T = make_pose(rng.normal(size=(24, 3)), random_rotations(24, seed=3)).reshape(2, 3, 4, 4, 4)
    inv = invert_pose(T)
    assert inv.shape == (2, 3, 4, 4, 4)
    for idx in np.ndindex(2, 3, 4):
        R, p = T[idx][:3, :3], T[idx][:3, 3]
        np.testing.assert_array_equal(inv[idx], invert_pose(T[idx]))  # batch = one by one
        np.testing.assert_array_equal(inv[idx][:3, :3], R.T)
        np.testing.assert_array_equal(inv[idx][:3, 3], -R.T @ p)  # bit for bit
        np.testing.assert_array_equal(inv[idx][3], [0, 0, 0, 1])
    with pytest.raises(InputError, match="T"):
        invert_pose(np.eye(3))


def test_project_to_so3() -> None:
    R = random_rotations(1, seed=3)[0]
    np.testing.assert_allclose(project_to_so3(R), R, atol=1e-14)
    rng = np.random.default_rng(3)
    noisy = R + 1e-4 * rng.normal(size=(3, 3))
    P = project_to_so3(noisy)
    np.testing.assert_allclose(P.T @ P, np.eye(3), atol=1e-14)
    assert abs(np.linalg.det(P) - 1.0) < 1e-14
    assert np.linalg.norm(P - R) < 1e-3
    with pytest.raises(
        InputError, match=r"\|\|R\^T R - I\|\| = 0\.0[0-9]+ exceeds tolerance 0\.001"
    ):
        project_to_so3(R + 0.01 * np.eye(3))
    with pytest.raises(InputError, match="determinant -1 < 0"):
        project_to_so3(np.diag([1.0, 1.0, -1.0]))
    # looser tolerance accepts the same matrix
    assert project_to_so3(R + 0.01 * np.eye(3), tol=0.1).shape == (3, 3)
    stack = project_to_so3(random_rotations(5))
    assert stack.shape == (5, 3, 3)


def test_exp_log_and_skew() -> None:
    rng = np.random.default_rng(4)
    w = rng.normal(size=(50, 3))
    w *= (rng.uniform(0, 3.1, 50) / np.linalg.norm(w, axis=1))[:, None]
    R = so3_exp(w)
    np.testing.assert_allclose(R, Rotation.from_rotvec(w).as_matrix(), atol=1e-13)
    np.testing.assert_allclose(so3_log(R), w, atol=1e-10)
    tiny = np.array([1e-9, -2e-9, 3e-10])
    np.testing.assert_allclose(so3_exp(tiny), np.eye(3) + skew(tiny), atol=1e-17)
    v = rng.normal(size=3)
    np.testing.assert_allclose(skew(w[0]) @ v, np.cross(w[0], v), atol=1e-15)


def test_rotation_distance() -> None:
    for theta in (0.0, 1e-9, 1e-5, 0.3, 2.0, math.pi - 1e-6, math.pi):
        A = rpy_to_matrix([0.3, -0.2, 1.0])
        B = (
            A
            @ Rotation.from_rotvec(theta * np.array([1.0, 2.0, -0.5]) / math.sqrt(5.25)).as_matrix()
        )
        d = rotation_distance(A, B)
        assert isinstance(d, float)
        assert abs(d - theta) < 1e-12
        assert abs(rotation_distance(B, A) - d) < 1e-12
    # tiny angles stay accurate (arccos of the trace would give ~1e-8)
    assert abs(rotation_distance(np.eye(3), rz(1e-10)) - 1e-10) < 1e-20
    Rs = random_rotations(8, seed=5)
    dv = rotation_distance(Rs, np.eye(3))
    assert dv.shape == (8,)
    ref = np.linalg.norm(Rotation.from_matrix(Rs).as_rotvec(), axis=1)
    np.testing.assert_allclose(dv, ref, atol=1e-12)


def test_slerp() -> None:
    R0 = rpy_to_matrix([0.2, 0.1, -0.4])
    R1 = rpy_to_matrix([-1.0, 0.6, 2.0])
    theta = rotation_distance(R0, R1)
    np.testing.assert_allclose(slerp(R0, R1, 0.0), R0, atol=1e-14)
    np.testing.assert_allclose(slerp(R0, R1, 1.0), R1, atol=1e-12)
    t = np.linspace(0.0, 1.0, 11)
    Rt = slerp(R0, R1, t)
    assert Rt.shape == (11, 3, 3)
    # constant angular rate along one geodesic
    np.testing.assert_allclose(rotation_distance(R0, Rt), t * theta, atol=1e-12)
    np.testing.assert_allclose(rotation_distance(Rt, R1), (1 - t) * theta, atol=1e-12)
    for k in (3, 7):
        np.testing.assert_allclose(Rt[k], slerp(R0, R1, t[k]), atol=1e-15)
    np.testing.assert_allclose(slerp(np.eye(3), rz(1.0), 0.5), rz(0.5), atol=1e-15)
    # agrees with scipy's Slerp
    from scipy.spatial.transform import Slerp

    ref = Slerp([0.0, 1.0], Rotation.from_matrix(np.stack([R0, R1])))(t).as_matrix()
    np.testing.assert_allclose(Rt, ref, atol=1e-12)
    assert slerp(R0, R1, np.zeros((2, 3))).shape == (2, 3, 3, 3)


def test_pose_error() -> None:
    T1 = pose_from_xyz_rpy([0.1, 0.2, 0.3], [0.0, 0.0, 0.0])
    T2 = pose_from_xyz_rpy([0.1, 0.2, 0.7], [0.0, 0.0, 0.25])
    dp, dr = pose_error(T1, T2)
    assert isinstance(dp, float) and isinstance(dr, float)
    assert abs(dp - 0.4) < 1e-15
    assert abs(dr - 0.25) < 1e-15
    dps, drs = pose_error(np.stack([T1, T2]), T2)
    np.testing.assert_allclose(dps, [0.4, 0.0], atol=1e-15)
    np.testing.assert_allclose(drs, [0.25, 0.0], atol=1e-15)
