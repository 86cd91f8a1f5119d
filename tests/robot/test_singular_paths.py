"""Singular poses through every IK path: q2 = 0, q6 = 0, both, wrist on the base axis, q4 = 0.

Each singular pose, and poses 1e-9 and 1e-6 rad (m) away from it, is solved by every IK entry
point in `IK_PATHS` (the scalar fast path, the array path, the batched path the maps use, one Ψ
per pose and a grid of poses x Ψ, `ik_all`, and the plain-float functions of
`planner.robot.ik_scalar`), on the packaged iiwa14 and on Drake's URDF (reversed joint 4, frames
not D-H). Oracle: Pinocchio's FK of the URDF (`pin.framesForwardKinematics`, not the canonical
chain the IK solves) of every returned q equals the pose to 1e-9 m / 1e-9 rad; q is finite and
wrapped; ``ik(T, *arm_angle(q))`` returns q; and `joint_limit_intervals` agrees with the limits
of the IK's q on a dense Ψ grid (membership, and a limit crossing next to every boundary).

To add a path (e.g. ``robot.self_motion(T).ik`` after the merge), add one entry to `IK_PATHS`:
a function (robot, T, psis, gc) -> (N, 7) URDF joint angles.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin
import pytest

from planner.core.intervals import IntervalSet
from planner.robot import ik_scalar
from planner.robot.ik import GC
from planner.robot.model import Robot

IKPath = Callable[[Robot, np.ndarray, np.ndarray, GC], np.ndarray]

POSE_TOL = 1e-9  # [m] and [rad]


def _scalar(robot: Robot, T: np.ndarray, psis: np.ndarray, gc: GC) -> np.ndarray:
    return np.array([robot.ik(T, float(p), gc) for p in psis])


def _array(robot: Robot, T: np.ndarray, psis: np.ndarray, gc: GC) -> np.ndarray:
    return robot.ik(T, psis, gc)


def _zero_dim(robot: Robot, T: np.ndarray, psis: np.ndarray, gc: GC) -> np.ndarray:
    # a 0-d numpy Ψ takes neither the float fast path nor the array path
    return np.array([robot.ik(T, np.float64(p).reshape(()), gc) for p in psis])


def _batch_per_pose(robot: Robot, T: np.ndarray, psis: np.ndarray, gc: GC) -> np.ndarray:
    # as the feasibility map and the search call it: one Ψ per pose, poses (N, 4, 4)
    return robot.ik_batch(np.broadcast_to(T, (psis.size, 4, 4)), psis, gc, on_unreachable="nan")


def _batch_grid(robot: Robot, T: np.ndarray, psis: np.ndarray, gc: GC) -> np.ndarray:
    # poses (2, 4, 4) x Ψ (2, N): the second pose is a harmless other one, sliced away
    other = robot.fk(np.array([0.3, 0.9, -0.4, 1.1, 0.5, -0.8, 0.2]))
    Ts = np.stack([T, other])
    out = robot.ik_batch(Ts, np.stack([psis, psis]), gc)
    assert out.shape == (2, psis.size, 7)
    return out[0]


def _ik_all(robot: Robot, T: np.ndarray, psis: np.ndarray, gc: GC) -> np.ndarray:
    rows = []
    for p in psis:
        sols = dict(robot.ik_all(T, float(p)))
        assert len(sols) == 8
        rows.append(sols[gc])
    return np.array(rows)


def _plain_floats(robot: Robot, T: np.ndarray, psis: np.ndarray, gc: GC) -> np.ndarray:
    rows = robot.canonical_pose_rows(T)
    terms = ik_scalar.terms_scalar(rows, robot.geometry, gc.elbow)
    qc = [ik_scalar.joints_scalar(terms, float(p), gc.arm, gc.wrist) for p in psis]
    return robot.srs.from_canonical(np.array(qc))


IK_PATHS: dict[str, IKPath] = {
    "ik_scalar": _scalar,
    "ik_array": _array,
    "ik_0d": _zero_dim,
    "ik_batch_per_pose": _batch_per_pose,
    "ik_batch_grid": _batch_grid,
    "ik_all": _ik_all,
    "ik_scalar_module": _plain_floats,
    "self_motion": lambda robot, T, psis, gc: robot.self_motion(T).ik(psis, gc),
}

# Canonical joint vectors (the paper's chain, before the URDF's signs and offsets).
_BASE = np.array([0.5, 0.6, -0.7, 1.1, 0.4, 0.8, -0.3])


def _canonical(kind: str, eps: float) -> np.ndarray:
    q = _BASE.copy()
    if kind in ("q2", "both"):
        q[1] = eps
    if kind in ("q6", "both"):
        q[5] = -eps
    if kind == "q4":
        q[3] = eps
    if kind == "q4_q2":  # stretched and shoulder-aligned at once
        q[1], q[3] = eps, eps
    return q


def _wrist_on_axis_pose(robot: Robot, eps: float) -> np.ndarray:
    """World tip pose whose canonical wrist centre lies eps [m] off the base z axis."""
    g = robot.geometry
    R = pin.rpy.rpyToMatrix(0.4, 0.3, -0.2)
    Tf = np.eye(4)
    Tf[:3, :3] = R
    Tf[:3, 3] = np.array([eps, 0.0, g.d_bs + 0.6]) + g.d_wt * R[:, 2]
    return robot.base @ robot.srs.T_root_base @ Tf @ robot.srs.T_flange_tip


KINDS = ["q2", "q6", "both", "q4", "q4_q2", "wrist_axis"]
EPS = [0.0, 1e-9, 1e-6]


def singular_pose(robot: Robot, kind: str, eps: float) -> np.ndarray:
    """World tip pose of the singular kind, eps [rad or m] away from the singular set."""
    if kind == "wrist_axis":
        return _wrist_on_axis_pose(robot, eps)
    return robot.fk(robot.srs.from_canonical(_canonical(kind, eps)))


def pin_pose_errors(robot: Robot, qs: np.ndarray, T: np.ndarray) -> tuple[float, float]:
    """Largest position [m] and rotation [rad] error of Pinocchio's URDF FK against T."""
    data = robot.model.createData()
    fid = robot.model.getFrameId(robot.tip_frame)
    pe = re = 0.0
    for q in qs:
        pin.framesForwardKinematics(robot.model, data, q)
        F = robot.base @ data.oMf[fid].homogeneous
        pe = max(pe, float(np.linalg.norm(F[:3, 3] - T[:3, 3])))
        re = max(re, float(np.linalg.norm(pin.log3(T[:3, :3].T @ F[:3, :3]))))
    return pe, re


def _angle_diff(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs(np.angle(np.exp(1j * (np.asarray(a) - np.asarray(b)))))


def assert_same_joints(
    robot: Robot, got: np.ndarray, ref: np.ndarray, tol: float, info: object
) -> None:
    """got == ref (..., 7) modulo 2 pi to tol [rad], in the canonical chain.

    Near q2 = 0 (q6 = 0) q1 and q3 (q5 and q7) are individually ill-conditioned, error
    ~ 1e-16 / |sin q2|, while their sum (difference, for cos q2 < 0) stays exact: there the
    sum is compared to tol and the parts to max(tol, 1e-15 / |sin q2|).
    """
    g = robot.srs.to_canonical(np.atleast_2d(got))
    r = robot.srs.to_canonical(np.atleast_2d(ref))
    bound = np.full(r.shape, tol)
    for (a, b), j in (((0, 2), 1), ((4, 6), 5)):
        loose = np.maximum(tol, 1e-15 / np.maximum(np.abs(np.sin(r[:, j])), 1e-300))
        bound[:, a] = bound[:, b] = loose
        sums = _angle_diff(g[:, a] + g[:, b], r[:, a] + r[:, b])
        diffs = _angle_diff(g[:, a] - g[:, b], r[:, a] - r[:, b])
        assert np.all(np.minimum(sums, diffs) < tol), (info, a, b)
    assert np.all(_angle_diff(g, r) <= bound), (info, np.max(_angle_diff(g, r)))


PSIS = np.linspace(-np.pi, np.pi, 25)


@pytest.mark.parametrize("robot_name", ["iiwa", "drake"])
@pytest.mark.parametrize("eps", EPS)
@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("path", sorted(IK_PATHS))
def test_singular_pose_every_path(
    path: str, kind: str, eps: float, robot_name: str, request: pytest.FixtureRequest
) -> None:
    robot: Robot = request.getfixturevalue(robot_name)
    T = singular_pose(robot, kind, eps)
    for gc in GC.all():
        q = IK_PATHS[path](robot, T, PSIS, gc)
        assert q.shape == (PSIS.size, 7), (path, q.shape)
        assert np.all(np.isfinite(q)), (path, kind, eps, gc)
        assert np.all((q >= -np.pi) & (q <= np.pi)), (path, kind, eps, gc)
        pe, re = pin_pose_errors(robot, q, T)
        assert pe < POSE_TOL and re < POSE_TOL, (path, kind, eps, gc, pe, re)


@pytest.mark.parametrize("robot_name", ["iiwa", "drake"])
@pytest.mark.parametrize("eps", EPS)
@pytest.mark.parametrize("kind", KINDS)
def test_paths_agree_at_singular_poses(
    kind: str, eps: float, robot_name: str, request: pytest.FixtureRequest
) -> None:
    """Every path returns the same q (different code: the scalar and the numpy equations)."""
    robot: Robot = request.getfixturevalue(robot_name)
    T = singular_pose(robot, kind, eps)
    for gc in GC.all():
        ref = IK_PATHS["ik_array"](robot, T, PSIS, gc)
        for name, fn in IK_PATHS.items():
            assert_same_joints(robot, fn(robot, T, PSIS, gc), ref, 1e-9, (name, kind, eps, gc))


def roundtrip_tol(kind: str, eps: float) -> float:
    """Tolerance [rad] of the arm-angle round trip, from the conditioning of Ψ itself.

    With the wrist centre eps [m] off the base axis the reference plane of eq. 6 is the
    direction of a vector of length eps, known to ~1e-16 m: Ψ is determined to ~1e-16 / eps
    (measured 3e-7 rad at 1e-9 m, 3.5e-10 at 1e-6 m). With the elbow eps from stretched *and*
    the shoulder aligned, the same holds (measured 1.5e-8 rad at 1e-9, 9e-11 at 1e-6).
    Elsewhere Ψ comes back to ~1e-15.
    """
    if kind in ("wrist_axis", "q4_q2") and eps > 0.0:
        return max(1e-8, 1e-15 / eps)
    return 1e-8


@pytest.mark.parametrize("robot_name", ["iiwa", "drake"])
@pytest.mark.parametrize("eps", EPS)
@pytest.mark.parametrize("kind", KINDS)
def test_arm_angle_round_trip_at_singular_poses(
    kind: str, eps: float, robot_name: str, request: pytest.FixtureRequest
) -> None:
    """ik(T, *arm_angle(q)) == q for every IK solution q, and Ψ itself comes back off the sets
    where the configuration sign is undefined (sin q2, q4 or sin q6 zero)."""
    robot: Robot = request.getfixturevalue(robot_name)
    T = singular_pose(robot, kind, eps)
    tol = roundtrip_tol(kind, eps)
    for gc in GC.all():
        qs = robot.ik(T, PSIS, gc)
        psi_back, gc_back = robot.arm_angle(qs)
        for k, q in enumerate(qs):
            g = GC(*(int(v) for v in gc_back[k]))
            again = robot.ik(T, float(psi_back[k]), g)
            assert_same_joints(robot, again, q, tol, (kind, eps, gc, PSIS[k]))
        qc = robot.srs.to_canonical(qs)
        signs_defined = (
            (np.abs(np.sin(qc[:, 1])) > 1e-12)
            & (np.abs(qc[:, 3]) > 1e-12)
            & (np.abs(np.sin(qc[:, 5])) > 1e-12)
        )
        if signs_defined.any():
            assert np.all(gc_back[signs_defined] == np.array(gc)), (kind, eps, gc)
            assert np.max(_angle_diff(psi_back, PSIS)[signs_defined]) < tol, (kind, eps, gc)


# Found by this file: with q2 = q4 = 0 (the arm straight up, the "candle": wrist centre on the
# base axis *and* elbow stretched) q2 stays 0 along the whole self-motion. The IK then splits
# q1 + q3 evenly, but the limit set of joint 3 is that of q3 = q1 + q3 (q1 = atan2(0, 0) = 0):
# Ψ with |q1 + q3| / 2 <= 2.967 but |q1 + q3| > 2.967 are wrongly excluded (conservative, never
# unsafe). planner/robot/limits.py is not this helper's to change; strict, so a fix shows.
CANDLE_XFAIL = pytest.mark.xfail(
    strict=True, reason="limit set of q1/q3 ignores the IK's even split when q2 = 0 for all Ψ"
)
#: The same on Drake's URDF (joint 4 reversed), where whether the pose shows it depends on the
#: last bits of the IK (it has not since the IK wraps angles with core.angles.wrap_angle).
CANDLE_MAYBE = pytest.mark.xfail(strict=False, reason=CANDLE_XFAIL.kwargs["reason"])

GRID = np.linspace(-np.pi, np.pi, 4001)  # ~1.6e-3 rad apart


def check_limit_set(robot: Robot, T: np.ndarray, gc: GC, grid: np.ndarray = GRID) -> None:
    """`joint_limit_intervals` against the URDF limits of the IK's q on a dense Ψ grid.

    The q are first checked against Pinocchio's FK, so the oracle is the URDF's limits of
    verified IK solutions. Membership must agree on the grid except within one step of a
    reported boundary; every boundary (not a cut at ±pi) has a grid step across which the
    limits flip within 1e-6 rad of it.
    """
    s = robot.joint_limit_intervals(T, gc)
    q = robot.ik(T, grid, gc)
    pe, re = pin_pose_errors(robot, q[::50], T)
    assert pe < POSE_TOL and re < POSE_TOL
    ok = robot.within_limits(q, tol=1e-9)
    inside = s.contains(grid)
    step = grid[1] - grid[0]
    ends = np.array([e for piece in s.intervals for e in piece]) if s else np.empty(0)
    near = (
        np.min(np.abs(grid[:, None] - ends[None, :]), axis=1) <= step
        if ends.size
        else np.zeros(grid.shape, bool)
    )
    assert np.all(ok[inside & ~near]), (gc, s.intervals, grid[inside & ~ok & ~near][:5])
    assert np.all(inside[ok & ~near]), (gc, s.intervals, grid[ok & ~inside & ~near][:5])
    per = robot.joint_limit_intervals(T, gc, per_joint=True)
    for j in range(1, 8):
        okj = (q[:, j - 1] >= robot.lower[j - 1] - 1e-9) & (
            q[:, j - 1] <= robot.upper[j - 1] + 1e-9
        )
        inj = per[j].contains(grid)
        endsj = np.array([e for piece in per[j].intervals for e in piece])
        nearj = (
            np.min(np.abs(grid[:, None] - endsj[None, :]), axis=1) <= step
            if endsj.size
            else np.zeros(grid.shape, bool)
        )
        assert np.array_equal(okj[~nearj], inj[~nearj]), (gc, j, per[j].intervals)
    check_boundaries(robot, T, gc, s)


def check_boundaries(robot: Robot, T: np.ndarray, gc: GC, s: IntervalSet) -> None:
    """Every boundary of s: within limits just inside, outside limits just outside.

    The probes sit d = min(1e-6, a quarter of the arc, a quarter of the gap) away from the
    boundary, so a narrow gap (e.g. 5e-10 rad wide 1e-9 rad from q2 = 0, where q3 sweeps
    through pi within a tiny Ψ range) is probed inside the gap, not across it.
    """
    arcs = s.arcs()
    if s.is_empty or s.is_full:
        return
    gaps = s.complement().arcs()
    for lo, hi in arcs:
        width = (hi - lo) % (2 * np.pi)
        if width < 1e-12:
            continue  # a touching point: membership covers it
        for b, into in ((lo, 1.0), (hi, -1.0)):
            gap = min(
                (g_hi - g_lo) % (2 * np.pi)
                for g_lo, g_hi in gaps
                if min(_angle_diff(b, g_lo), _angle_diff(b, g_hi)) < 1e-12
            )
            d = min(1e-6, width / 4, gap / 4)
            qi = robot.ik(T, np.array([b + into * d, b - into * d]), gc)
            inn, out = robot.within_limits(qi, tol=1e-9)
            assert inn and not out, (gc, b, d, s.intervals)


@pytest.mark.parametrize("robot_name", ["iiwa", "drake"])
@pytest.mark.parametrize("eps", EPS)
@pytest.mark.parametrize("kind", KINDS)
def test_joint_limit_intervals_at_singular_poses(
    kind: str, eps: float, robot_name: str, request: pytest.FixtureRequest
) -> None:
    if kind == "q4_q2" and eps == 0.0:
        request.applymarker(CANDLE_XFAIL if robot_name == "iiwa" else CANDLE_MAYBE)
    robot: Robot = request.getfixturevalue(robot_name)
    T = singular_pose(robot, kind, eps)
    n_nonempty = 0
    for gc in GC.all():
        check_limit_set(robot, T, gc)
        n_nonempty += not robot.joint_limit_intervals(T, gc).is_empty
    # the poses are chosen inside the limits: at least the generating configuration's set is
    # non-empty (otherwise the membership checks above would be vacuous)
    assert n_nonempty >= 1


@pytest.mark.parametrize("robot_name", ["iiwa", "drake"])
@pytest.mark.parametrize("kind", ["q2", "q6", "both", "q4", "q4_q2"])
def test_generating_configuration_is_in_its_set(
    kind: str, robot_name: str, request: pytest.FixtureRequest
) -> None:
    """The joint vector a singular pose was made from is within limits, so its Ψ is in the set."""
    robot: Robot = request.getfixturevalue(robot_name)
    q = robot.srs.from_canonical(_canonical(kind, 0.0))
    assert robot.within_limits(q)
    T = robot.fk(q)
    psi, gc = robot.arm_angle(q)
    assert robot.joint_limit_intervals(T, gc).contains(psi, tol=1e-9)
    # and the IK at that Ψ reproduces the pose (the split of q1 + q3 may differ from q's)
    pe, re = pin_pose_errors(robot, robot.ik(T, np.array([psi]), gc), T)
    assert pe < POSE_TOL and re < POSE_TOL


@pytest.mark.parametrize("robot_name", ["iiwa", "drake"])
@pytest.mark.parametrize("kind", ["q2", "q6", "both", "q4_q2"])
@pytest.mark.parametrize("path", sorted(IK_PATHS))
def test_even_split_every_path(
    path: str, kind: str, robot_name: str, request: pytest.FixtureRequest
) -> None:
    """At an exactly aligned shoulder (wrist) every path splits q1 + q3 (q5 + q7) evenly.

    The module docstring of `planner.robot.ik` promises the split; at the generating Ψ of a pose
    made with q2 = 0 (q6 = 0) the IK's own sin q2 is ~1e-17, inside `ALIGN_TOL`, so every path
    must give q1 = q3 (q5 = q7) in the canonical chain, and the sum of the generating vector.
    """
    robot: Robot = request.getfixturevalue(robot_name)
    qc0 = _canonical(kind, 0.0)
    q0 = robot.srs.from_canonical(qc0)
    T = robot.fk(q0)
    psi, gc = robot.arm_angle(q0)
    qc = robot.srs.to_canonical(IK_PATHS[path](robot, T, np.array([psi]), gc))[0]
    pairs = [(0, 2)] if kind in ("q2", "q4_q2") else [(4, 6)] if kind == "q6" else [(0, 2), (4, 6)]
    for a, b in pairs:
        assert _angle_diff(qc[a], qc[b]) < 1e-9, (path, kind, qc)
        assert _angle_diff(qc[a] + qc[b], qc0[a] + qc0[b]) < 1e-9, (path, kind, qc)
