"""Scalar fast path of the arm-angle IK: the equations of `ik` in plain Python floats.

For one pose at a time, where numpy's per-call overhead on 3x3 matrices would dominate (about 10x
faster than the batch code of `planner.robot.ik`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from planner.core.angles import wrap_angle
from planner.errors import UnreachableError
from planner.robot.ik import ALIGN_TOL, REACH_TOL, ChainGeometry

Mat3 = list[list[float]]


class ScalarTerms(NamedTuple):
    """Per-pose frame vectors of the scalar path: Σ_o columns o*, Σ_D^0 columns d*, and their
    images p* = Ry(q4)^T o*, r* = R_07^T d* (3-lists), plus q4 [rad].

    R_S(Ψ) = dx ox^T + e1 oy^T + e2 oz^T with e1 = cosΨ dy + sinΨ dz, e2 = cosΨ dz - sinΨ dy
    (eqs. 10-11 expanded), and R_W(Ψ) = px rx^T + py f1^T + pz f2^T with f1, f2 the same
    combinations of ry, rz (eq. 19).
    """

    q4: float
    ox: list[float]
    oy: list[float]
    oz: list[float]
    dx: list[float]
    dy: list[float]
    dz: list[float]
    px: list[float]
    py: list[float]
    pz: list[float]
    rx: list[float]
    ry: list[float]
    rz: list[float]

    def matrices(self) -> tuple[Mat3, Mat3, Mat3, Mat3, Mat3, Mat3]:
        """(As, Bs, Cs, Aw, Bw, Cw) of eq. 27 and its wrist twin, as nested lists."""
        r3 = (0, 1, 2)
        ox, oy, oz, dx, dy, dz = self.ox, self.oy, self.oz, self.dx, self.dy, self.dz
        px, py, pz, rx, ry, rz = self.px, self.py, self.pz, self.rx, self.ry, self.rz
        return (
            [[dz[i] * oy[j] - dy[i] * oz[j] for j in r3] for i in r3],
            [[dy[i] * oy[j] + dz[i] * oz[j] for j in r3] for i in r3],
            [[dx[i] * ox[j] for j in r3] for i in r3],
            [[py[i] * rz[j] - pz[i] * ry[j] for j in r3] for i in r3],
            [[py[i] * ry[j] + pz[i] * rz[j] for j in r3] for i in r3],
            [[px[i] * rx[j] for j in r3] for i in r3],
        )


def terms_scalar(Tf: list[list[float]], geo: ChainGeometry, elbow: int) -> ScalarTerms:
    """Scalar twin of `arm_angle_terms` for one canonical flange pose (rows of a 4x4).

    Raises:
        UnreachableError: the wrist centre is out of reach (says by how much).
    """
    d_bs, d_se, d_ew, d_wt = geo
    wx = Tf[0][3] - d_wt * Tf[0][2]
    wy = Tf[1][3] - d_wt * Tf[1][2]
    wz = Tf[2][3] - d_wt * Tf[2][2] - d_bs
    d_sw = math.sqrt(wx * wx + wy * wy + wz * wz)
    excess = max(d_sw - (d_se + d_ew), abs(d_se - d_ew) - d_sw)
    if excess > REACH_TOL:
        side = "beyond" if d_sw > d_se + d_ew else "inside"
        raise UnreachableError(
            f"pose out of reach: the wrist centre lies {excess * 1000:.1f} mm {side} the "
            f"reachable shell (|SW| in [{abs(d_se - d_ew):.3f}, {d_se + d_ew:.3f}] m)",
            distance_m=excess,
        )
    one_plus = max((d_se + d_ew - d_sw) * (d_se + d_ew + d_sw), 0.0)
    one_minus = max((d_sw - d_se + d_ew) * (d_sw + d_se - d_ew), 0.0)
    q4 = elbow * 2.0 * math.atan2(math.sqrt(one_plus), math.sqrt(one_minus))
    s4, c4 = math.sin(q4), math.cos(q4)
    vx, vz = d_ew * s4, d_se + d_ew * c4
    n = math.hypot(vx, vz)
    ox = [vx / n, 0.0, vz / n]
    sy = float(elbow) if abs(ox[0]) < 1e-12 else math.copysign(1.0, ox[0])
    oy = [0.0, sy, 0.0]
    oz = [-ox[2] * sy, 0.0, ox[0] * sy]
    dx = [wx / d_sw, wy / d_sw, wz / d_sw] if d_sw > 1e-12 else [1.0, 0.0, 0.0]
    h = math.hypot(dx[0], dx[1])
    dy = [-dx[1] / h, dx[0] / h, 0.0] if h >= 1e-12 else [0.0, 1.0, 0.0]
    dz = [
        dx[1] * dy[2] - dx[2] * dy[1],
        dx[2] * dy[0] - dx[0] * dy[2],
        dx[0] * dy[1] - dx[1] * dy[0],
    ]

    def ry_t(o: list[float]) -> list[float]:
        return [c4 * o[0] - s4 * o[2], o[1], s4 * o[0] + c4 * o[2]]

    def r07_t(d: list[float]) -> list[float]:
        return [
            Tf[0][0] * d[0] + Tf[1][0] * d[1] + Tf[2][0] * d[2],
            Tf[0][1] * d[0] + Tf[1][1] * d[1] + Tf[2][1] * d[2],
            Tf[0][2] * d[0] + Tf[1][2] * d[1] + Tf[2][2] * d[2],
        ]

    return ScalarTerms(
        q4, ox, oy, oz, dx, dy, dz, ry_t(ox), ry_t(oy), ry_t(oz), r07_t(dx), r07_t(dy), r07_t(dz)
    )


def _euler_scalar(R: Mat3, sign: int) -> tuple[float, float, float]:
    """Scalar twin of `_euler_zyz`."""
    r02, r12, r22 = R[0][2], R[1][2], R[2][2]
    sb = math.hypot(r02, r12)
    b = sign * math.atan2(sb, r22)
    summ = math.atan2(R[1][0] - R[0][1], R[0][0] + R[1][1])
    diff = math.atan2(-(R[1][0] + R[0][1]), R[1][1] - R[0][0])
    if sb < ALIGN_TOL:
        a = (summ if r22 > 0 else diff) / 2.0
    else:
        a = math.atan2(sign * r12, sign * r02)
    c = summ - a if r22 >= 0 else a - diff
    c = wrap_angle(c)
    return a, b, c


def joints_scalar(t: ScalarTerms, psi: float, arm: int, wrist: int) -> list[float]:
    """Canonical joint angles (list of 7) from `terms_scalar` at one arm angle [rad]."""
    s, c = math.sin(psi), math.cos(psi)
    r3 = (0, 1, 2)
    e1 = [c * t.dy[i] + s * t.dz[i] for i in r3]
    e2 = [c * t.dz[i] - s * t.dy[i] for i in r3]
    f1 = [c * t.ry[i] + s * t.rz[i] for i in r3]
    f2 = [c * t.rz[i] - s * t.ry[i] for i in r3]
    ox, oy, oz, dx, px, py, pz, rx = t.ox, t.oy, t.oz, t.dx, t.px, t.py, t.pz, t.rx
    Rs = [[dx[i] * ox[j] + e1[i] * oy[j] + e2[i] * oz[j] for j in r3] for i in r3]
    Rw = [[px[i] * rx[j] + py[i] * f1[j] + pz[i] * f2[j] for j in r3] for i in r3]
    q1, q2, q3 = _euler_scalar(Rs, arm)
    q5, q6, q7 = _euler_scalar(Rw, wrist)
    return [q1, q2, q3, t.q4, q5, q6, q7]
