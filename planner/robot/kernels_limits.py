"""Compiled (numba) kernel of the closed-form joint-limit Ψ sets of one prepared pose.

A port of `planner.robot.limits.joint_limit_sets` together with the parts of
`planner.core.sinusoid` and `planner.core.intervals` it uses (sinusoid pieces, the canonical
form `_canon`, union and intersection), operation for operation: the reference it is tested
against (equal to 1e-12). Imports numba: import lazily (as `planner.robot.self_motion` does).

Layouts of the sets and of the limit constants ``L``: `planner.robot.kernels_layout`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from planner.core.angle_kernels import wrap_angle_kernel
from planner.core.intervals import TOL
from planner.robot.kernels_layout import MAX_ARCS, MAX_PIECES, SET_W, STATUS
from planner.robot.limits import LIMIT_SLACK

#: Piece count that marks an overflowed set (propagated by every operation).
_BAD = float(MAX_PIECES + 1)
#: Overflow status of `joint_limit_sets` (more pieces than MAX_PIECES: never seen).
OVERFLOW = -1.0

_PI = math.pi
_TWO_PI = 2.0 * math.pi
_STOL = 1e-12  # sinusoid tolerance, as the defaults of sinusoid_geq / sinusoid_between
#: (i, k) of the numerator and denominator entries of R_S / R_W per joint form (see
#: `joint_limit_sets`): cosine type (r33 only), q1 / q5 (r23, r13), q3 / q7 (r32, r31).
_ENTRIES = np.array(((2, 2, 2, 2), (1, 2, 0, 2), (2, 1, 2, 0)), dtype=np.int64)


@njit(cache=True)
def _canon(buf: np.ndarray, n: int, tol: float, out: np.ndarray) -> None:
    """`intervals._canon` of the n pieces buf[i] = (lo, hi) -> set block out. Sorts buf."""
    if n == 0:
        out[0] = 0.0
        return
    for i in range(1, n):  # insertion sort, lexicographic as Python's tuple sort
        lo, hi = buf[i, 0], buf[i, 1]
        j = i - 1
        while j >= 0 and (buf[j, 0] > lo or (buf[j, 0] == lo and buf[j, 1] > hi)):
            buf[j + 1, 0] = buf[j, 0]
            buf[j + 1, 1] = buf[j, 1]
            j -= 1
        buf[j + 1, 0] = lo
        buf[j + 1, 1] = hi
    res = np.empty((n + 2, 2))
    m = 0
    clo, chi = buf[0, 0], buf[0, 1]
    if clo <= -_PI + tol:
        clo = -_PI
    for i in range(1, n):
        lo, hi = buf[i, 0], buf[i, 1]
        if lo <= chi + tol:
            if hi > chi:
                chi = hi
        else:
            res[m, 0] = clo
            res[m, 1] = chi
            m += 1
            clo, chi = lo, hi
    if chi >= _PI - tol:
        chi = _PI
    res[m, 0] = clo
    res[m, 1] = chi
    m += 1
    if res[m - 1, 0] >= _PI - tol:
        res[m - 1, 0] = _PI
        res[m - 1, 1] = _PI
    if res[0, 1] <= -_PI + tol:
        res[0, 0] = -_PI
        res[0, 1] = -_PI
    start = 0
    if res[0, 0] == -_PI:
        if res[m - 1, 1] != _PI:
            res[m, 0] = _PI
            res[m, 1] = _PI
            m += 1
    elif res[m - 1, 1] == _PI:
        start = -1  # insert (-pi, -pi) in front
    if m + (1 if start == -1 else 0) > MAX_PIECES:
        out[0] = _BAD
        return
    k = 1
    if start == -1:
        out[1] = -_PI
        out[2] = -_PI
        k = 3
    for i in range(m):
        out[k] = res[i, 0]
        out[k + 1] = res[i, 1]
        k += 2
    out[0] = float((k - 1) // 2)


@njit(cache=True)
def _set_full(out: np.ndarray) -> None:
    out[0] = 1.0
    out[1] = -_PI
    out[2] = _PI


@njit(cache=True)
def _is_full(a: np.ndarray) -> bool:
    return a[0] == 1.0 and a[1] == -_PI and a[2] == _PI


@njit(cache=True)
def _bad(a: np.ndarray) -> bool:
    return a[0] > MAX_PIECES


@njit(cache=True)
def _copy(a: np.ndarray, out: np.ndarray) -> None:
    if _bad(a):
        out[0] = _BAD
        return
    n = int(a[0])
    for i in range(1 + 2 * n):
        out[i] = a[i]


@njit(cache=True)
def _sin_pieces(r: float, phi: float, c: float, out: np.ndarray) -> bool:
    """`sinusoid._sinusoid_pieces` (tol 1e-12, atol 0) -> out; False for the full circle."""
    tol = _STOL
    if r <= 0.0 or r <= tol * abs(c):
        if c >= 0.0:
            return False
        out[0] = 0.0
        return True
    if c >= r - tol * r:
        return False
    if c < -r - tol * r:
        out[0] = 0.0
        return True
    buf = np.empty((2, 2))
    # one _canon call with n a variable (a constant n would compile a second specialisation)
    if c <= -r + tol * r:
        buf[0, 0] = phi
        buf[0, 1] = phi
        n = 1
    else:
        k = -c / r
        w = math.atan2(math.sqrt((1.0 - k) * (1.0 + k)), k)
        lo, hi = phi - w, phi + w
        if lo < -_PI:
            buf[0, 0], buf[0, 1] = -_PI, hi
            buf[1, 0], buf[1, 1] = lo + _TWO_PI, _PI
            n = 2
        elif hi > _PI:
            buf[0, 0], buf[0, 1] = -_PI, hi - _TWO_PI
            buf[1, 0], buf[1, 1] = lo, _PI
            n = 2
        else:
            buf[0, 0], buf[0, 1] = lo, hi
            n = 1
    _canon(buf, n, TOL, out)
    return True


@njit(cache=True)
def _intersect(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """`IntervalSet.intersection` of set blocks a, b -> out (out may be neither a nor b)."""
    if _bad(a) or _bad(b):
        out[0] = _BAD
        return
    na, nb = int(a[0]), int(b[0])
    if na == 0 or _is_full(b):
        _copy(a, out)
        return
    if nb == 0 or _is_full(a):
        _copy(b, out)
        return
    i = j = 0
    m = 0
    while i < na and j < nb:
        alo, ahi = a[1 + 2 * i], a[2 + 2 * i]
        blo, bhi = b[1 + 2 * j], b[2 + 2 * j]
        lo = alo if alo > blo else blo
        hi = ahi if ahi < bhi else bhi
        if lo <= hi:
            if m == MAX_PIECES:
                out[0] = _BAD
                return
            out[1 + 2 * m] = lo
            out[2 + 2 * m] = hi
            m += 1
        if ahi < bhi:
            i += 1
        else:
            j += 1
    out[0] = float(m)


@njit(cache=True)
def _union(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """`IntervalSet.union` of set blocks a, b -> out (out may be neither a nor b)."""
    if _bad(a) or _bad(b):
        out[0] = _BAD
        return
    na, nb = int(a[0]), int(b[0])
    if nb == 0 or _is_full(a):
        _copy(a, out)
        return
    if na == 0 or _is_full(b):
        _copy(b, out)
        return
    buf = np.empty((na + nb, 2))
    for i in range(na):
        buf[i, 0], buf[i, 1] = a[1 + 2 * i], a[2 + 2 * i]
    for j in range(nb):
        buf[na + j, 0], buf[na + j, 1] = b[1 + 2 * j], b[2 + 2 * j]
    _canon(buf, na + nb, TOL, out)


@njit(cache=True)
def _geq(a: float, b: float, c: float, out: np.ndarray) -> None:
    """`sinusoid_geq(a, b, c)` -> out."""
    if not _sin_pieces(math.hypot(a, b), math.atan2(a, b), c, out):
        _set_full(out)


@njit(cache=True, inline="always")  # one call site: inlined, no compile of its own
def _between(a: float, b: float, c: float, lo: float, hi: float, out: np.ndarray) -> None:
    """`sinusoid_between(a, b, c, lo, hi)` for finite lo <= hi -> out."""
    r = math.hypot(a, b)
    phi = math.atan2(a, b)
    _set_full(out)
    if not _sin_pieces(r, phi, c - lo, out):
        _set_full(out)
    tmp = np.empty(SET_W)
    if _sin_pieces(r, math.atan2(-a, -b), hi - c, tmp):
        res = np.empty(SET_W)
        _intersect(out, tmp, res)
        _copy(res, out)


@njit(cache=True, inline="always")  # one call site: inlined, no compile of its own
def _cosine_joint(
    a: float, b: float, c: float, L: np.ndarray, j: int, sign: float, out: np.ndarray
) -> None:
    """`limits._cosine_joint`: {Ψ: sign acos(a sinΨ + b cosΨ + c) in the limit} -> out."""
    base = 1 if sign > 0 else 2 + 2 * MAX_ARCS
    n = int(L[j, base])
    out[0] = 0.0
    piece = np.empty(SET_W)
    res = np.empty(SET_W)
    for i in range(n):
        c_lo, c_hi = L[j, base + 1 + 2 * i], L[j, base + 2 + 2 * i]
        _between(a, b, c, c_lo - 1e-15, c_hi + 1e-15, piece)
        _union(out, piece, res)
        _copy(res, out)


@njit(cache=True, inline="always")  # one call site: inlined, no compile of its own
def _tangent_joint(
    an: float,
    bn: float,
    cn: float,
    ad: float,
    bd: float,
    cd: float,
    L: np.ndarray,
    j: int,
    out: np.ndarray,
) -> None:
    """`limits._tangent_joint`: {Ψ: atan2(fn(Ψ), fd(Ψ)) in the limit} -> out."""
    n = int(L[j, 1])
    out[0] = 0.0
    left = np.empty(SET_W)
    right = np.empty(SET_W)
    piece = np.empty(SET_W)
    res = np.empty(SET_W)
    for i in range(n):
        c1, s1, c2, s2 = L[j, 2 + 5 * i], L[j, 3 + 5 * i], L[j, 4 + 5 * i], L[j, 5 + 5 * i]
        _geq(c1 * an - s1 * ad, c1 * bn - s1 * bd, c1 * cn - s1 * cd, left)
        _geq(s2 * ad - c2 * an, s2 * bd - c2 * bn, s2 * cd - c2 * cn, right)
        if L[j, 6 + 5 * i] == 0.0:
            _intersect(left, right, piece)
        else:
            _union(left, right, piece)
        if i == 0:
            _copy(piece, out)
        else:
            _union(out, piece, res)
            _copy(res, out)


@njit(cache=True)
def _entry(P: np.ndarray, r: int, wrist: bool, i: int, k: int) -> tuple[float, float, float]:
    """(sin, cos, const) coefficients of entry (i, k) of R_S or R_W (`limits._entries`)."""
    if wrist:  # u, v, w = rx, ry, rz; x, y, z = px, py, pz; rows from p, columns from r
        u, v, w = P[r, 28 + k], P[r, 31 + k], P[r, 34 + k]
        x, y, z = P[r, 19 + i], P[r, 22 + i], P[r, 25 + i]
        return (y * w - z * v, y * v + z * w, x * u)
    # u, v, w = dx, dy, dz (rows); x, y, z = ox, oy, oz (columns)
    u, v, w = P[r, 10 + i], P[r, 13 + i], P[r, 16 + i]
    x, y, z = P[r, 1 + k], P[r, 4 + k], P[r, 7 + k]
    return (w * y - v * z, v * y + w * z, u * x)


@njit(cache=True)
def joint_limit_sets(
    P: np.ndarray, r: int, arm: float, wrist: float, L: np.ndarray, out: np.ndarray
) -> None:
    """Per-joint Ψ sets of prepared row r of P and their intersection -> out (8, SET_W).

    Rows 0..6 are joints 1..7, row 7 the set keeping all joints within limits (eq. 34). On a
    pose that is not prepared (STATUS != 0) or a set overflowing MAX_PIECES, out[7, 0] is NaN
    or OVERFLOW.
    """
    out[:, 0] = 0.0
    if P[r, STATUS] != 0.0:
        out[7, 0] = math.nan
        return
    for j in range(7):
        kind = L[j, 0]
        o = out[j]
        if kind == 0.0:
            _set_full(o)
        elif kind == 1.0:
            d = L[j, 3] * (P[r, 0] - L[j, 4])
            q4 = wrap_angle_kernel(d)
            if L[j, 1] - LIMIT_SLACK <= q4 <= L[j, 2] + LIMIT_SLACK:
                _set_full(o)
            else:
                o[0] = 0.0
        else:
            on_w = j > 3
            sign = wrist if on_w else arm
            # 0: cosine type (r33); 1: q1 = atan2(sign r23, sign r13); 2: q3 = atan2(sign r32,
            # -sign r31). The entry indices come from a table, not constants: constant arguments
            # would compile one specialisation of _entry per (i, k).
            form = 0 if kind == 2.0 else (1 if (j == 0 or j == 4) else 2)
            an, bn, cn = _entry(P, r, on_w, _ENTRIES[form, 0], _ENTRIES[form, 1])
            if form == 0:
                _cosine_joint(an, bn, cn, L, j, sign, o)
            else:
                ad, bd, cd = _entry(P, r, on_w, _ENTRIES[form, 2], _ENTRIES[form, 3])
                s2 = sign if form == 1 else -sign
                _tangent_joint(sign * an, sign * bn, sign * cn, s2 * ad, s2 * bd, s2 * cd, L, j, o)
        if _bad(o):
            out[7, 0] = OVERFLOW
            return
    total = out[7]
    _set_full(total)
    res = np.empty(SET_W)
    for j in range(7):
        if total[0] == 0.0:
            break
        _intersect(total, out[j], res)
        _copy(res, total)
