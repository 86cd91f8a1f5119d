"""Analytic arm-angle IK through the Robot: Pinocchio round trips, arm angles, singular sets."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from conftest import random_in_limits
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.errors import InputError, UnreachableError
from planner.robot.ik import GC
from planner.robot.model import Robot, load_robot, packaged_urdf


def pose_errors(robot: Robot, q: np.ndarray, T: np.ndarray) -> tuple[float, float]:
    """Largest position [m] and rotation [rad] error of Pinocchio FK(q_k) against T."""
    pe, re = 0.0, 0.0
    for qk in np.atleast_2d(q):
        F = robot.fk(qk)
        pe = max(pe, float(np.linalg.norm(F[:3, 3] - T[:3, 3])))
        re = max(re, float(np.linalg.norm(pin.log3(T[:3, :3].T @ F[:3, :3]))))
    return pe, re


def write_tcp_urdf(tmp: Path) -> Path:
    """The packaged URDF mounted on a tilted pedestal, with a sideways, tilted TCP."""
    text = packaged_urdf().read_text()
    mount = (
        '<link name="world"/><joint name="mount" type="fixed"><parent link="world"/>'
        '<child link="iiwa_link_0"/><origin xyz="0.3 -0.2 0.75" rpy="0.2 -0.35 0.6"/></joint>'
    )
    tcp = (
        '<link name="tcp"/><joint name="tcp_joint" type="fixed"><parent link="iiwa_link_ee"/>'
        '<child link="tcp"/><origin xyz="0.06 -0.04 0.15" rpy="0.4 -0.3 1.1"/></joint>'
    )
    text = text.replace("</robot>", mount + tcp + "</robot>")
    path = tmp / "iiwa_tcp.urdf"
    path.write_text(text)
    return path


FIXTURES = {"iiwa": "iiwa", "drake": "drake", "tcp": "tcp_robot"}


@pytest.fixture(scope="module")
def tcp_robot(tmp_path_factory: pytest.TempPathFactory) -> Robot:
    return load_robot(write_tcp_urdf(tmp_path_factory.mktemp("urdf")), tip="tcp")


@pytest.mark.slow
@pytest.mark.parametrize("which", ["iiwa", "drake", "tcp"])
def test_round_trip_10000_poses_all_gc(which: str, request: pytest.FixtureRequest) -> None:
    robot: Robot = request.getfixturevalue(FIXTURES[which])
    rng = np.random.default_rng(10)
    n = 10_000
    qs = random_in_limits(robot, n, seed=11)
    Ts = np.array([robot.fk(q) for q in qs])
    psis = rng.uniform(-np.pi, np.pi, size=(n, 8))
    worst_p, worst_r = 0.0, 0.0
    data = robot.model.createData()
    fid = robot.model.getFrameId(robot.tip_frame)
    for g_idx, gc in enumerate(GC.all()):
        sol = robot.ik_batch(Ts, psis[:, g_idx], gc)
        assert sol.shape == (n, 7) and np.all(np.isfinite(sol))
        for k in range(n):
            pin.framesForwardKinematics(robot.model, data, sol[k])
            F = robot.base @ data.oMf[fid].homogeneous
            worst_p = max(worst_p, float(np.linalg.norm(F[:3, 3] - Ts[k, :3, 3])))
            worst_r = max(worst_r, float(np.linalg.norm(pin.log3(Ts[k, :3, :3].T @ F[:3, :3]))))
    assert worst_p < 1e-9
    assert worst_r < 1e-9


def test_mounted_base_argument(iiwa: Robot) -> None:
    base = np.eye(4)
    base[:3, :3] = pin.rpy.rpyToMatrix(0.3, -0.1, 2.0)
    base[:3, 3] = [1.0, -0.5, 0.8]
    robot = load_robot(base=base)
    for q in random_in_limits(robot, 50, seed=3):
        T = robot.fk(q)
        np.testing.assert_allclose(T, base @ iiwa.fk(q), atol=1e-12)
        for gc in GC.all():
            pe, re = pose_errors(robot, robot.ik(T, 0.7, gc), T)
            assert pe < 1e-9 and re < 1e-9


@pytest.mark.parametrize("which", ["iiwa", "drake", "tcp"])
def test_arm_angle_inverts_ik(which: str, request: pytest.FixtureRequest) -> None:
    robot: Robot = request.getfixturevalue(FIXTURES[which])
    qs = random_in_limits(robot, 2000, seed=4)
    qc = robot.srs.to_canonical(qs)
    # away from the singular sets: |sin q2|, |q4|, |sin q6| not small
    keep = (np.abs(np.sin(qc[:, 1])) > 0.05) & (np.abs(qc[:, 3]) > 0.05)
    keep &= np.abs(np.sin(qc[:, 5])) > 0.05
    qs = qs[keep]
    psi, gcs = robot.arm_angle(qs)
    for q, p, g in zip(qs, psi, gcs, strict=True):
        np.testing.assert_allclose(robot.ik(robot.fk(q), p, g), q, atol=1e-9)
    # the scalar form returns (float, GC), and its Ψ goes back through the scalar IK (the
    # plain-float code of ik_scalar, not the numpy code that produced the batch above)
    p0, g0 = robot.arm_angle(qs[0])
    assert isinstance(p0, float) and isinstance(g0, GC)
    np.testing.assert_allclose(robot.ik(robot.fk(qs[0]), p0, g0), qs[0], atol=1e-9)


def test_ik_vectorised_matches_scalar(iiwa: Robot) -> None:
    T = iiwa.fk(np.array([0.3, 0.8, -0.4, 1.2, 0.5, -0.9, 0.2]))
    psi = np.linspace(-np.pi, np.pi, 101)
    for gc in GC.all():
        batch = iiwa.ik(T, psi, gc)
        assert batch.shape == (101, 7)
        for k in (0, 37, 100):
            np.testing.assert_allclose(batch[k], iiwa.ik(T, psi[k], gc), atol=1e-14)
    sols = iiwa.ik_all(T, 0.4)
    assert len(sols) == 8 and len({g for g, _ in sols}) == 8


@settings(deadline=None, max_examples=150)
@given(
    q=st.lists(st.floats(-1.0, 1.0), min_size=7, max_size=7),
    psi=st.floats(-np.pi, np.pi),
    gc=st.sampled_from(GC.all()),
)
def test_round_trip_property(q: list[float], psi: float, gc: GC) -> None:
    robot = _IIWA
    qv = np.asarray(q) * robot.upper
    T = robot.fk(qv)
    sol = robot.ik(T, psi, gc)
    pe, re = pose_errors(robot, sol, T)
    assert pe < 1e-9 and re < 1e-9
    got_psi, got_gc = robot.arm_angle(sol)
    qc = robot.srs.to_canonical(sol)
    if abs(np.sin(qc[1])) > 1e-3 and abs(qc[3]) > 1e-3 and abs(np.sin(qc[5])) > 1e-3:
        assert abs(np.angle(np.exp(1j * (got_psi - psi)))) < 1e-8
        assert got_gc == gc


_IIWA = load_robot()


def _flange_pose_with_wrist_at(robot: Robot, w: np.ndarray, R: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = w + robot.geometry.d_wt * R[:, 2]
    return T


def test_wrist_on_base_axis(iiwa: Robot) -> None:
    R = pin.rpy.rpyToMatrix(0.4, 0.3, -0.2)
    T = _flange_pose_with_wrist_at(iiwa, np.array([0.0, 0.0, 0.95]), R)
    psi = np.linspace(-np.pi, np.pi, 73)
    for gc in GC.all():
        sol = iiwa.ik(T, psi, gc)
        assert np.all(np.isfinite(sol))
        pe, re = pose_errors(iiwa, sol, T)
        assert pe < 1e-9 and re < 1e-9


def test_stretched_elbow_and_reach(iiwa: Robot) -> None:
    q = np.array([0.2, 0.7, -0.3, 0.0, 0.4, 0.9, -0.5])
    T = iiwa.fk(q)
    for gc in GC.all():
        sol = iiwa.ik(T, np.linspace(-3, 3, 13), gc)
        assert np.all(np.isfinite(sol))
        np.testing.assert_allclose(sol[:, 3], 0.0, atol=1e-6)
        pe, re = pose_errors(iiwa, sol, T)
        assert pe < 1e-9 and re < 1e-9
    # 1 mm further out: unreachable, and the error says by how much
    T_out = T.copy()
    w = T[:3, 3] - 0.126 * T[:3, 2] - np.array([0, 0, 0.36])
    T_out[:3, 3] += 0.001 * w / np.linalg.norm(w)
    with pytest.raises(UnreachableError, match=r"1\.0 mm beyond") as err:
        iiwa.ik(T_out, 0.0, (1, 1, 1))
    assert err.value.distance_m == pytest.approx(0.001, abs=1e-9)
    # too close to the shoulder
    T_in = _flange_pose_with_wrist_at(iiwa, np.array([0.0, 0.01, 0.36]), np.eye(3))
    with pytest.raises(UnreachableError, match="inside"):
        iiwa.ik(T_in, 0.0, (1, 1, 1))
    # batch with on_unreachable="nan"
    out = iiwa.ik_batch(np.stack([T, T_out]), np.array([0.1, 0.1]), (1, 1, 1), on_unreachable="nan")
    assert np.all(np.isfinite(out[0])) and np.all(np.isnan(out[1]))


@pytest.mark.parametrize("joint", [1, 5])
def test_aligned_shoulder_or_wrist(iiwa: Robot, joint: int) -> None:
    q = np.array([0.5, 0.6, -0.7, 1.1, 0.4, 0.8, -0.3])
    q[joint] = 0.0
    T = iiwa.fk(q)
    psi, gc = iiwa.arm_angle(q)
    for g in GC.all():
        sol = iiwa.ik(T, psi, g)
        assert np.all(np.isfinite(sol))
        pe, re = pose_errors(iiwa, sol, T)
        assert pe < 1e-9 and re < 1e-9
    sol = iiwa.ik(T, psi, gc)
    assert sol[joint] == pytest.approx(0.0, abs=1e-7)
    pair = (0, 2) if joint == 1 else (4, 6)
    # the even split of q1 + q3 (q5 + q7)
    assert sol[pair[0]] == pytest.approx(sol[pair[1]], abs=1e-6)
    assert sol[pair[0]] + sol[pair[1]] == pytest.approx(q[pair[0]] + q[pair[1]], abs=1e-6)


def test_paper_eq43_matrix_accepted_and_bad_rotation_rejected(iiwa: Robot) -> None:
    T43 = np.array(
        [
            [0.5336, -0.7707, 0.3481, -0.5840],
            [-0.8381, -0.5372, 0.0953, 0.0320],
            [0.1136, -0.3426, -0.9326, 0.2280],
            [0, 0, 0, 1],
        ]
    )
    sol = iiwa.ik(T43, 0.0, (1, 1, 1))
    assert np.all(np.isfinite(sol))
    bad = T43.copy()
    bad[0, 0] += 0.01
    with pytest.raises(InputError, match="not a rotation"):
        iiwa.ik(bad, 0.0, (1, 1, 1))
    mirror = np.diag([1.0, 1.0, -1.0, 1.0])
    with pytest.raises(InputError, match="det"):
        iiwa.ik(mirror, 0.0, (1, 1, 1))
    with pytest.raises(InputError, match="gc"):
        iiwa.ik(T43, 0.0, (1, 0, 1))
    with pytest.raises(InputError, match="psi"):
        iiwa.ik(T43, np.nan, (1, 1, 1))


def test_link_placements_match_pinocchio(drake: Robot, tcp_robot: Robot) -> None:
    for robot in (drake, tcp_robot):
        data = robot.model.createData()
        for q in random_in_limits(robot, 20, seed=5):
            pin.forwardKinematics(robot.model, data, q)
            L = robot.link_placements(q)
            for j in range(8):
                np.testing.assert_allclose(L[j], robot.base @ data.oMi[j].homogeneous, atol=1e-12)
            np.testing.assert_allclose(robot.fk_batch(q), robot.fk(q), atol=1e-12)
