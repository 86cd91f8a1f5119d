"""Joint-limit Ψ sets with asymmetric limits (q4 too) on reversed axes (-z and -y), vs sampling.

The URDFs are written here from the packaged iiwa14: a joint "reversed to -z" keeps its frames
and gets ``axis 0 0 -1``; a joint "reversed to -y" gets its child frame turned by Rx(pi/2)
(so that the axis, written ``0 -1 0`` in it, is the same line run backwards) and the child
link's geometry and the next joint's origin turned back, so the FK equals the packaged robot's
with that joint negated. Oracles, all independent of `planner.robot.limits`:

* Pinocchio FK of the written URDF equals Pinocchio FK of the packaged one with the reversed
  joints negated (the URDF is what it claims to be);
* `joint_limit_intervals` against the URDF's own limits of the IK's joint vectors on 20,000 Ψ
  (~3.1e-4 rad apart), the IK's q checked against Pinocchio FK: membership agrees except within
  one step of a reported boundary, and every boundary has the limits flip next to it.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from conftest import random_in_limits
from test_singular_paths import check_limit_set, pin_pose_errors

from planner.core.intervals import IntervalSet
from planner.errors import UnreachableError
from planner.robot.ik import GC
from planner.robot.model import Robot, load_robot, packaged_urdf

_MX = pin.rpy.rpyToMatrix(math.pi / 2, 0.0, 0.0)  # turns the child frame so that -y is -z before


def _origin(el: ET.Element) -> tuple[np.ndarray, np.ndarray]:
    o = el.find("origin")
    xyz = np.array(
        [float(v) for v in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split()]
    )
    rpy = [float(v) for v in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split()]
    return xyz, pin.rpy.rpyToMatrix(*rpy)


def _set_origin(el: ET.Element, xyz: np.ndarray, R: np.ndarray) -> None:
    o = el.find("origin")
    if o is None:
        o = ET.SubElement(el, "origin")
    o.set("xyz", " ".join(repr(float(v)) for v in xyz))
    o.set("rpy", " ".join(repr(float(v)) for v in pin.rpy.matrixToRpy(R)))


def write_urdf(
    tmp: Path, name: str, limits: dict[int, tuple[float, float]], flips: dict[int, str]
) -> Path:
    """The packaged iiwa14 with new limits {joint (1-based): (lower, upper)} and reversed axes
    {joint: "-z" | "-y"}; written to tmp/name.urdf."""
    tree = ET.parse(packaged_urdf())
    root = tree.getroot()
    joints = {j.get("name"): j for j in root.findall("joint")}
    links = {ln.get("name"): ln for ln in root.findall("link")}
    for j, (lo, hi) in limits.items():
        lim = joints[f"iiwa_joint_{j}"].find("limit")
        assert lim is not None
        lim.set("lower", repr(lo))
        lim.set("upper", repr(hi))
    for j, kind in flips.items():
        joint = joints[f"iiwa_joint_{j}"]
        axis = joint.find("axis")
        assert axis is not None and axis.get("xyz") == "0 0 1"
        if kind == "-z":
            axis.set("xyz", "0 0 -1")
            continue
        if kind != "-y":
            raise ValueError(kind)
        axis.set("xyz", "0 -1 0")
        p, R = _origin(joint)
        _set_origin(joint, p, R @ _MX)
        child = joint.find("child")
        assert child is not None
        link = links[child.get("link")]
        for part in list(link.findall("collision")) + list(link.findall("visual")):
            pp, RR = _origin(part)
            _set_origin(part, _MX.T @ pp, _MX.T @ RR)
        nxt = joints["iiwa_joint_ee" if j == 7 else f"iiwa_joint_{j + 1}"]
        pn, Rn = _origin(nxt)
        _set_origin(nxt, _MX.T @ pn, _MX.T @ Rn)
    path = tmp / f"{name}.urdf"
    tree.write(path)
    return path


#: asymmetric on every joint, q4 included; five of the seven axes reversed (-y and -z).
REVERSED_LIMITS = {
    1: (-2.5, 1.0),
    2: (-0.6, 1.9),
    3: (-0.8, 2.9),
    4: (-0.4, 1.9),  # reversed: canonical q4 in [-1.9, 0.4], so mostly the elbow -1 branch
    5: (-2.0, 2.6),
    6: (-1.2, 2.0),
    7: (-1.5, 3.0),
}
#: Reversed axes, and the canonical signs they come out as. A reversed joint 1 or 2 turns the
#: canonical base frame over instead (its sign stays +1, offsets of pi appear downstream), so the
#: three variants cover both: reversed canonical signs on every joint 2..7, and offsets.
REVERSED = {
    "rev_base": ({1: "-z", 2: "-y", 4: "-z", 5: "-y", 6: "-y"}, (1, 1, 1, 1, -1, 1, 1)),
    "rev_2467": ({2: "-z", 4: "-y", 6: "-z", 7: "-y"}, (1, -1, 1, -1, 1, -1, -1)),
    "rev_34567": ({3: "-z", 4: "-z", 5: "-y", 6: "-z", 7: "-z"}, (1, 1, -1, -1, -1, -1, -1)),
}
#: asymmetric q4 that excludes the stretched arm and the whole elbow -1 branch, axes as shipped.
Q4_LIMITS = {4: (0.3, 2.05), 2: (-0.5, 1.9)}


@pytest.fixture(scope="module", params=sorted(REVERSED))
def reversed_robot(
    request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
) -> Robot:
    flips, signs = REVERSED[request.param]
    path = write_urdf(tmp_path_factory.mktemp("urdf"), request.param, REVERSED_LIMITS, flips)
    robot = load_robot(path)
    # the premise of the variant: these joints run backwards in the canonical chain
    assert tuple(int(v) for v in robot.srs.sign) == signs, robot.srs.sign
    return robot


@pytest.fixture(scope="module")
def q4_robot(tmp_path_factory: pytest.TempPathFactory) -> Robot:
    return load_robot(write_urdf(tmp_path_factory.mktemp("urdf"), "q4", Q4_LIMITS, {}))


def test_written_urdf_is_the_packaged_robot_with_joints_negated(
    reversed_robot: Robot, iiwa: Robot
) -> None:
    flips = REVERSED[reversed_robot.urdf_path.stem][0]
    flip = np.array([-1.0 if j + 1 in flips else 1.0 for j in range(7)])
    for q in random_in_limits(iiwa, 50, seed=31):
        np.testing.assert_allclose(reversed_robot.fk(q), iiwa.fk(flip * q), atol=1e-12)
    # and the limits are the asymmetric ones, read unchanged
    lo = np.array([REVERSED_LIMITS[j][0] for j in range(1, 8)])
    hi = np.array([REVERSED_LIMITS[j][1] for j in range(1, 8)])
    np.testing.assert_array_equal(reversed_robot.lower, lo)
    np.testing.assert_array_equal(reversed_robot.upper, hi)
    assert reversed_robot.chain is None  # an exact SRS arm: no polishing hides anything


GRID = np.linspace(-np.pi, np.pi, 20_000)


def _check(robot: Robot, n: int, seed: int) -> tuple[int, int]:
    """Sampling check on n poses from joint vectors within limits; (non-empty, partial) sets."""
    n_nonempty = n_partial = 0
    for q in random_in_limits(robot, n, seed=seed):
        T = robot.fk(q)
        psi, gc0 = robot.arm_angle(q)
        back = robot.ik(T, psi, gc0)  # reversed axes and offsets mapped both ways
        assert np.max(np.abs(np.angle(np.exp(1j * (back - q))))) < 1e-9, (q, back)
        for gc in GC.all():
            check_limit_set(robot, T, gc, GRID)
            s = robot.joint_limit_intervals(T, gc)
            n_nonempty += not s.is_empty
            n_partial += not (s.is_empty or s.is_full)
        assert robot.joint_limit_intervals(T, gc0).contains(psi, tol=1e-9), q
    return n_nonempty, n_partial


def test_reversed_axes_asymmetric_limits_quick(reversed_robot: Robot) -> None:
    n_nonempty, n_partial = _check(reversed_robot, 3, seed=32)
    assert n_nonempty >= 3 and n_partial >= 3  # the sets checked are not trivially full / empty


@pytest.mark.slow
def test_reversed_axes_asymmetric_limits(reversed_robot: Robot) -> None:
    n_nonempty, n_partial = _check(reversed_robot, 30, seed=33)
    assert n_nonempty >= 30 and n_partial >= 30


def test_asymmetric_q4_quick(q4_robot: Robot) -> None:
    n_nonempty, n_partial = _check(q4_robot, 4, seed=34)
    assert n_nonempty >= 4 and n_partial >= 4


@pytest.mark.slow
def test_asymmetric_q4(q4_robot: Robot) -> None:
    _check(q4_robot, 40, seed=35)


def test_q4_set_reversed(reversed_robot: Robot) -> None:
    check_q4_all_or_nothing(reversed_robot)


def test_q4_set_asymmetric(q4_robot: Robot) -> None:
    check_q4_all_or_nothing(q4_robot)


def check_q4_all_or_nothing(robot: Robot) -> None:
    """Joint 4 does not move with Ψ: its set is full iff the IK's URDF q4 is within its limits.

    Poses over the whole q4 range, both elbow signs: the oracle is the IK's q4 (checked by FK)
    against the URDF limits, so an asymmetric or reversed q4 limit mapped the wrong way fails.
    """
    which = robot.urdf_path.stem
    rng = np.random.default_rng(36)
    seen = {True: 0, False: 0}
    for q4 in np.linspace(-2.0, 2.0, 41):
        q = rng.uniform(-0.5, 0.5, size=7)
        q[3] = q4
        q = np.clip(q, -2.0, 2.0)
        T = robot.fk(q)
        for gc in GC.all():
            qq = robot.ik(T, 0.3, gc)
            pe, re = pin_pose_errors(robot, qq[None], T)
            assert pe < 1e-9 and re < 1e-9
            ok = bool(robot.lower[3] - 1e-12 <= qq[3] <= robot.upper[3] + 1e-12)
            s4 = robot.joint_limit_intervals(T, gc, per_joint=True)[4]
            assert s4.is_full == ok and s4.is_empty == (not ok), (which, q4, gc, qq[3])
            seen[ok] += 1
    assert seen[True] > 20 and seen[False] > 20


def _reference_sets(robot: Robot, T: np.ndarray, gc: GC) -> dict[int, IntervalSet]:
    """The plain-Python limit sets (robot/limits.py), the reference of the compiled kernels."""
    from planner.robot import ik_scalar, limits

    terms = ik_scalar.terms_scalar(robot.canonical_pose_rows(T), robot.geometry, gc.elbow)
    out: dict[int, IntervalSet] = limits.joint_limit_intervals(
        robot._joint_limits, terms, gc, per_joint=True
    )
    return out


@pytest.mark.parametrize("which", ["q4", "reversed"])
def test_kernel_sets_equal_the_reference_with_asymmetric_limits(
    which: str, q4_robot: Robot, reversed_robot: Robot
) -> None:
    """The product's compiled limit sets equal robot/limits.py on these robots (asymmetric q4,
    reversed axes): the reference is checked where Drake's symmetric q4 cannot check it."""
    robot = q4_robot if which == "q4" else reversed_robot
    rng = np.random.default_rng(11)
    lo, hi = robot.lower, robot.upper
    checked = 0
    for q in rng.uniform(lo, hi, size=(25, 7)):
        T = robot.fk(q)
        for gc in GC.all():
            try:
                want = _reference_sets(robot, T, gc)
            except UnreachableError:
                continue
            got = robot.joint_limit_intervals(T, gc, per_joint=True)
            for j in range(1, 8):
                assert len(got[j]) == len(want[j]), (j, got[j], want[j])
                if len(want[j]):
                    np.testing.assert_allclose(
                        np.array(got[j].intervals), np.array(want[j].intervals), atol=1e-12
                    )
            checked += 1
    assert checked >= 100
