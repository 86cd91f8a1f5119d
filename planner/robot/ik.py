"""Analytic arm-angle inverse kinematics of the canonical SRS chain (paper section II, eqs. 1-24).

Everything here works in the *canonical* chain of Table 1 of the paper: base frame 0 with z along
joint 1, shoulder S = (0, 0, d_bs), and

    R_7 = Rz(q1) Ry(q2) Rz(q3) · Ry(q4) · Rz(q5) Ry(q6) Rz(q7)              (eqs. 12, 18, 20)
    E = S + d_se R_S e_z,   W = E + d_ew R_S Ry(q4) e_z,   flange = W + d_wt R_7 e_z

`robot.model` maps a URDF's joints and frames onto this chain (signs, offsets, fixed base and
tool transforms). All functions are vectorised over leading batch dimensions; none loops over Ψ
(`ik_scalar` holds their plain-float twins for one pose at a time).

Singular sets, handled deliberately:
  * wrist centre on the base axis (eq. 6 undefined): the reference plane uses Y = base y axis, as in
    the paper, so Ψ is still defined but jumps as W crosses the axis;
  * elbow fully stretched (q4 = 0, pose on the outer workspace boundary, to `REACH_TOL`): q4 is set
    to exactly 0 and Σ_o uses Y = elbow · e_y so each elbow branch stays continuous into the limit;
  * q2 = 0 or q6 = 0 (shoulder / wrist axes 1, 3 or 5, 7 aligned): only q1 + q3 (q5 + q7) is
    determined; it is split evenly, q1 = q3 = (q1 + q3) / 2 (same for q5, q7);
  * a wrist centre out of reach raises `UnreachableError` with the distance outside the shell.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner.core.angles import wrap_angle
from planner.core.types import FloatArray
from planner.errors import InputError, UnreachableError

#: Tolerance [m] within which a wrist centre beyond the reach shell is clamped onto it.
REACH_TOL = 1e-9
#: |sin q2| (|sin q6|) below which the shoulder (wrist) is treated as exactly aligned.
ALIGN_TOL = 1e-12
#: Tolerance on ||R^T R - I|| for input rotations; within it they are projected onto SO(3).
ORTHO_TOL = 1e-3

# [x]x and its square, for Rot(x, Ψ) = I + sinΨ [x]x + (1 - cosΨ)[x]x^2 (eq. 26).
_KX = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
_KX2 = _KX @ _KX


class GC(NamedTuple):
    """Global configuration of the paper: each +1 or -1 (eqs. 4, 14, 21).

    arm: sign of sin q2 (shoulder), elbow: sign of q4, wrist: sign of sin q6 — of the canonical
    chain's joint angles.
    """

    arm: int
    elbow: int
    wrist: int

    @classmethod
    def coerce(cls, gc: ArrayLike | GC) -> GC:
        """Validate and convert a 3-sequence of ±1 to a `GC`."""
        if isinstance(gc, GC):
            return gc
        vals = np.asarray(gc).ravel().tolist()
        if len(vals) != 3 or any(v not in (-1, 1) for v in vals):
            raise InputError(
                f"gc: expected three values of +1 or -1, got {np.asarray(gc).tolist()}"
            )
        return cls(int(vals[0]), int(vals[1]), int(vals[2]))

    @classmethod
    def all(cls) -> tuple[GC, ...]:
        """The eight configurations, (+1, +1, +1) first."""
        return tuple(cls(a, e, w) for a in (1, -1) for e in (1, -1) for w in (1, -1))


class ChainGeometry(NamedTuple):
    """Link lengths of the canonical SRS chain [m] (Figure 4 of the paper)."""

    d_bs: float
    d_se: float
    d_ew: float
    d_wt: float


class ArmAngleTerms(NamedTuple):
    """Per-pose coefficients of the arm-angle parameterisation (eq. 27 and its wrist twin).

    R_S(Ψ) = As sinΨ + Bs cosΨ + Cs and R_W(Ψ) = Aw sinΨ + Bw cosΨ + Cw, for one elbow sign.
    Shapes: (..., 3, 3) for the matrices, (...) for q4.
    """

    q4: FloatArray
    As: FloatArray
    Bs: FloatArray
    Cs: FloatArray
    Aw: FloatArray
    Bw: FloatArray
    Cw: FloatArray


def rot_y(q: ArrayLike) -> FloatArray:
    """Rotation matrices about y, shape (..., 3, 3)."""
    q = np.asarray(q, dtype=float)
    c, s = np.cos(q), np.sin(q)
    o, z = np.ones_like(q), np.zeros_like(q)
    return np.stack([c, z, s, z, o, z, -s, z, c], axis=-1).reshape((*q.shape, 3, 3))


def rot_z(q: ArrayLike) -> FloatArray:
    """Rotation matrices about z, shape (..., 3, 3)."""
    q = np.asarray(q, dtype=float)
    c, s = np.cos(q), np.sin(q)
    o, z = np.ones_like(q), np.zeros_like(q)
    return np.stack([c, -s, z, s, c, z, z, z, o], axis=-1).reshape((*q.shape, 3, 3))


def rot_x(q: ArrayLike) -> FloatArray:
    """Rotation matrices about x, shape (..., 3, 3) (eq. 25)."""
    q = np.asarray(q, dtype=float)
    c, s = np.cos(q), np.sin(q)
    o, z = np.ones_like(q), np.zeros_like(q)
    return np.stack([o, z, z, z, c, -s, z, s, c], axis=-1).reshape((*q.shape, 3, 3))


def check_pose(T: ArrayLike) -> FloatArray:
    """Validate homogeneous pose(s) (..., 4, 4) and project rotations onto SO(3).

    Rotations within `ORTHO_TOL` of orthonormal (e.g. a matrix printed to 4 decimals, as the
    paper's eq. 43) are replaced by the nearest rotation (SVD); others raise `InputError`.
    """
    T = np.array(T, dtype=float)
    if T.shape[-2:] != (4, 4):
        raise InputError(f"pose: expected a 4x4 homogeneous matrix, got shape {T.shape}")
    if not np.all(np.isfinite(T)):
        raise InputError("pose: contains NaN or infinite entries")
    R = T[..., :3, :3]
    dev = np.linalg.norm(np.swapaxes(R, -1, -2) @ R - np.eye(3), axis=(-2, -1))
    det = np.linalg.det(R)
    if np.any(dev > ORTHO_TOL) or np.any(det <= 0):
        worst = float(np.max(dev))
        raise InputError(
            f"pose: rotation part is not a rotation (||R^T R - I|| = {worst:.2e}, det = "
            f"{float(np.min(det)):.4f}; expected orthonormal within {ORTHO_TOL:g}, det = +1)"
        )
    if np.any(dev > 1e-12):
        U, _, Vt = np.linalg.svd(R)
        T[..., :3, :3] = U @ Vt
    return T


def _frame_from_x(x: FloatArray, y_fallback: FloatArray) -> FloatArray:
    """Frame [X Y Z] with X = x, Y = e_z x X normalised (eq. 6); Y = y_fallback where degenerate."""
    x0, x1, x2 = x[..., 0], x[..., 1], x[..., 2]
    n = np.hypot(x0, x1)[..., None]
    degenerate = n < 1e-12
    y = np.stack([-x1, x0, np.zeros_like(x0)], axis=-1)  # e_z x X
    y = np.where(degenerate, y_fallback, y / np.where(degenerate, 1.0, n))
    y0, y1, y2 = y[..., 0], y[..., 1], y[..., 2]
    z = np.stack([x1 * y2 - x2 * y1, x2 * y0 - x0 * y2, x0 * y1 - x1 * y0], axis=-1)
    return np.stack([x, y, z], axis=-1)


def _sigma_o(q4: FloatArray, geo: ChainGeometry, elbow: int) -> FloatArray:
    """Σ_o: the arm frame with q1 = q2 = q3 = 0 (eqs. 7-9), shape (..., 3, 3)."""
    v = np.stack([geo.d_ew * np.sin(q4), np.zeros_like(q4), geo.d_se + geo.d_ew * np.cos(q4)], -1)
    x = v / np.linalg.norm(v, axis=-1, keepdims=True)
    # At q4 = 0 the paper's special case applies; Y = elbow * e_y keeps each branch continuous.
    return _frame_from_x(x, np.array([0.0, float(elbow), 0.0]))


def wrist_centre(Tf: FloatArray, geo: ChainGeometry) -> FloatArray:
    """Wrist centre W (eq. 2) of canonical flange poses Tf (..., 4, 4), shape (..., 3)."""
    return Tf[..., :3, 3] - geo.d_wt * Tf[..., :3, 2]


def reach_excess(Tf: FloatArray, geo: ChainGeometry) -> FloatArray:
    """Signed distance [m] of the wrist centre outside the reachable shell (<= 0: reachable)."""
    d_sw = np.linalg.norm(wrist_centre(Tf, geo) - np.array([0.0, 0.0, geo.d_bs]), axis=-1)
    return np.maximum(d_sw - (geo.d_se + geo.d_ew), abs(geo.d_se - geo.d_ew) - d_sw)


def arm_angle_terms(
    Tf: FloatArray, geo: ChainGeometry, elbow: int, *, on_unreachable: str = "raise"
) -> tuple[ArmAngleTerms, NDArray[np.bool_]]:
    """Coefficients of R_S(Ψ) and R_W(Ψ) for canonical flange poses Tf (..., 4, 4) (eq. 27).

    Args:
        Tf: canonical flange poses in canonical base frame 0 [m].
        geo: link lengths.
        elbow: +1 or -1 (eq. 4).
        on_unreachable: "raise" (UnreachableError) or "nan" (terms of unreachable poses are NaN).

    Returns:
        (terms, reachable) with reachable a bool array of the batch shape.
    """
    p_s = np.array([0.0, 0.0, geo.d_bs])
    v_sw = wrist_centre(Tf, geo) - p_s
    d_sw = np.linalg.norm(v_sw, axis=-1)
    excess = np.maximum(d_sw - (geo.d_se + geo.d_ew), abs(geo.d_se - geo.d_ew) - d_sw)
    reachable = excess <= REACH_TOL
    if on_unreachable == "raise" and not np.all(reachable):
        worst = float(np.max(excess))
        side = "beyond" if np.any(d_sw - (geo.d_se + geo.d_ew) > REACH_TOL) else "inside"
        raise UnreachableError(
            f"pose out of reach: the wrist centre lies {worst * 1000:.1f} mm {side} the "
            f"reachable shell (|SW| in [{abs(geo.d_se - geo.d_ew):.3f}, "
            f"{geo.d_se + geo.d_ew:.3f}] m)",
            distance_m=worst,
        )
    # eqs. 3 and 5, q4 = elbow (pi - angle SEW), in the half-angle form that stays accurate with
    # the elbow nearly stretched: pi - SEW = 2 atan2(sqrt(1 + cos SEW), sqrt(1 - cos SEW)).
    a, b = geo.d_se, geo.d_ew
    one_plus = np.clip((a + b - d_sw) * (a + b + d_sw), 0.0, None)
    one_minus = np.clip((d_sw - a + b) * (d_sw + a - b), 0.0, None)
    q4 = elbow * 2.0 * np.arctan2(np.sqrt(one_plus), np.sqrt(one_minus))
    safe_d = np.where(d_sw > 1e-12, d_sw, 1.0)
    x_d = v_sw / safe_d[..., None]
    sigma_d0 = _frame_from_x(x_d, np.array([0.0, 1.0, 0.0]))  # Σ_D at Ψ = 0, eq. 6
    sigma_o_t = np.swapaxes(_sigma_o(q4, geo, elbow), -1, -2)
    As = sigma_d0 @ _KX @ sigma_o_t
    Bs = -(sigma_d0 @ _KX2 @ sigma_o_t)
    Cs = sigma_d0 @ (np.eye(3) + _KX2) @ sigma_o_t
    # R_W = (R_S Ry(q4))^T R_07 (eq. 19, order corrected), linear in R_S.
    left = np.swapaxes(rot_y(q4), -1, -2)
    R07 = Tf[..., :3, :3]
    terms = ArmAngleTerms(
        q4=q4,
        As=As,
        Bs=Bs,
        Cs=Cs,
        Aw=left @ np.swapaxes(As, -1, -2) @ R07,
        Bw=left @ np.swapaxes(Bs, -1, -2) @ R07,
        Cw=left @ np.swapaxes(Cs, -1, -2) @ R07,
    )
    if not np.all(reachable):
        bad = ~reachable
        terms = ArmAngleTerms(*(np.where(_bcast(bad, t), np.nan, t) for t in terms))
    return terms, reachable


def _bcast(mask: NDArray[np.bool_], t: FloatArray) -> NDArray[np.bool_]:
    return mask.reshape(mask.shape + (1,) * (t.ndim - mask.ndim))


def _euler_zyz(R: FloatArray, sign: int) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Angles (a, b, c) with R = Rz(a) Ry(b) Rz(c) and sign(sin b) = sign (eqs. 15-17, 22-24).

    b and a follow the paper (b through atan2 rather than acos, for precision near b = 0). c is
    taken from the 2x2 block, a + c = atan2(R10 - R01, R00 + R11) (a - c for cos b < 0), which
    equals eq. 17 / 24 exactly but stays accurate as sin b -> 0, where eq. 17 divides by sin b.
    """
    r02, r12, r22 = R[..., 0, 2], R[..., 1, 2], R[..., 2, 2]
    sb = np.hypot(r02, r12)
    b = sign * np.arctan2(sb, r22)
    a = np.arctan2(sign * r12, sign * r02)
    r00, r01, r10, r11 = R[..., 0, 0], R[..., 0, 1], R[..., 1, 0], R[..., 1, 1]
    summ = np.arctan2(r10 - r01, r00 + r11)
    diff = np.arctan2(-(r10 + r01), r11 - r00)
    aligned = sb < ALIGN_TOL
    if np.any(aligned):
        # b = 0: R = Rz(a + c); b = ±pi: R = Rz(a - c) Ry(pi). Split the sum / difference evenly.
        a = np.where(aligned, np.where(r22 > 0, summ, diff) / 2.0, a)
    c = wrap_angle(np.where(r22 >= 0, summ - a, a - diff))
    return a, b, c


def joints_from_terms(terms: ArmAngleTerms, psi: ArrayLike, arm: int, wrist: int) -> FloatArray:
    """Canonical joint angles (..., 7) at arm angles psi, broadcast against the terms' batch shape.

    Args:
        terms: output of `arm_angle_terms` with batch shape P.
        psi: arm angles [rad], shape broadcastable to P + (N,) or P.
        arm, wrist: ±1 (eqs. 14, 21).
    """
    psi = np.asarray(psi, dtype=float)
    s, c = np.sin(psi)[..., None, None], np.cos(psi)[..., None, None]
    extra = psi.ndim - terms.q4.ndim

    def lift(m: FloatArray) -> FloatArray:
        return m.reshape(m.shape[:-2] + (1,) * extra + (3, 3))

    Rs = lift(terms.As) * s + lift(terms.Bs) * c + lift(terms.Cs)
    Rw = lift(terms.Aw) * s + lift(terms.Bw) * c + lift(terms.Cw)
    q1, q2, q3 = _euler_zyz(Rs, arm)
    q5, q6, q7 = _euler_zyz(Rw, wrist)
    q4 = np.broadcast_to(terms.q4.reshape(terms.q4.shape + (1,) * extra), q1.shape)
    return np.stack([q1, q2, q3, q4, q5, q6, q7], axis=-1)


def canonical_frames(q: ArrayLike, geo: ChainGeometry) -> FloatArray:
    """Canonical frames F_1..F_7 and the flange, shape (..., 8, 4, 4), in canonical base frame 0.

    F_1..F_3 sit at S, F_4 at E, F_5..F_7 at W (each rotated by its joint), the flange at
    W + d_wt z_7. Link i of a URDF is rigidly attached to F_i.
    """
    q = np.asarray(q, dtype=float)
    rz = rot_z(q[..., [0, 2, 4, 6]])
    ry = rot_y(q[..., [1, 3, 5]])
    R1 = rz[..., 0, :, :]
    R2 = R1 @ ry[..., 0, :, :]
    R3 = R2 @ rz[..., 1, :, :]
    R4 = R3 @ ry[..., 1, :, :]
    R5 = R4 @ rz[..., 2, :, :]
    R6 = R5 @ ry[..., 2, :, :]
    R7 = R6 @ rz[..., 3, :, :]
    S = np.broadcast_to(np.array([0.0, 0.0, geo.d_bs]), q.shape[:-1] + (3,))
    E = S + geo.d_se * R3[..., :, 2]
    W = E + geo.d_ew * R4[..., :, 2]
    Fl = W + geo.d_wt * R7[..., :, 2]
    rots = np.stack([R1, R2, R3, R4, R5, R6, R7, R7], axis=-3)
    pos = np.stack([S, S, S, E, W, W, W, Fl], axis=-2)
    out = np.zeros(q.shape[:-1] + (8, 4, 4))
    out[..., :3, :3] = rots
    out[..., :3, 3] = pos
    out[..., 3, 3] = 1.0
    return out


def canonical_fk(q: ArrayLike, geo: ChainGeometry) -> FloatArray:
    """Canonical flange pose (..., 4, 4) of canonical joint angles q (..., 7)."""
    return canonical_frames(q, geo)[..., 7, :, :]


def arm_angle_canonical(q: ArrayLike, geo: ChainGeometry) -> tuple[FloatArray, NDArray[np.int_]]:
    """Arm angle Ψ and configuration (arm, elbow, wrist) of canonical joint vectors (..., 7).

    Ψ is read from the shoulder rotation, Rot(x, Ψ) = Σ_D^0^T R_S Σ_o (eq. 11), which stays
    defined with the elbow stretched. Zero sines count as +1.
    """
    q = np.asarray(q, dtype=float)
    gc = np.where(np.sin(q[..., [1, 3, 5]]) < 0, -1, 1)
    gc[..., 1] = np.where(q[..., 3] < 0, -1, 1)
    frames = canonical_frames(q, geo)
    Rs = frames[..., 2, :3, :3]
    v_sw = frames[..., 4, :3, 3] - frames[..., 0, :3, 3]
    x_d = v_sw / np.linalg.norm(v_sw, axis=-1, keepdims=True)
    sigma_d0 = _frame_from_x(x_d, np.array([0.0, 1.0, 0.0]))
    elbow = gc[..., 1]
    so_pos = _sigma_o(q[..., 3], geo, 1)
    so_neg = _sigma_o(q[..., 3], geo, -1)
    sigma_o = np.where((elbow > 0)[..., None, None], so_pos, so_neg)
    M = np.swapaxes(sigma_d0, -1, -2) @ Rs @ sigma_o
    psi = np.arctan2(M[..., 2, 1], M[..., 1, 1])
    return psi, gc
