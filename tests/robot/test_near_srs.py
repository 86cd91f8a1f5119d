"""Near-SRS arms: accepted within the tolerance, solved on the ideal chain and polished on the URDF.

Oracle: Pinocchio's FK of the URDF itself (`robot.fk`), and for the refusals, axis distances
and angles computed here from Pinocchio's joint placements.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from conftest import example_robot_data_urdf, random_in_limits

from planner.errors import InputError, NotSRSError
from planner.robot.ik import GC
from planner.robot.model import Robot, load_robot, packaged_urdf
from planner.robot.srs import SRSDeviation


def rounded_rpy_urdf(tmp_path: Path, decimals: int = 4) -> Path:
    """The packaged iiwa14 with every rpy printed to `decimals` decimals, as CAD exporters do."""

    def fmt(m: re.Match[str]) -> str:
        return 'rpy="' + " ".join(f"{float(v):.{decimals}f}" for v in m.group(1).split()) + '"'

    path = tmp_path / f"iiwa14_rpy{decimals}.urdf"
    path.write_text(re.sub(r'rpy="([^"]*)"', fmt, packaged_urdf().read_text()))
    return path


@pytest.fixture(scope="module")
def near(tmp_path_factory: pytest.TempPathFactory) -> Robot:
    return load_robot(rounded_rpy_urdf(tmp_path_factory.mktemp("near")))


def test_rounded_iiwa_is_accepted_and_reports_its_deviation(near: Robot, iiwa: Robot) -> None:
    # pi/2 printed as 1.5708 is 3.67e-6 rad off; the origins are untouched.
    assert near.srs_deviation.rad == pytest.approx(1.5708 - np.pi / 2, rel=1e-3)
    assert near.srs_deviation.mm < 1e-9
    assert near.chain is not None
    assert iiwa.chain is None and iiwa.srs_deviation.rad < 1e-15 and iiwa.srs_deviation.mm == 0


def test_round_trip_on_the_urdf_own_fk(near: Robot) -> None:
    Q = random_in_limits(near, 60, seed=3)
    worst = 0.0
    for q in Q:
        T = near.fk(q)  # Pinocchio on the URDF: the oracle
        psi, gc = near.arm_angle(q)
        for psis in (psi, np.array([psi, psi + 0.4, psi - 1.1])):
            sols = np.atleast_2d(near.ik(T, psis, gc))
            for qs in sols:
                worst = max(worst, float(np.abs(near.fk(qs) - T).max()))
    assert worst <= 1e-10


def test_batched_ik_is_polished_and_keeps_nan(near: Robot) -> None:
    Q = random_in_limits(near, 20, seed=4)
    T = np.stack([near.fk(q) for q in Q])
    T_far = T.copy()
    T_far[3, :3, 3] = [5.0, 0.0, 0.0]  # out of reach
    psi = np.linspace(-2.0, 2.0, 5)
    sols = near.ik_batch(T_far, np.broadcast_to(psi, (20, 5)), GC(1, 1, 1), on_unreachable="nan")
    assert np.isnan(sols[3]).all()
    for k in (0, 7, 19):
        for qs in sols[k]:
            assert np.abs(near.fk(qs) - T[k]).max() <= 1e-10
    # fk_batch is the URDF's FK too
    np.testing.assert_allclose(near.fk_batch(Q), T, atol=1e-13)


def test_polished_joints_stay_within_the_documented_bound(near: Robot) -> None:
    """README: the polished joints differ from the ideal chain's by < 4x the deviation."""
    Q = random_in_limits(near, 200, seed=5)
    worst = 0.0
    for q in Q:
        T = near.fk(q)
        psi, gc = near.arm_angle(q)
        worst = max(worst, float(np.abs(near.ik(T, psi, gc) - _ideal_ik(near, T, psi, gc)).max()))
    assert 0 < worst < 4 * near.srs_deviation.rad


def _ideal_ik(robot: Robot, T: np.ndarray, psi: float, gc: GC) -> np.ndarray:
    from planner.robot import ik_scalar

    terms = ik_scalar.terms_scalar(robot.canonical_pose_rows(T), robot.geometry, gc.elbow)
    return robot.srs.from_canonical(ik_scalar.joints_scalar(terms, psi, gc.arm, gc.wrist))


def test_exact_arm_is_not_polished(iiwa: Robot) -> None:
    q = random_in_limits(iiwa, 1, seed=6)[0]
    T = iiwa.fk(q)
    psi, gc = iiwa.arm_angle(q)
    np.testing.assert_array_equal(iiwa.ik(T, psi, gc), _ideal_ik(iiwa, T, psi, gc))


def test_tolerance_can_be_tightened_and_is_validated(tmp_path: Path) -> None:
    path = rounded_rpy_urdf(tmp_path)
    with pytest.raises(NotSRSError) as err:
        load_robot(path, srs_tolerance=SRSDeviation(mm=0.1, rad=1e-6))
    msg = str(err.value)
    assert "not perpendicular" in msg and "\n" not in msg
    # each pair once, and no "90 instead of 90": the deviation is printed, not the angle
    pairs = re.findall(r"axes of (\w+) and (\w+) are not perpendicular", msg)
    assert len(pairs) == len(set(pairs)) == 6
    assert "0.00021 deg off" in msg
    with pytest.raises(InputError, match="srs_tolerance"):
        load_robot(path, srs_tolerance=(-1.0, 0.0))
    with pytest.raises(InputError, match="srs_tolerance"):
        load_robot(path, srs_tolerance="loose")  # type: ignore[arg-type]
    # two decimals (5e-3 rad) is beyond the default tolerance
    with pytest.raises(NotSRSError, match="not perpendicular"):
        load_robot(rounded_rpy_urdf(tmp_path, decimals=2))


def _true_reasons(path: Path, tol_mm: float = 0.1, tol_rad: float = 1e-4) -> set[tuple[str, str]]:
    """Consecutive joint pairs whose axes miss each other or are not perpendicular (oracle)."""
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    names, lines = [], []
    for j in range(1, model.njoints):
        jm = model.joints[j].shortname()
        if not jm.startswith("JointModelR") or jm.startswith("JointModelRUB") or len(names) == 7:
            continue
        M = data.oMi[j]
        local = {"JointModelRX": [1, 0, 0], "JointModelRY": [0, 1, 0], "JointModelRZ": [0, 0, 1]}
        axis = M.rotation @ np.array(local.get(jm, [0, 0, 1]), dtype=float)
        names.append(model.names[j])
        lines.append((M.translation.copy(), axis / np.linalg.norm(axis)))
    bad = set()
    for i in range(6):
        (p1, a1), (p2, a2) = lines[i], lines[i + 1]
        n = np.cross(a1, a2)
        dist = abs((p2 - p1) @ n) / np.linalg.norm(n)
        off = np.arcsin(min(abs(a1 @ a2), 1.0))
        if dist > tol_mm * 1e-3 or off > tol_rad:
            bad.add((names[i], names[i + 1]))
    return bad


@pytest.mark.parametrize(
    "rel", ["xarm_description/urdf/xarm7.urdf", "panda_description/urdf/panda.urdf"]
)
def test_vendor_arms_refused_with_only_true_reasons(rel: str) -> None:
    path = example_robot_data_urdf(rel)
    with pytest.raises(NotSRSError) as err:
        load_robot(path)
    msg = str(err.value)
    assert "\n" not in msg
    reported = re.findall(r"axes of (\w+) and (\w+) (?:miss|are not perpendicular)", msg)
    assert len(reported) == len(set(reported))  # each reason once
    assert set(reported) == _true_reasons(path)
    assert "instead of 90" not in msg and "perpendicular" not in msg  # their axes are exact
