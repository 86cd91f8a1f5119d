"""SRS detection and mapping: how a URDF's joint axes map onto the paper's canonical SRS chain."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from planner.core.angles import wrap_angle
from planner.core.poses import invert_pose, make_pose
from planner.core.types import FloatArray
from planner.errors import InputError, NotSRSError
from planner.robot import ik as _ik
from planner.robot.ik import ChainGeometry


class SRSDeviation(NamedTuple):
    """How far a chain is from an exact SRS chain: worst axis miss [mm] and angle [rad].

    `mm`: the largest distance between axes that should meet (or between the meeting points of
    a spherical joint's axes); `rad`: the largest deviation from 90 deg between consecutive axes.
    Also used as a tolerance (`load_robot(srs_tolerance=...)`).
    """

    mm: float
    rad: float

    @classmethod
    def coerce(cls, value: SRSDeviation | tuple[float, float]) -> SRSDeviation:
        """Validate an (mm, rad) pair of finite non-negative numbers."""
        try:
            mm, rad = (float(v) for v in value)
        except (TypeError, ValueError):
            raise InputError(
                f"srs_tolerance: expected (mm, rad), two numbers, got {value!r}"
            ) from None
        if not (math.isfinite(mm) and math.isfinite(rad) and mm >= 0 and rad >= 0):
            raise InputError(
                f"srs_tolerance: expected finite non-negative (mm, rad), got ({mm}, {rad})"
            )
        return cls(mm, rad)


#: The deviation of an exact SRS chain.
EXACT = SRSDeviation(0.0, 0.0)
#: Default tolerance: axes within 0.1 mm and 1e-4 rad of an SRS chain are accepted (CAD
#: exporters print rpy to 4 decimals: ~5e-5 rad).
SRS_TOLERANCE = SRSDeviation(mm=0.1, rad=1e-4)
_EY = np.array([0.0, 1.0, 0.0])
_EZ = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class SRSMap:
    """How a URDF chain maps onto the canonical SRS chain of the paper (immutable).

    q_canonical = sign * q_urdf + offset (per joint); the URDF root holds the canonical base
    frame at `T_root_base`; the URDF tip frame is `T_flange_tip` in the canonical flange frame.

    Attributes:
        geometry: link lengths d_bs, d_se, d_ew, d_wt [m].
        sign: (7,) ±1.
        offset: (7,) [rad].
        T_root_base: (4, 4) canonical base frame 0 in the URDF root frame.
        T_flange_tip: (4, 4) tip frame in the canonical flange frame.
        link_in_frame: (8, 4, 4) URDF joint (link) frame j in canonical frame F_j, j = 0..7
            (j = 0: the root in canonical base frame 0).
        deviation: how far the URDF chain is from this ideal SRS chain ((0, 0) if exact).

    The arrays are read-only copies of those given.
    """

    geometry: ChainGeometry
    sign: FloatArray
    offset: FloatArray
    T_root_base: FloatArray
    T_flange_tip: FloatArray
    link_in_frame: FloatArray
    deviation: SRSDeviation = EXACT

    def __post_init__(self) -> None:
        # Read-only copies: the map is shared by every user of the robot (and its threads).
        for name in ("sign", "offset", "T_root_base", "T_flange_tip", "link_in_frame"):
            a = np.array(getattr(self, name), dtype=float)
            a.setflags(write=False)
            object.__setattr__(self, name, a)

    def __reduce__(self) -> tuple[Any, ...]:
        # Through the constructor, so that a pickled copy's arrays are read-only too.
        return (
            type(self),
            (
                self.geometry,
                self.sign,
                self.offset,
                self.T_root_base,
                self.T_flange_tip,
                self.link_in_frame,
                self.deviation,
            ),
        )

    def to_canonical(self, q: ArrayLike) -> FloatArray:
        """URDF joint angles (..., 7) -> canonical joint angles."""
        return self.sign * np.asarray(q, dtype=float) + self.offset

    def from_canonical(self, qc: ArrayLike) -> FloatArray:
        """Canonical joint angles (..., 7) -> URDF joint angles, wrapped to [-pi, pi)."""
        return wrap_angle(self.sign * (np.asarray(qc, dtype=float) - self.offset))


def _line_meet(p1: FloatArray, a1: FloatArray, p2: FloatArray, a2: FloatArray) -> tuple[float, Any]:
    """Distance between two lines and the midpoint of their closest points (None if parallel)."""
    n = np.cross(a1, a2)
    nn = float(np.linalg.norm(n))
    d = p2 - p1
    if nn < 1e-9:
        return float(np.linalg.norm(d - (d @ a1) * a1)), None
    dist = abs(float(d @ n)) / nn
    # Solve p1 + t a1 ~ p2 + u a2 in the least-squares sense.
    A = np.stack([a1, -a2], axis=1)
    t, u = np.linalg.lstsq(A, d, rcond=None)[0]
    return dist, 0.5 * (p1 + t * a1 + p2 + u * a2)


def _offset_about(v: FloatArray, axis: str) -> float:
    """Smallest rotation o about `axis` (z or y) turning the next canonical axis onto ±v.

    For axis z the next axis is e_y (Rz(o) e_y = (-sin o, cos o, 0)); for axis y it is e_z
    (Ry(o) e_z = (sin o, 0, cos o)). Returns o in (-pi/2, pi/2]; the next joint's sign is then
    read from its own axis.
    """
    o = np.arctan2(-v[0], v[1]) if axis == "z" else np.arctan2(v[0], v[2])
    if o > np.pi / 2 + 1e-12 or o <= -np.pi / 2 + 1e-12:
        o = wrap_angle(o + np.pi)
    return float(o)


def _axes_meet(
    axes: FloatArray, points: FloatArray, names: list[str], tol: SRSDeviation
) -> tuple[dict[tuple[int, int], Any], float, float]:
    """Where consecutive axes of the shoulder, elbow and wrist meet, and the worst miss [m]
    and angle from perpendicular [rad] (`derive_srs_map`'s arguments).

    Raises:
        NotSRSError: as `derive_srs_map`.
    """
    tol_m, tol_rad = tol.mm * 1e-3, tol.rad
    problems: list[tuple[str, list[str], float]] = []
    worst_m, worst_rad = 0.0, 0.0
    meets: dict[tuple[int, int], Any] = {}
    for group, (a, b, c) in (("shoulder", (0, 1, 2)), ("elbow", (2, 3, 4)), ("wrist", (4, 5, 6))):
        pair_failed = False
        for i, j in ((a, b), (b, c)):
            pair = f"axes of {names[i]} and {names[j]}"
            dist, pt = _line_meet(points[i], axes[i], points[j], axes[j])
            meets[i, j] = pt
            if pt is None:  # parallel lines never meet in one point, whatever their distance
                problems.append((f"{pair} are parallel ({group})", [names[i], names[j]], 1e3))
                pair_failed = True
                continue
            off = float(np.arcsin(min(abs(float(axes[i] @ axes[j])), 1.0)))  # from 90 deg
            worst_rad = max(worst_rad, off)
            worst_m = max(worst_m, dist)
            if off > tol_rad:
                problems.append(
                    (
                        f"{pair} are not perpendicular: {_fmt_deg(off)} deg off "
                        f"(tolerance {_fmt_deg(tol_rad)} deg; {group})",
                        [names[i], names[j]],
                        off * 1e3,
                    )
                )
            if dist > tol_m:
                problems.append(
                    (
                        f"{pair} miss each other by {_fmt_mm(dist)} mm "
                        f"(tolerance {_fmt_mm(tol_m)} mm; {group})",
                        [names[i], names[j]],
                        dist * 1e3,
                    )
                )
                pair_failed = True
        p1, p2 = meets[a, b], meets[b, c]
        if pair_failed or p1 is None or p2 is None:
            continue  # the pairs' own reasons say it; one point would repeat them
        apart = float(np.linalg.norm(p1 - p2))
        worst_m = max(worst_m, apart)
        if apart > tol_m:
            problems.append(
                (
                    f"axes of {names[a]}, {names[b]}, {names[c]} do not meet in one point "
                    f"({_fmt_mm(apart)} mm apart, tolerance {_fmt_mm(tol_m)} mm; {group})",
                    [names[a], names[b], names[c]],
                    apart * 1e3,
                )
            )
    if problems:
        joints = sorted({j for _, js, _ in problems for j in js}, key=names.index)
        raise NotSRSError(
            "not an SRS arm (spherical shoulder, revolute elbow, spherical wrist): "
            + "; ".join(p[0] for p in problems),
            joints=joints,
            miss_mm=max(p[2] for p in problems),
        )
    return meets, worst_m, worst_rad


def derive_srs_map(
    axes: FloatArray,
    points: FloatArray,
    joint_frames: FloatArray,
    tip: FloatArray,
    names: list[str],
    tolerance: SRSDeviation | tuple[float, float] = SRS_TOLERANCE,
) -> SRSMap:
    """Derive the canonical-chain map from the joint axes at the URDF's zero configuration.

    Args:
        axes: (7, 3) unit joint axes in the URDF root frame at q = 0.
        points: (7, 3) a point on each axis [m] (the joint frame origin).
        joint_frames: (7, 4, 4) joint (= child link) frames in the root frame at q = 0.
        tip: (4, 4) tip frame in the root frame at q = 0.
        names: the seven joint names, for error messages.
        tolerance: (mm, rad) within which axes count as meeting and as perpendicular. A chain
            within it is mapped onto the ideal SRS chain nearest to it (`SRSMap.deviation`
            says how far it is).

    Raises:
        NotSRSError: axes 1-3 or 5-7 do not meet in a point, axes 3-4-5 do not meet at the elbow,
            or consecutive axes are not perpendicular, beyond `tolerance`; names the joints and
            each miss once.
    """
    tol = SRSDeviation.coerce(tolerance)
    meets, worst_m, worst_rad = _axes_meet(axes, points, names, tol)
    s12, s23, e34, e45, w56, w67 = (
        meets[k] for k in ((0, 1), (1, 2), (2, 3), (3, 4), (4, 5), (5, 6))
    )
    S, E, W = 0.5 * (s12 + s23), 0.5 * (e34 + e45), 0.5 * (w56 + w67)
    d_se, d_ew = float(np.linalg.norm(E - S)), float(np.linalg.norm(W - E))
    if d_se < 1e-6 or d_ew < 1e-6:
        raise NotSRSError(
            "not an SRS arm: the elbow coincides with the "
            + ("shoulder" if d_se < 1e-6 else "wrist"),
            joints=[names[3]],
            miss_mm=0.0,
        )
    # Canonical base frame: z along joint 1, origin = root origin projected on axis 1, x along the
    # root x axis projected onto the plane normal to z (root y if x is parallel to z).
    z0 = axes[0]
    B = S - (S @ z0) * z0
    x0 = np.eye(3)[0] - z0[0] * z0
    if np.linalg.norm(x0) < 1e-6:
        x0 = np.eye(3)[1] - z0[1] * z0
    x0 /= np.linalg.norm(x0)
    R0 = np.stack([x0, np.cross(z0, x0), z0], axis=1)
    d_bs = float((S - B) @ z0)

    sign = np.ones(7)
    offset = np.zeros(7)
    rot = [R0]  # rot[j]: canonical frame F_j's rotation at q_canonical = offset
    for j in range(7):
        R_prev = rot[j]
        kind = "z" if j % 2 == 0 else "y"
        canon_axis = R_prev @ (_EZ if kind == "z" else _EY)
        sign[j] = 1.0 if axes[j] @ canon_axis > 0 else -1.0
        if j in (0, 2, 4):  # choose the turn about this axis that aligns the next one
            o = _offset_about(R_prev.T @ axes[j + 1], kind)
        elif j == 1:  # the upper arm must point from S to E
            u = R_prev.T @ (E - S) / d_se
            o = float(np.arctan2(u[0], u[2]))
        elif j == 3:  # the forearm must point from E to W
            u = R_prev.T @ (W - E) / d_ew
            o = float(np.arctan2(u[0], u[2]))
        elif j == 5:
            o = _offset_about(R_prev.T @ axes[6], "y")
        else:
            o = 0.0
        offset[j] = o
        R_j = R_prev @ (_ik.rot_z(o) if kind == "z" else _ik.rot_y(o))
        rot.append(R_j)
    T_rb = make_pose(B, R0)
    geo = ChainGeometry(d_bs, d_se, d_ew, float((tip[:3, 3] - W) @ rot[7][:, 2]))
    frames = _ik.canonical_frames(offset, geo)  # in canonical base coordinates
    frames_root = T_rb @ frames
    link_in_frame = np.empty((8, 4, 4))
    link_in_frame[0] = invert_pose(T_rb)
    for j in range(7):
        link_in_frame[j + 1] = invert_pose(frames_root[j]) @ joint_frames[j]
    T_ft = invert_pose(frames_root[7]) @ tip
    deviation = SRSDeviation(mm=worst_m * 1e3, rad=worst_rad)
    return SRSMap(geo, sign, offset, T_rb, T_ft, link_in_frame, deviation)


def _fmt_mm(dist_m: float) -> str:
    mm = dist_m * 1e3
    return f"{mm:.1f}" if mm >= 1.0 else f"{mm:.2g}"


def _fmt_deg(rad: float) -> str:
    deg = float(np.degrees(rad))
    return f"{deg:.2f}" if deg >= 1.0 else f"{deg:.2g}"
