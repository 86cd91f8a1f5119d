"""Compiled (numba) kernels of the arm-angle IK: pose preparation and joints at any Ψ.

The equations are those of `planner.robot.ik_scalar` (the reference these kernels are tested
against, equal to 1e-12), operation for operation, so that the two round alike. This module
imports numba: import it lazily (`planner.robot.self_motion` does, on the first IK), never at
``import planner``. Kernels are compiled with ``cache=True`` (on-disk cache next to this file, or
numba's user-wide cache directory when that is not writable).

Array layouts: `planner.robot.kernels_layout`. The dispatch is cheapest for writable C-contiguous
float64 arrays (a read-only one costs about 1 µs more per call).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from planner.core.angle_kernels import wrap_angle_kernel
from planner.robot.ik import ALIGN_TOL, REACH_TOL
from planner.robot.kernels_layout import D_SW, EXCESS, MAP, MAP_SIZE, ROW, STATUS
from planner.robot.limits import LIMIT_SLACK


def entry_point(kernel: Any, *example: Any) -> Any:
    """The compiled entry of `kernel` for the argument types of `example` (compiling or loading
    it first), callable without numba's per-call type dispatch (about 0.2 µs faster). Only for
    callers that always pass exactly those types (no conversion is attempted)."""
    from numba import typeof

    kernel(*example)
    return kernel.overloads[tuple(typeof(a) for a in example)].entry_point


_ORTHO_FAST = 1e-13  # as Robot.canonical_pose_rows: within it the pose is used unprojected


@njit(cache=True)
def _terms_into(Tf: np.ndarray, C: np.ndarray, elbow: float, P: np.ndarray, r: int) -> None:
    """Row r of P: the arm-angle terms of canonical flange pose Tf (`ik_scalar.terms_scalar`)."""
    d_bs, d_se, d_ew, d_wt = C[0], C[1], C[2], C[3]
    for k in range(MAP_SIZE):
        P[r, MAP + k] = C[MAP + k]
    wx = Tf[0, 3] - d_wt * Tf[0, 2]
    wy = Tf[1, 3] - d_wt * Tf[1, 2]
    wz = Tf[2, 3] - d_wt * Tf[2, 2] - d_bs
    d_sw = math.sqrt(wx * wx + wy * wy + wz * wz)
    excess = max(d_sw - (d_se + d_ew), abs(d_se - d_ew) - d_sw)
    P[r, EXCESS] = excess
    P[r, D_SW] = d_sw
    if not excess <= REACH_TOL:  # also catches NaN
        P[r, STATUS] = 2.0
        for k in range(MAP):
            P[r, k] = math.nan
        return
    P[r, STATUS] = 0.0
    one_plus = max((d_se + d_ew - d_sw) * (d_se + d_ew + d_sw), 0.0)
    one_minus = max((d_sw - d_se + d_ew) * (d_sw + d_se - d_ew), 0.0)
    q4 = elbow * 2.0 * math.atan2(math.sqrt(one_plus), math.sqrt(one_minus))
    s4, c4 = math.sin(q4), math.cos(q4)
    vx, vz = d_ew * s4, d_se + d_ew * c4
    n = math.hypot(vx, vz)
    ox0, ox2 = vx / n, vz / n
    sy = elbow if abs(ox0) < 1e-12 else math.copysign(1.0, ox0)
    oz0, oz2 = -ox2 * sy, ox0 * sy
    if d_sw > 1e-12:
        dx0, dx1, dx2 = wx / d_sw, wy / d_sw, wz / d_sw
    else:
        dx0, dx1, dx2 = 1.0, 0.0, 0.0
    h = math.hypot(dx0, dx1)
    if h >= 1e-12:
        dy0, dy1, dy2 = -dx1 / h, dx0 / h, 0.0
    else:
        dy0, dy1, dy2 = 0.0, 1.0, 0.0
    dz0 = dx1 * dy2 - dx2 * dy1
    dz1 = dx2 * dy0 - dx0 * dy2
    dz2 = dx0 * dy1 - dx1 * dy0
    o = ((ox0, 0.0, ox2), (0.0, sy, 0.0), (oz0, 0.0, oz2))
    d = ((dx0, dx1, dx2), (dy0, dy1, dy2), (dz0, dz1, dz2))
    P[r, 0] = q4
    for k in range(3):
        P[r, 1 + 3 * k] = o[k][0]
        P[r, 2 + 3 * k] = o[k][1]
        P[r, 3 + 3 * k] = o[k][2]
        P[r, 10 + 3 * k] = d[k][0]
        P[r, 11 + 3 * k] = d[k][1]
        P[r, 12 + 3 * k] = d[k][2]
        # p* = Ry(q4)^T o*, r* = R_07^T d*
        P[r, 19 + 3 * k] = c4 * o[k][0] - s4 * o[k][2]
        P[r, 20 + 3 * k] = o[k][1]
        P[r, 21 + 3 * k] = s4 * o[k][0] + c4 * o[k][2]
        for i in range(3):
            P[r, 28 + 3 * k + i] = Tf[0, i] * d[k][0] + Tf[1, i] * d[k][1] + Tf[2, i] * d[k][2]


@njit(cache=True)
def _status(T: np.ndarray) -> float:
    """0 if T is finite with a rotation orthonormal to 1e-13 and det > 0, else 1."""
    for i in range(4):
        for j in range(4):
            if not math.isfinite(T[i, j]):
                return 1.0
    dev = 0.0
    for i in range(3):
        for j in range(i, 3):
            v = T[0, i] * T[0, j] + T[1, i] * T[1, j] + T[2, i] * T[2, j] - (1.0 if i == j else 0.0)
            dev = max(dev, abs(v))
    det = (
        T[0, 0] * (T[1, 1] * T[2, 2] - T[1, 2] * T[2, 1])
        - T[0, 1] * (T[1, 0] * T[2, 2] - T[1, 2] * T[2, 0])
        + T[0, 2] * (T[1, 0] * T[2, 1] - T[1, 1] * T[2, 0])
    )
    return 0.0 if (dev <= _ORTHO_FAST and det > 0.0) else 1.0


@njit(cache=True)
def _to_canonical(T: np.ndarray, C: np.ndarray) -> np.ndarray:
    """pre @ T @ post (4x4), with pre and post read from C."""
    A = np.empty((4, 4))
    for i in range(4):
        for j in range(4):
            s = 0.0
            for k in range(4):
                s += C[4 + 4 * i + k] * T[k, j]
            A[i, j] = s
    B = np.empty((4, 4))
    for i in range(4):
        for j in range(4):
            s = 0.0
            for k in range(4):
                s += A[i, k] * C[20 + 4 * k + j]
            B[i, j] = s
    return B


@njit(cache=True)
def prepare_pose(T: np.ndarray, C: np.ndarray, canonical: bool, P: np.ndarray) -> None:
    """Prepared pose -> P (2, ROW) of a world tip pose T (4, 4) (or, if canonical, a canonical
    flange pose). Row 0 STATUS = 1 asks the caller to validate T in Python. (Outputs are
    arguments: numba returns a new array about 1.5 µs slower than it fills one.)"""
    if not canonical:
        st = _status(T)
        if st != 0.0:
            P[:, :] = math.nan
            P[:, STATUS] = st
            return
    Tf = T if (canonical or C[36] == 1.0) else _to_canonical(T, C)
    for r in range(2):  # elbow +1, -1 (r a loop variable: one compiled _terms_into, not two)
        _terms_into(Tf, C, 1.0 - 2.0 * r, P, r)


@njit(cache=True)
def prepare_flanges(Tf: np.ndarray, C: np.ndarray, elbow: float) -> np.ndarray:
    """Prepared rows (M, ROW) of canonical flange poses Tf (M, 4, 4) for one elbow sign."""
    M = Tf.shape[0]
    P = np.empty((M, ROW))
    for m in range(M):
        _terms_into(Tf[m], C, elbow, P, m)
    return P


Vec3 = tuple[float, float, float]


@njit(cache=True)
def _euler(
    a0: Vec3, a1: Vec3, a2: Vec3, b0: Vec3, b1: Vec3, b2: Vec3, sign: float
) -> tuple[float, float, float]:
    """`ik_scalar._euler_scalar` of R = a0 b0^T + a1 b1^T + a2 b2^T: R = Rz(a) Ry(b) Rz(c) ->
    (a, b, c wrapped). (Vector arguments, not one closure call per entry: quicker to compile.)"""
    r00 = a0[0] * b0[0] + a1[0] * b1[0] + a2[0] * b2[0]
    r01 = a0[0] * b0[1] + a1[0] * b1[1] + a2[0] * b2[1]
    r02 = a0[0] * b0[2] + a1[0] * b1[2] + a2[0] * b2[2]
    r10 = a0[1] * b0[0] + a1[1] * b1[0] + a2[1] * b2[0]
    r11 = a0[1] * b0[1] + a1[1] * b1[1] + a2[1] * b2[1]
    r12 = a0[1] * b0[2] + a1[1] * b1[2] + a2[1] * b2[2]
    r22 = a0[2] * b0[2] + a1[2] * b1[2] + a2[2] * b2[2]
    sb = math.hypot(r02, r12)
    b = sign * math.atan2(sb, r22)
    summ = math.atan2(r10 - r01, r00 + r11)
    diff = math.atan2(-(r10 + r01), r11 - r00)
    if sb < ALIGN_TOL:
        a = (summ if r22 > 0 else diff) / 2.0
    else:
        a = math.atan2(sign * r12, sign * r02)
    c = summ - a if r22 >= 0 else a - diff
    return a, b, wrap_angle_kernel(c)


@njit(cache=True)
def _joints_into(
    P: np.ndarray, r: int, arm: float, wrist: float, psi: float, out: np.ndarray
) -> None:
    """URDF joints at arm angle psi from prepared row r of P -> out (7,) (`ik_scalar.joints_scalar`
    and the URDF map of `Robot.ik`: wrap, then snap within LIMIT_SLACK onto a limit if flagged)."""
    if P[r, STATUS] != 0.0 or not math.isfinite(psi):
        for j in range(7):
            out[j] = math.nan
        return
    s, c = math.sin(psi), math.cos(psi)
    # R_S = dx ox^T + e1 oy^T + e2 oz^T, e1 = c dy + s dz, e2 = c dz - s dy;
    # R_W = px rx^T + py f1^T + pz f2^T, f1 = c ry + s rz, f2 = c rz - s ry (tuples: no heap)
    dy = (P[r, 13], P[r, 14], P[r, 15])
    dz = (P[r, 16], P[r, 17], P[r, 18])
    ry = (P[r, 31], P[r, 32], P[r, 33])
    rz = (P[r, 34], P[r, 35], P[r, 36])
    e1 = (c * dy[0] + s * dz[0], c * dy[1] + s * dz[1], c * dy[2] + s * dz[2])
    e2 = (c * dz[0] - s * dy[0], c * dz[1] - s * dy[1], c * dz[2] - s * dy[2])
    f1 = (c * ry[0] + s * rz[0], c * ry[1] + s * rz[1], c * ry[2] + s * rz[2])
    f2 = (c * rz[0] - s * ry[0], c * rz[1] - s * ry[1], c * rz[2] - s * ry[2])
    dx = (P[r, 10], P[r, 11], P[r, 12])
    ox = (P[r, 1], P[r, 2], P[r, 3])
    oy = (P[r, 4], P[r, 5], P[r, 6])
    oz = (P[r, 7], P[r, 8], P[r, 9])
    px = (P[r, 19], P[r, 20], P[r, 21])
    py = (P[r, 22], P[r, 23], P[r, 24])
    pz = (P[r, 25], P[r, 26], P[r, 27])
    rx = (P[r, 28], P[r, 29], P[r, 30])
    out[0], out[1], out[2] = _euler(dx, e1, e2, ox, oy, oz, arm)
    out[4], out[5], out[6] = _euler(px, py, pz, rx, f1, f2, wrist)
    out[3] = P[r, 0]
    snap = P[r, MAP + 28] != 0.0
    e = LIMIT_SLACK
    for j in range(7):
        v = wrap_angle_kernel(P[r, MAP + j] * (out[j] - P[r, MAP + 7 + j]))
        if snap:
            lo, hi = P[r, MAP + 14 + j], P[r, MAP + 21 + j]
            if lo - e <= v < lo:
                v = lo
            elif hi < v <= hi + e:
                v = hi
        out[j] = v


@njit(cache=True)
def _decode(gi: int) -> tuple[int, float, float]:
    """GC index (position in `GC.all()`) -> (prepared row, arm, wrist)."""
    return (gi >> 1) & 1, 1.0 - 2.0 * ((gi >> 2) & 1), 1.0 - 2.0 * (gi & 1)


@njit(cache=True)
def joints_one(P: np.ndarray, gi: int, psi: float, out: np.ndarray) -> None:
    """URDF joints -> out (7,) at one arm angle psi [rad], configuration GC.all()[gi]."""
    r, arm, wrist = _decode(gi)
    _joints_into(P, r, arm, wrist, psi, out)


@njit(cache=True)
def joints_many(P: np.ndarray, gi: int, psi: np.ndarray, out: np.ndarray) -> None:
    """URDF joints -> out (N, 7) at arm angles psi (N,) [rad], configuration GC.all()[gi]."""
    r, arm, wrist = _decode(gi)
    for k in range(psi.shape[0]):
        _joints_into(P, r, arm, wrist, psi[k], out[k])


@njit(cache=True)
def ik_pose(T: np.ndarray, C: np.ndarray, gi: int, psi: float, out: np.ndarray) -> None:
    """One-shot IK -> out (7,): `prepare_pose` (only the row of gi's elbow) then `joints_one`
    in one call; NaN joints if the pose needs the caller (STATUS != 0: validation in Python, or
    out of reach)."""
    r, arm, wrist = _decode(gi)
    if _status(T) != 0.0:
        out[:] = math.nan
        return
    P = np.empty((2, ROW))
    Tf = T if C[36] == 1.0 else _to_canonical(T, C)
    _terms_into(Tf, C, 1.0 if r == 0 else -1.0, P, r)
    _joints_into(P, r, arm, wrist, psi, out)


@njit(cache=True)
def joints_indexed(
    P: np.ndarray, rows: np.ndarray, arm: float, wrist: float, psi: np.ndarray
) -> np.ndarray:
    """URDF joints (N, 7): row rows[k] of P at arm angle psi[k] [rad], for k < N."""
    n = psi.shape[0]
    out = np.empty((n, 7))
    for k in range(n):
        _joints_into(P, rows[k], arm, wrist, psi[k], out[k])
    return out
