"""Per-pair Lipschitz bounds of pair distances in Ψ: relative twists, shape radii, joint rates.

Why these bounds hold
---------------------
For a fixed tip pose, every link moves with Ψ as a rotation about the shoulder centre S or the
wrist centre W (all seven joint axes pass through S, E or W, and q4 is fixed). Writing the
joint axes at the current Ψ as lines L1, L2, L3 (through S), L5, L6, L7 (through W) and SW
(through S along the unit S->W direction u), the twists of the links per unit Ψ are

* fixed group (links 0, 7, obstacles): 0;  swing group (links 3, 4): u·SW;
* link 1: q1'·L1;  link 2: q1'·L1 + q2'·L2 = u·SW - q3'·L3;
* link 5: u·SW + q5'·L5 = -q6'·L6 - q7'·L7;  link 6: -q7'·L7 = u·SW + q5'·L5 + q6'·L6

(from u = q1' z1 + q2' y2 + q3' z3 at the shoulder and -u = q5' z5 + q6' y6 + q7' z7 at the
wrist). A pair's distance only depends on the relative placement of its members, so its rate
is at most the speed of the points of either member under the *relative* twist (the difference
of the two twists, written in any of the forms above; equal terms cancel, e.g. link 2 against
the swing group moves by q3'·L3 only). A term c·L moves a point p at speed |c|·dist(p, L), so a
form's bound is Σ |c| ρ(L) with ρ(L) the largest distance of the member's points from L: exact
shape radii when L is fixed relative to the member (`shape_line_radius`), else the largest
distance from S or W (fixed relative to the member), which bounds the distance from any line
through that point. The bound of the pair is the least over the forms and the two members.

Joint rates: with A, B, C the axes of an Euler triple (B ⊥ A, B ⊥ C, A·C = cos q2),
ω = a' A + b' B + c' C gives a' = ω·(B×C)/sin θ, c' = ω·(A×B)/sin θ, b' = ω·B, θ = |q2|. At the
shoulder ω = u with fixed angles to A = z1 (base axis) and to C = z3 (the upper arm); at the
wrist ω = -u with fixed angles to A = z5 (the forearm) and C = z7 (the flange axis). Hence
|b'| <= min(sin α_A, sin α_C), |a'| <= min(sin α_C / sin θ, |cos α_A| + sin α_A |cot θ|) and
|c'| <= min(sin α_A / sin θ, |cos α_C| + sin α_C |cot θ|). Over a window |ΔΨ| <= h, θ moves by
at most |b'|·h, so the least sin θ over the window gives bounds valid on the whole window (an
unbounded rate, when the window reaches θ = 0 or π, is represented by `HUGE`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from planner.core.types import FloatArray
from planner.errors import PlannerError

#: Rate symbols of the weight vectors: the swing rate (1) and the joint rates q1', ..., q7'.
SYMBOLS = ("u", "q1", "q2", "q3", "q5", "q6", "q7")
#: Lines of the twists: joint axes 1, 2, 3 (through S), 5, 6, 7 (through W) and the S-W line.
LINES = ("L1", "L2", "L3", "L5", "L6", "L7", "SW")
#: Window fractions at which a query's certified radius is tried: half, half/4, half/16, half/64.
RADIUS_FRACTIONS = (1.0, 0.25, 0.0625, 0.015625)
#: Stand-in for an unbounded joint rate (a window reaching the singularity): certified radii
#: become e / (HUGE * w), i.e. nothing beyond the sample itself.
HUGE = 1e30

THROUGH_S = {"L1", "L2", "L3", "SW"}
THROUGH_W = {"L5", "L6", "L7", "SW"}
#: Motion group of each carrier link.
GROUP = {0: "F", 7: "F", 3: "S", 4: "S", 1: "1", 2: "2", 5: "5", 6: "6"}
#: Lines fixed relative to each group (the fixed group sees every world-fixed line).
FIXED_LINES = {
    "F": {"L1", "L7", "SW"},
    "1": {"L1", "L2"},
    "2": {"L2", "L3"},
    "S": {"L3", "L5", "SW"},
    "5": {"L5", "L6"},
    "6": {"L6", "L7"},
}
HAS_S = {"F", "1", "2", "S"}
HAS_W = {"F", "S", "5", "6"}
Term = tuple[str, str]
#: The equivalent forms of each group's twist: {(symbol, line): sign}.
TWISTS: dict[str, tuple[dict[Term, int], ...]] = {
    "F": ({},),
    "1": ({("q1", "L1"): 1},),
    "2": ({("q1", "L1"): 1, ("q2", "L2"): 1}, {("u", "SW"): 1, ("q3", "L3"): -1}),
    "S": ({("u", "SW"): 1},),
    "5": ({("u", "SW"): 1, ("q5", "L5"): 1}, {("q6", "L6"): -1, ("q7", "L7"): -1}),
    "6": ({("q7", "L7"): -1}, {("u", "SW"): 1, ("q5", "L5"): 1, ("q6", "L6"): 1}),
}


class PairForms(NamedTuple):
    """Bound forms of the scanned pairs, fixed per model.

    Attributes:
        body: (F,) robot geometry whose points a form bounds.
        coef: (F, 7 symbols, 7 lines) |coefficient| of each (rate, line) term.
        starts: (n_pairs,) index of each scanned pair's first form (its forms are contiguous,
            at least one per pair).
        n_pairs: number of scanned pairs.
        lines: indices (into `LINES`) of the lines some form uses.
    """

    body: np.ndarray
    coef: FloatArray
    starts: np.ndarray
    n_pairs: int
    lines: np.ndarray


def relative_terms(ga: str, gb: str) -> list[dict[Term, int]]:
    """Every form of the twist of group gb relative to group ga (zero terms dropped)."""
    out: list[dict[Term, int]] = []
    for ta in TWISTS[ga]:
        for tb in TWISTS[gb]:
            d = dict(tb)
            for k, v in ta.items():
                d[k] = d.get(k, 0) - v
            d = {k: v for k, v in d.items() if v != 0}
            if d not in out:
                out.append(d)
    return out


def pair_forms(
    groups: Sequence[str], members: Sequence[tuple[int, int]], n_robot: int
) -> PairForms:
    """The bound forms of pairs (a, b) of objects with the given motion groups.

    Args:
        groups: motion group of every object (robot geometries, then obstacle pieces "F").
        members: (a, b) object indices per scanned pair.
        n_robot: number of robot geometries (objects >= n_robot are obstacle pieces, whose
            points are never used: they may be large).
    """
    body: list[int] = []
    coef: list[FloatArray] = []
    starts: list[int] = []
    for a, b in members:
        starts.append(len(body))
        for terms in relative_terms(groups[a], groups[b]):
            for k in (a, b):
                if k >= n_robot:
                    continue
                c = np.zeros((len(SYMBOLS), len(LINES)))
                for (sym, line), v in terms.items():
                    c[SYMBOLS.index(sym), LINES.index(line)] += abs(v)
                body.append(k)
                coef.append(c)
        if len(body) == starts[-1]:
            raise PlannerError(f"pair {(a, b)} has no robot member to bound")
    coefs = np.array(coef).reshape(-1, len(SYMBOLS), len(LINES))
    return PairForms(
        np.array(body, dtype=np.int64),
        coefs,
        np.array(starts, dtype=np.int64),
        len(members),
        np.flatnonzero(coefs.sum(axis=(0, 1)) > 0),
    )


def form_weights(forms: PairForms, radii: FloatArray) -> FloatArray:
    """Per form, its weight on each rate symbol [m]: (F, 7); form bound = weights · rates."""
    if forms.body.size == 0:
        return np.zeros((0, len(SYMBOLS)))
    return np.einsum("fsl,fl->fs", forms.coef, radii[forms.body])


# ------------------------------------------------------------------------------ joint rates


class RateAngles(NamedTuple):
    """The fixed angles between u and the Euler axes of one pose, and θ(Ψ) of each triple.

    Attributes:
        shoulder: (|cos|, sin) of the angle of u to z1 and to z3; wrist: to z5 and to z7.
        shoulder_cos, wrist_cos: (a, b, c) with cos q2 = a + b cos Ψ + c sin Ψ (resp. cos q6):
            z3 and z5 turn about u with Ψ while z1 and z7 stay fixed.
    """

    shoulder: tuple[tuple[float, float], tuple[float, float]]
    wrist: tuple[tuple[float, float], tuple[float, float]]
    shoulder_cos: tuple[float, float, float]
    wrist_cos: tuple[float, float, float]

    def flat(self) -> FloatArray:
        """The 14 numbers of the compiled kernel, in field order."""
        (a, b), (c, d) = self.shoulder
        (e, f), (g, h) = self.wrist
        return np.array([a, b, c, d, e, f, g, h, *self.shoulder_cos, *self.wrist_cos])


def rate_angles(
    u: FloatArray, z1: FloatArray, z3: FloatArray, z5: FloatArray, z7: FloatArray
) -> RateAngles:
    """The `RateAngles` of unit S->W direction u and unit joint axes at Ψ = 0 (world frame).

    Rot(u, Ψ) v · w = (u·v)(u·w) + cos Ψ (v·w - (u·v)(u·w)) + sin Ψ (u × v)·w gives θ(Ψ).
    """

    def cs(a: FloatArray) -> tuple[float, float]:
        c = min(1.0, abs(float(u @ a)))
        return c, math.sqrt(max(0.0, 1.0 - c * c))

    def cosine(v: FloatArray, w: FloatArray) -> tuple[float, float, float]:
        a = float(u @ v) * float(u @ w)
        return a, float(v @ w) - a, float(np.cross(u, v) @ w)

    return RateAngles((cs(z1), cs(z3)), (cs(z5), cs(z7)), cosine(z3, z1), cosine(z5, z7))


#: Margin on cos² θ of the sinusoid window bound (rounding of the IK against the formula).
COS2_MARGIN = 1e-12


def _sin_window(
    abc: tuple[float, float, float], psi: FloatArray, h: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Over Ψ in [psi - h, psi + h]: a lower bound on sin θ and the largest |d cos θ / dΨ|,
    from cos θ = a + ρ cos(Ψ - φ) (M, H each)."""
    a, b, c = abc
    rho, phi = math.hypot(b, c), math.atan2(c, b)
    x0 = psi[:, None] - h - phi
    x1 = psi[:, None] + h - phi
    two_pi = 2.0 * math.pi

    def contains(offset: float, period: float) -> np.ndarray:
        # whether [x0, x1] contains offset + k * period for some integer k
        return np.floor((x1 - offset) / period) * period + offset >= x0

    cmax = np.where(contains(0.0, two_pi), 1.0, np.maximum(np.cos(x0), np.cos(x1)))
    cmin = np.where(contains(math.pi, two_pi), -1.0, np.minimum(np.cos(x0), np.cos(x1)))
    m2 = np.maximum((a + rho * cmin) ** 2, (a + rho * cmax) ** 2) + COS2_MARGIN
    smax = np.where(
        contains(0.5 * math.pi, math.pi), 1.0, np.maximum(np.abs(np.sin(x0)), np.abs(np.sin(x1)))
    )
    return np.sqrt(np.maximum(0.0, 1.0 - m2)), rho * smax


def _triple(
    ang: tuple[tuple[float, float], tuple[float, float]],
    abc: tuple[float, float, float],
    theta: FloatArray,
    psi: FloatArray,
    h: FloatArray,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Window bounds (|a'|, |b'|, |c'|) of one Euler triple at θ (M,), Ψ (M,) over half-widths
    h (M, H): sin θ is bounded below both through |θ'| <= |b'| and through θ(Ψ), and
    |b'| = |θ'| = |d cos θ / dΨ| / sin θ."""
    (ca, sa), (cc, sc) = ang
    rb = min(sa, sc)
    lo = theta[:, None] - rb * h
    hi = theta[:, None] + rb * h
    s = np.minimum(np.sin(np.clip(lo, 0.0, math.pi)), np.sin(np.clip(hi, 0.0, math.pi)))
    s = np.where((lo <= 0.0) | (hi >= math.pi), 0.0, s)
    s_cos, dcos = _sin_window(abc, psi, h)
    s = np.maximum(s, s_cos)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.where(s > 0.0, 1.0 / s, HUGE)
        cot = np.where(s > 0.0, np.sqrt(np.maximum(0.0, 1.0 - s * s)) / s, HUGE)
    ra = np.minimum(np.minimum(sc * inv, ca + sa * cot), HUGE)
    rc = np.minimum(np.minimum(sa * inv, cc + sc * cot), HUGE)
    rbw = np.minimum(rb, dcos * inv)
    return ra, rbw, rc


def rate_table(
    angles: RateAngles, th_s: FloatArray, th_w: FloatArray, psi: FloatArray, h: FloatArray
) -> FloatArray:
    """Bounds of the rates of `SYMBOLS` over windows (M, H, 7) [rad/rad].

    Args:
        angles: the pose's `RateAngles`.
        th_s, th_w: (M,) |q2| and |q6| [rad] at the window centres psi (M,) [rad].
        h: (M, H) window half-widths [rad].
    """
    h = np.asarray(h, dtype=float)
    psi = np.asarray(psi, dtype=float)
    r1, r2, r3 = _triple(angles.shoulder, angles.shoulder_cos, np.asarray(th_s, float), psi, h)
    r5, r6, r7 = _triple(angles.wrist, angles.wrist_cos, np.asarray(th_w, float), psi, h)
    return np.stack([np.ones_like(r1), r1, r2, r3, r5, r6, r7], axis=-1)


def pair_speeds(forms: PairForms, weights: FloatArray, rates: FloatArray) -> FloatArray:
    """Speed bounds [m/rad] of every scanned pair per window: (M, H, n_pairs).

    Args:
        forms: the model's `PairForms`; weights: `form_weights` of the pose (F, 7).
        rates: `rate_table` (M, H, 7).
    """
    M, H = rates.shape[:2]
    per_form = rates.reshape(M * H, -1) @ weights.T  # (M H, F)
    return np.minimum.reduceat(per_form, forms.starts, axis=1).reshape(M, H, forms.n_pairs)
