"""Compiled kernels of the scan for general carriers: placements from the IK terms, pair speeds.

Imported only when a model has geometry on a general carrier (links 1, 2, 5, 6 not symmetric
about their joint axis), so packaged-model runs never load numba. Each kernel equals a numpy
reference: `general_placements` the IK (`planner.robot.ik.joints_from_terms`) followed by
`Robot.link_placements`, `speed_table` `motion.rate_table` followed by `motion.pair_speeds`.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from planner.core.angle_kernels import wrap_angle_kernel as _wrap
from planner.core.types import FloatArray
from planner.robot.ik import ALIGN_TOL
from planner.sets.collision.scan.motion import COS2_MARGIN, HUGE

_TWO_PI = 2.0 * math.pi


@numba.njit(cache=True)
def _euler(R: FloatArray, sign: int) -> tuple[float, float, float]:
    """`planner.robot.ik._euler_zyz` of one rotation."""
    r02, r12, r22 = R[0, 2], R[1, 2], R[2, 2]
    sb = math.hypot(r02, r12)
    b = sign * math.atan2(sb, r22)
    a = math.atan2(sign * r12, sign * r02)
    r00, r01, r10, r11 = R[0, 0], R[0, 1], R[1, 0], R[1, 1]
    summ = math.atan2(r10 - r01, r00 + r11)
    diff = math.atan2(-(r10 + r01), r11 - r00)
    if sb < ALIGN_TOL:
        a = (summ if r22 > 0 else diff) / 2.0
    c = _wrap(summ - a if r22 >= 0 else a - diff)
    return a, b, c


@numba.njit(cache=True)
def _rz(q: float) -> FloatArray:
    c, s = math.cos(q), math.sin(q)
    out = np.zeros((3, 3))
    out[0, 0], out[0, 1], out[1, 0], out[1, 1], out[2, 2] = c, -s, s, c, 1.0
    return out


@numba.njit(cache=True)
def _ry(q: float) -> FloatArray:
    c, s = math.cos(q), math.sin(q)
    out = np.zeros((3, 3))
    out[0, 0], out[0, 2], out[2, 0], out[2, 2], out[1, 1] = c, s, -s, c, 1.0
    return out


@numba.njit(cache=True)
def _mul(A: FloatArray, B: FloatArray) -> FloatArray:
    """A @ B of square matrices (plain loops: no BLAS, quick to compile)."""
    n = A.shape[0]
    out = np.zeros((n, n))
    for i in range(n):
        for k in range(n):
            a = A[i, k]
            for j in range(n):
                out[i, j] += a * B[k, j]
    return out


@numba.njit(cache=True)
def general_placements(
    terms: FloatArray,
    q4: float,
    arm: int,
    wrist: int,
    lengths: FloatArray,
    psi: FloatArray,
    root: FloatArray,
    carrier: np.ndarray,
    local: FloatArray,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """World placements of the general-carrier geometries and |q2|, |q6| at arm angles psi.

    Args:
        terms: (6, 3, 3) As, Bs, Cs, Aw, Bw, Cw of `planner.robot.ik.ArmAngleTerms`.
        q4: the elbow angle [rad]; arm, wrist: ±1.
        lengths: (3,) d_bs, d_se, d_ew [m].
        psi: (M,) arm angles [rad].
        root: (4, 4) world placement of the canonical base frame.
        carrier: (K,) carrier link (1, 2, 5 or 6) per geometry.
        local: (K, 4, 4) placement of each geometry in its carrier's canonical frame.

    Returns:
        (X (M, K, 4, 4), θ_s (M,), θ_w (M,)).
    """
    M, K = psi.shape[0], carrier.shape[0]
    X = np.zeros((M, K, 4, 4))
    th_s, th_w = np.empty(M), np.empty(M)
    r4 = _ry(q4)
    F = np.zeros((4, 4))
    F[3, 3] = 1.0
    Rs, Rw = np.empty((3, 3)), np.empty((3, 3))
    for m in range(M):
        s, c = math.sin(psi[m]), math.cos(psi[m])
        for i in range(3):
            for j in range(3):
                Rs[i, j] = terms[0, i, j] * s + terms[1, i, j] * c + terms[2, i, j]
                Rw[i, j] = terms[3, i, j] * s + terms[4, i, j] * c + terms[5, i, j]
        q1, q2, q3 = _euler(Rs, arm)
        q5, q6, _ = _euler(Rw, wrist)
        th_s[m], th_w[m] = abs(q2), abs(q6)
        R1 = _rz(q1)
        R2 = _mul(R1, _ry(q2))
        R3 = _mul(R2, _rz(q3))
        R4 = _mul(R3, r4)
        R5 = _mul(R4, _rz(q5))
        R6 = _mul(R5, _ry(q6))
        w0 = lengths[1] * R3[0, 2] + lengths[2] * R4[0, 2]
        w1 = lengths[1] * R3[1, 2] + lengths[2] * R4[1, 2]
        w2 = lengths[0] + lengths[1] * R3[2, 2] + lengths[2] * R4[2, 2]
        for k in range(K):
            ck = carrier[k]
            if ck == 1:
                R = R1
            elif ck == 2:
                R = R2
            elif ck == 5:
                R = R5
            else:
                R = R6
            for i in range(3):
                for j in range(3):
                    F[i, j] = R[i, j]
            if ck <= 2:
                F[0, 3], F[1, 3], F[2, 3] = 0.0, 0.0, lengths[0]
            else:
                F[0, 3], F[1, 3], F[2, 3] = w0, w1, w2
            X[m, k] = _mul(_mul(root, F), local[k])
    return X, th_s, th_w


@numba.njit(cache=True)
def _contains(x0: float, x1: float, offset: float, period: float) -> bool:
    return math.floor((x1 - offset) / period) * period + offset >= x0


@numba.njit(cache=True)
def _triple_rates(
    ang: FloatArray, k: int, abc: FloatArray, j: int, theta: float, psi: float, h: float
) -> tuple[float, float, float]:
    """`motion._triple` at one window (angles ang[k:k + 4], sinusoid abc[j:j + 3])."""
    ca, sa, cc, sc = ang[k], ang[k + 1], ang[k + 2], ang[k + 3]
    rb = min(sa, sc)
    lo, hi = theta - rb * h, theta + rb * h
    if lo <= 0.0 or hi >= math.pi:
        s = 0.0
    else:
        s = min(math.sin(lo), math.sin(hi))
    a, b, c = abc[j], abc[j + 1], abc[j + 2]
    rho, phi = math.hypot(b, c), math.atan2(c, b)
    x0, x1 = psi - h - phi, psi + h - phi
    cmax = 1.0 if _contains(x0, x1, 0.0, _TWO_PI) else max(math.cos(x0), math.cos(x1))
    cmin = -1.0 if _contains(x0, x1, math.pi, _TWO_PI) else min(math.cos(x0), math.cos(x1))
    m2 = max((a + rho * cmin) ** 2, (a + rho * cmax) ** 2) + COS2_MARGIN
    if _contains(x0, x1, 0.5 * math.pi, math.pi):
        smax = 1.0
    else:
        smax = max(abs(math.sin(x0)), abs(math.sin(x1)))
    s = max(s, math.sqrt(max(0.0, 1.0 - m2)))
    if s > 0.0:
        inv = 1.0 / s
        cot = math.sqrt(max(0.0, 1.0 - s * s)) / s
    else:
        inv = cot = HUGE
    ra = min(min(sc * inv, ca + sa * cot), HUGE)
    rc = min(min(sa * inv, cc + sc * cot), HUGE)
    return ra, min(rb, rho * smax * inv), rc


@numba.njit(cache=True)
def speed_table(
    angles: FloatArray,
    th_s: FloatArray,
    th_w: FloatArray,
    psi: FloatArray,
    h: FloatArray,
    weights: FloatArray,
    starts: np.ndarray,
    cols: np.ndarray,
) -> FloatArray:
    """Speed bounds [m/rad] of the scanned pairs cols (K,) per window: (M, K, H).

    Args:
        angles: (14,) the pose's `motion.RateAngles.flat`.
        th_s, th_w: (M,) |q2|, |q6| [rad] at the window centres psi (M,) [rad].
        h: (M, H) half-widths [rad].
        weights: (F, 7) `motion.form_weights`; starts: (P,) first form of every pair.
        cols: (K,) the scanned pairs (indices < P) to bound.
    """
    M, H = h.shape
    F, P, K = weights.shape[0], starts.shape[0], cols.shape[0]
    out = np.empty((M, K, H))
    rate = np.empty(7)
    rate[0] = 1.0
    for m in range(M):
        for j in range(H):
            r1, r2, r3 = _triple_rates(angles, 0, angles, 8, th_s[m], psi[m], h[m, j])
            r5, r6, r7 = _triple_rates(angles, 4, angles, 11, th_w[m], psi[m], h[m, j])
            rate[1], rate[2], rate[3], rate[4], rate[5], rate[6] = r1, r2, r3, r5, r6, r7
            for kk in range(K):
                p = cols[kk]
                end = starts[p + 1] if p + 1 < P else F
                best = math.inf
                for f in range(starts[p], end):
                    v = 0.0
                    for k in range(7):
                        v += weights[f, k] * rate[k]
                    best = min(best, v)
                out[m, kk, j] = best
    return out
