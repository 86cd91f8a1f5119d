"""Closed-form arm-angle sets that keep every joint within its limits (paper section III).

For a tool pose and a configuration, R_S(Ψ) = A_s sinΨ + B_s cosΨ + C_s (eq. 27) and likewise
R_W(Ψ), so every entry of either matrix is a sinusoid of Ψ. Then, exactly:

* cosine-type joints q2, q6 (eq. 29): q = sign · acos(r33) lies in a limit arc iff r33 lies
  between the cosines of the arc's ends, intersected with the half circle of the sign:
  ``lo <= a sinΨ + b cosΨ + c <= hi``, solved by `sinusoid_between` (eq. 30);
* tangent-type joints q1, q3, q5, q7 (eqs. 31-33): q = atan2(f_n, f_d) lies in the arc
  [β1, β2] iff the vector v = (f_d, f_n) lies in the cone between u1 = (cos β1, sin β1) and
  u2 = (cos β2, sin β2): cross(u1, v) >= 0 and cross(v, u2) >= 0 for an arc no wider than pi,
  either one for a wider arc. Both cross products are sinusoids of Ψ, so this replaces the case
  analysis of Table 4 / eq. 33 (signs of f_n, f_d) by two sinusoid inequalities. Where f_n and
  f_d vanish together (a stationary, singular Ψ at which the joint angle jumps by pi) both
  products vanish: the single point belongs to the boundary of the set, never to a gap;
* q4 does not depend on Ψ: the whole circle or nothing.

Limits are mapped into the canonical chain first (q_canonical = sign · q_urdf + offset), so
asymmetric limits and reversed axes (Drake's joint 4) need no special case.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from planner.core.angles import wrap_angle
from planner.core.intervals import IntervalSet, arc
from planner.core.sinusoid import sinusoid_between, sinusoid_geq
from planner.robot.ik import GC
from planner.robot.ik_scalar import ScalarTerms

_HALF = {1: IntervalSet([(0.0, math.pi)]), -1: IntervalSet([(-math.pi, 0.0)])}

#: Slack [rad] by which every limit is widened in the tests of this module, and within which the
#: IK sets a joint just past a limit onto it: a joint exactly on its limit, recomputed from its
#: own pose, carries the IK's rounding (up to ~1e-13 rad measured, far above one ulp), and must
#: not be lost to it. 1e-12 rad is 1e-12 m at 1 m: rounding, not motion.
LIMIT_SLACK = 1e-12
Coef = tuple[float, float, float]


@dataclass(frozen=True)
class JointLimits:
    """A robot's position limits as the limit sets need them, with their canonical arcs.

    Attributes:
        lower, upper: (7,) URDF joint limits [rad].
        sign, offset: (7,) map onto the canonical chain, q_canonical = sign * q_urdf + offset.
        arcs: per joint, the limit as an arc of the canonical angle; None if unlimited
            (computed once, from the other fields).
    """

    lower: tuple[float, ...]
    upper: tuple[float, ...]
    sign: tuple[float, ...]
    offset: tuple[float, ...]
    arcs: tuple[IntervalSet | None, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        for name in ("lower", "upper", "sign", "offset"):  # accept any sequences of numbers
            object.__setattr__(self, name, tuple(float(v) for v in getattr(self, name)))
        arcs = _limit_arcs(self.lower, self.upper, self.sign, self.offset)
        object.__setattr__(self, "arcs", arcs)

    def canonical_arc(self, j: int) -> IntervalSet | None:
        """Limit of URDF joint j (0-based) as an arc of the canonical angle; None if unlimited."""
        return self.arcs[j]


def _limit_arcs(
    lower: tuple[float, ...],
    upper: tuple[float, ...],
    sign: tuple[float, ...],
    offset: tuple[float, ...],
) -> tuple[IntervalSet | None, ...]:
    out: list[IntervalSet | None] = []
    for j in range(7):
        lo, hi = lower[j], upper[j]
        s, o = sign[j], offset[j]
        if hi - lo >= 2.0 * math.pi:
            out.append(None)
        else:
            e = LIMIT_SLACK
            out.append(arc(lo + o - e, hi + o + e) if s > 0 else arc(o - hi - e, o - lo + e))
    return tuple(out)


def _cosine_joint(coef: Coef, sign: int, lim: IntervalSet) -> IntervalSet:
    """{Ψ: sign · acos(a sinΨ + b cosΨ + c) in lim} (eqs. 29-30)."""
    out = IntervalSet.empty()
    for lo, hi in (lim & _HALF[sign]).intervals:
        # q = sign acos(r); acos is decreasing, so q in [lo, hi] iff r in [cos, cos] of the ends.
        c_lo, c_hi = sorted((math.cos(lo), math.cos(hi)))
        out = out | sinusoid_between(*coef, c_lo - 1e-15, c_hi + 1e-15)
    return out


def _tangent_joint(fn: Coef, fd: Coef, lim: IntervalSet) -> IntervalSet:
    """{Ψ: atan2(fn(Ψ), fd(Ψ)) in lim} for sinusoids fn, fd (eqs. 31-33)."""
    out: IntervalSet | None = None
    an, bn, cn = fn
    ad, bd, cd = fd
    for b1, b2 in lim.arcs():
        width = (b2 - b1) % (2.0 * math.pi)
        c1, s1, c2, s2 = math.cos(b1), math.sin(b1), math.cos(b2), math.sin(b2)
        # cross(u1, v) >= 0 and cross(v, u2) >= 0, v = (fd, fn)
        left = sinusoid_geq(c1 * an - s1 * ad, c1 * bn - s1 * bd, c1 * cn - s1 * cd)
        right = sinusoid_geq(s2 * ad - c2 * an, s2 * bd - c2 * bn, s2 * cd - c2 * cn)
        piece = (left & right) if width <= math.pi else (left | right)
        out = piece if out is None else out | piece
    return IntervalSet.empty() if out is None else out


def _entries(t: ScalarTerms, which: str) -> dict[tuple[int, int], Coef]:
    """(sin, cos, const) coefficients of the entries (i, k) of R_S or R_W that the joints use."""
    if which == "s":
        u, v, w, x, y, z = t.dx, t.dy, t.dz, t.ox, t.oy, t.oz
    else:
        u, v, w, x, y, z = t.rx, t.ry, t.rz, t.px, t.py, t.pz
    if which == "w":  # R_W = p r^T: rows come from p, columns from r
        return {
            (i, k): (y[i] * w[k] - z[i] * v[k], y[i] * v[k] + z[i] * w[k], x[i] * u[k])
            for i, k in ((2, 2), (1, 2), (0, 2), (2, 1), (2, 0))
        }
    return {
        (i, k): (w[i] * y[k] - v[i] * z[k], v[i] * y[k] + w[i] * z[k], u[i] * x[k])
        for i, k in ((2, 2), (1, 2), (0, 2), (2, 1), (2, 0))
    }


def joint_limit_sets(limits: JointLimits, terms: ScalarTerms, gc: GC) -> dict[int, IntervalSet]:
    """Per-joint Ψ sets {1: ..., 7: ...} for one pose given its arm-angle terms (unbatched)."""
    ent = {"s": _entries(terms, "s"), "w": _entries(terms, "w")}

    def coef(which: str, i: int, k: int, sign: float) -> Coef:
        a, b, c = ent[which][i, k]
        return sign * a, sign * b, sign * c

    arcs = limits.arcs
    out: dict[int, IntervalSet] = {}
    for j in range(7):
        lim = arcs[j]
        if lim is None:
            out[j + 1] = IntervalSet.full()
        elif j == 3:
            q4 = wrap_angle(float(limits.sign[3] * (terms.q4 - limits.offset[3])))
            ok = limits.lower[3] - LIMIT_SLACK <= q4 <= limits.upper[3] + LIMIT_SLACK
            out[4] = IntervalSet.full() if ok else IntervalSet.empty()
        else:
            which = "s" if j < 3 else "w"
            sign = gc.arm if j < 3 else gc.wrist
            if j in (1, 5):  # cosine type: r33
                out[j + 1] = _cosine_joint(ent[which][2, 2], sign, lim)
            elif j in (0, 4):  # q1 = atan2(sign r23, sign r13)
                out[j + 1] = _tangent_joint(coef(which, 1, 2, sign), coef(which, 0, 2, sign), lim)
            else:  # q3 = atan2(sign r32, -sign r31)
                out[j + 1] = _tangent_joint(coef(which, 2, 1, sign), coef(which, 2, 0, -sign), lim)
    return out


def joint_limit_intervals(
    limits: JointLimits, terms: ScalarTerms, gc: GC, per_joint: bool = False
) -> Any:
    """Exact Ψ set keeping all joints within limits for one pose, given its arm-angle terms.

    Args:
        limits: the robot's joint limits.
        terms: `ik_scalar.terms_scalar` of the canonical flange pose for gc's elbow sign.
        gc: configuration (arm, elbow, wrist), each ±1.
        per_joint: return {1: IntervalSet, ..., 7: IntervalSet} instead of their intersection.

    Returns:
        IntervalSet of Ψ [rad] (eq. 34) or the per-joint dict.
    """
    sets = joint_limit_sets(limits, terms, gc)
    if per_joint:
        return sets
    return IntervalSet.intersect_all(sets.values())
