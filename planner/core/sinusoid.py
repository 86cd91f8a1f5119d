"""Exact solution sets of sinusoid inequalities a sinΨ + b cosΨ + c >= 0 (paper eq. 30)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

# canonical_pieces and IntervalSet.from_canonical build sets from pieces already in canonical
# form (no re-check).
from planner.core.angles import PI, TWO_PI
from planner.core.interval_pieces import TOL, Piece, canonical_pieces
from planner.core.intervals import IntervalSet
from planner.errors import InputError

__all__ = ["sinusoid_between", "sinusoid_geq", "sinusoid_geq_batch"]


def _sinusoid_pieces(
    r: float, phi: float, c: float, tol: float, atol: float
) -> tuple[Piece, ...] | None:
    """Canonical pieces of {R cos(psi - phi) + c >= 0}; None for the full circle."""
    if r <= atol or r <= tol * abs(c):
        return None if c >= 0.0 else ()
    if c >= r - tol * r:
        return None
    if c < -r - tol * r:
        return ()
    if c <= -r + tol * r:
        return canonical_pieces([(phi, phi)], TOL)
    k = -c / r
    w = math.atan2(math.sqrt((1.0 - k) * (1.0 + k)), k)  # acos(k), stable near ±1
    lo, hi = phi - w, phi + w
    if lo < -PI:
        pieces = [(-PI, hi), (lo + TWO_PI, PI)]
    elif hi > PI:
        pieces = [(-PI, hi - TWO_PI), (lo, PI)]
    else:
        pieces = [(lo, hi)]
    return canonical_pieces(pieces, TOL)


def _check_coeffs(a: float, b: float, c: float) -> None:
    for name, v in (("a", a), ("b", b), ("c", c)):
        if not math.isfinite(v):
            raise InputError(f"{name}: expected a finite coefficient, got {v!r}")


def sinusoid_geq(
    a: float, b: float, c: float, tol: float = 1e-12, atol: float = 0.0
) -> IntervalSet:
    """Exact set {psi in [-pi, pi] : a sin(psi) + b cos(psi) + c >= 0}.

    With ``R = hypot(a, b)`` and ``phi = atan2(a, b)`` the function is ``R cos(psi - phi) + c``,
    so the set is the arc ``phi ± acos(k)``, ``k = -c / R``; the half-width is computed as
    ``atan2(sqrt((1 - k)(1 + k)), k)``, which keeps full precision near tangency.
    Degenerate cases:

    * ``R <= atol`` or ``R <= tol * |c|`` (constant function): full if ``c >= 0`` else empty.
    * ``c >= R (1 - tol)``: full circle (a touching minimum counts as inside).
    * ``c < -R (1 + tol)``: empty.
    * ``|c + R| <= tol R``: the single touching point ``phi``.

    So the result is exact except within the relative tolerance `tol` of tangency, where
    arcs narrower than about ``2 sqrt(2 tol)`` are snapped to a point or gaps to nothing.

    Args:
        a, b, c: coefficients (any consistent unit of the function value).
        tol: relative tolerance on ``|c| - R`` for the tangent cases.
        atol: absolute amplitude below which the function counts as constant.

    Raises:
        InputError: a coefficient is not finite.
    """
    a, b, c = float(a), float(b), float(c)
    _check_coeffs(a, b, c)
    p = _sinusoid_pieces(math.hypot(a, b), math.atan2(a, b), c, tol, atol)
    return IntervalSet.full() if p is None else IntervalSet.from_canonical(p)


def sinusoid_between(
    a: float,
    b: float,
    c: float,
    lo: float,
    hi: float,
    tol: float = 1e-12,
    atol: float = 0.0,
) -> IntervalSet:
    """Exact set {psi : lo <= a sin(psi) + b cos(psi) + c <= hi} (paper eq. 30).

    `lo` may be -inf and `hi` +inf for a one-sided bound. Tolerances as in `sinusoid_geq`.

    Raises:
        InputError: a coefficient or bound is nan, or ``lo > hi``.
    """
    a, b, c, lo, hi = float(a), float(b), float(c), float(lo), float(hi)
    _check_coeffs(a, b, c)
    if math.isnan(lo) or math.isnan(hi) or lo > hi:
        raise InputError(f"lo, hi: expected lo <= hi, got lo={lo!r}, hi={hi!r}")
    r = math.hypot(a, b)
    phi = math.atan2(a, b)
    out = IntervalSet.full()
    if lo != -math.inf:
        if lo == math.inf:
            return IntervalSet.empty()
        p = _sinusoid_pieces(r, phi, c - lo, tol, atol)
        if p is not None:
            out = IntervalSet.from_canonical(p)
    if hi != math.inf:
        if hi == -math.inf:
            return IntervalSet.empty()
        # f <= hi  <=>  -a sin(psi) - b cos(psi) + (hi - c) >= 0
        p = _sinusoid_pieces(r, math.atan2(-a, -b), hi - c, tol, atol)
        if p is not None:
            out = out.intersection(IntervalSet.from_canonical(p))
    return out


def sinusoid_geq_batch(
    a: ArrayLike, b: ArrayLike, c: ArrayLike, tol: float = 1e-12, atol: float = 0.0
) -> list[IntervalSet]:
    """`sinusoid_geq` over broadcast arrays of coefficients, flattened in C order.

    The boundaries are computed with numpy in one pass and equal the scalar ones to
    rounding; the case decisions are the same as in `sinusoid_geq`.

    Raises:
        InputError: a coefficient is not finite or the arrays do not broadcast.
    """
    try:
        aa, bb, cc = (
            np.ravel(v) for v in np.broadcast_arrays(*(np.asarray(x, float) for x in (a, b, c)))
        )
    except ValueError as exc:
        raise InputError(f"a, b, c: coefficient arrays do not broadcast ({exc})") from None
    if not (np.isfinite(aa).all() and np.isfinite(bb).all() and np.isfinite(cc).all()):
        raise InputError("a, b, c: expected finite coefficients, got nan or inf")
    r = np.hypot(aa, bb)
    phi = np.arctan2(aa, bb)
    tr = tol * r
    const = (r <= atol) | (r <= tol * np.abs(cc))
    full = np.where(const, cc >= 0.0, cc >= r - tr)
    empty = np.where(const, cc < 0.0, cc < -r - tr)
    point = ~const & ~full & ~empty & (cc <= -r + tr)
    with np.errstate(invalid="ignore", divide="ignore"):
        k = -cc / r
        w = np.arctan2(np.sqrt(np.maximum((1.0 - k) * (1.0 + k), 0.0)), k)
    lo = phi - w
    hi = phi + w
    out: list[IntervalSet] = []
    make = IntervalSet.from_canonical
    for k in range(aa.size):
        if full[k]:
            out.append(IntervalSet.full())
        elif empty[k]:
            out.append(IntervalSet.empty())
        elif point[k]:
            ph = float(phi[k])
            out.append(make(canonical_pieces([(ph, ph)], TOL)))
        else:
            lk, hk = float(lo[k]), float(hi[k])
            if lk < -PI:
                pieces = [(-PI, hk), (lk + TWO_PI, PI)]
            elif hk > PI:
                pieces = [(-PI, hk - TWO_PI), (lk, PI)]
            else:
                pieces = [(lk, hk)]
            out.append(make(canonical_pieces(pieces, TOL)))
    return out
