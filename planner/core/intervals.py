"""Closed arm-angle sets on the circle [-pi, pi]: IntervalSet and its algebra.

This module is over 400 lines on purpose: it is one immutable class (normalisation of pieces
across the ±pi seam, set algebra, measures, distances, arcs and sampling) whose methods share
the same private representation; splitting them across files would scatter one idea.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Sequence
from typing import Any, Union, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner.core.types import real_scalar
from planner.errors import InputError

__all__ = [
    "TOL",
    "IntervalSet",
    "arc",
    "wrap_angle",
]

PI = math.pi
TWO_PI = 2.0 * math.pi

#: Default merge tolerance [rad]: pieces closer than this are joined, ends this close to ±pi
#: are snapped onto the seam.
TOL = 1e-12

Piece = tuple[float, float]
PieceLike = Sequence[float] | NDArray[np.floating]
#: what the binary operations accept: a set, or raw pairs that `IntervalSet` would take
SetLike = Union["IntervalSet", Iterable[PieceLike]]

_FULL_P: tuple[Piece, ...] = ((-PI, PI),)


# --------------------------------------------------------------------------------------------
# angle helpers


@overload
def wrap_angle(x: float) -> float: ...
@overload
def wrap_angle(x: NDArray[Any] | Sequence[float]) -> NDArray[np.float64]: ...
def wrap_angle(x: ArrayLike) -> float | NDArray[np.float64]:
    """Wrap angles to [-pi, pi).

    Values already inside [-pi, pi) are returned bit for bit unchanged, so wrapping never
    perturbs an angle that needs no wrapping; pi maps to -pi. Non-finite input gives nan.

    Args:
        x: angle(s) [rad], scalar or array-like.

    Returns:
        A float for scalar input, else a float64 array of the same shape.
    """
    if np.ndim(x) == 0:
        v = float(x)  # type: ignore[arg-type]
        if -PI <= v < PI:
            return v
        if not math.isfinite(v):
            return math.nan
        r = (v + PI) % TWO_PI - PI
        return -PI if r >= PI else r
    arr = np.asarray(x, dtype=np.float64)
    inside = (arr >= -PI) & (arr < PI)
    out = arr.copy()
    if inside.all():
        return out
    outside = ~inside
    with np.errstate(invalid="ignore"):
        w = np.mod(arr[outside] + PI, TWO_PI) - PI
        w[w >= PI] = -PI
    out[outside] = w
    return out


def _arc_length(lo: float, hi: float) -> float:
    """Counter-clockwise length [rad] of a joined arc as returned by `IntervalSet.arcs`."""
    return hi - lo if lo <= hi else hi - lo + TWO_PI


def _split_arc(lo: float, hi: float, length: float, tol: float) -> list[Piece] | None:
    """Pieces inside [-pi, pi] of the ccw arc of `length` from angle `lo` to angle `hi`.

    `lo` and `hi` may be any reals (they are wrapped); `length` is the arc's ccw length and
    decides whether the arc crosses ±pi, the wrapped end points give the exact boundaries.
    Returns None for the whole circle.
    """
    if length >= TWO_PI - tol:
        return None
    if length < 0.0:
        length = 0.0
    s = wrap_angle(lo)
    e = wrap_angle(hi)
    if s + length <= PI:
        if e < s:  # rounding put the end on the other side of the seam
            e = min(s + length, PI)
        return [(s, e)]
    if e > s:
        e = max(s + length - TWO_PI, -PI)
    return [(s, PI), (-PI, e)]


def canonical_pieces(pieces: list[Piece], tol: float) -> tuple[Piece, ...]:
    """Canonical form of pieces with -pi <= lo <= hi <= pi (any order, may overlap).

    Sorts, merges pieces that overlap or touch within `tol`, snaps ends within `tol` of ±pi
    onto the seam (a sliver ``[pi - tol, pi]`` becomes the point pi), and writes a set that
    contains the seam point as starting at -pi *and* ending at pi (adding a point piece when
    needed), so that membership of -pi and pi agree.
    """
    if not pieces:
        return ()
    pieces.sort()
    out: list[Piece] = []
    clo, chi = pieces[0]
    if clo <= -PI + tol:
        clo = -PI
    for lo, hi in pieces[1:]:
        if lo <= chi + tol:
            if hi > chi:
                chi = hi
        else:
            out.append((clo, chi))
            clo, chi = lo, hi
    if chi >= PI - tol:
        chi = PI
    out.append((clo, chi))
    # a sliver within tol of the seam on the far side is the seam point itself
    if out[-1][0] >= PI - tol:
        out[-1] = (PI, PI)
    if out[0][1] <= -PI + tol:
        out[0] = (-PI, -PI)
    if out[0][0] == -PI:
        if out[-1][1] != PI:
            out.append((PI, PI))
    elif out[-1][1] == PI:
        out.insert(0, (-PI, -PI))
    if len(out) == 1 and out[0][0] == -PI and out[0][1] == PI:
        return _FULL_P
    return tuple(out)


def _pieces_from_pairs(pairs: Iterable[Any], tol: float) -> tuple[Piece, ...]:
    """Validate raw (lo, hi) pairs and bring them to canonical form."""
    if isinstance(pairs, np.ndarray):
        if pairs.size == 0:
            return ()
        if pairs.ndim != 2 or pairs.shape[1] != 2:
            raise InputError(
                f"pieces: expected an (n, 2) array of (lo, hi), got shape {pairs.shape}"
            )
    raw: list[Piece] = []
    for i, pair in enumerate(pairs):
        try:
            lo, hi = (float(v) for v in pair)
        except (TypeError, ValueError):
            raise InputError(
                f"pieces[{i}]: expected a (lo, hi) pair of floats, got {pair!r}"
            ) from None
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise InputError(f"pieces[{i}]: expected finite angles, got ({lo}, {hi})")
        if -PI <= lo <= hi <= PI:
            if hi - lo >= TWO_PI - tol:
                return _FULL_P
            raw.append((lo, hi))
            continue
        length = hi - lo if lo <= hi else (hi - lo) % TWO_PI
        split = _split_arc(lo, hi, length, tol)
        if split is None:
            return _FULL_P
        raw.extend(split)
    return canonical_pieces(raw, tol)


# --------------------------------------------------------------------------------------------
# the set


class IntervalSet:
    """An immutable closed subset of the circle of arm angles, -pi and pi identified.

    Stored as sorted, disjoint, closed pieces ``[lo, hi]`` with ``-pi <= lo <= hi <= pi``,
    separated by gaps wider than the merge tolerance `TOL` (1e-12 rad): closer pieces are
    merged and ends within `TOL` of ±pi are snapped onto the seam. An arc crossing ±pi is
    written as two pieces ``[-pi, b]`` and ``[a, pi]``; a set containing the seam point always
    starts at -pi and ends at pi (``{pi}`` alone is ``[(-pi, -pi), (pi, pi)]``), so -pi and pi
    are members together. Single points ``(x, x)`` are legitimate pieces. The whole circle is
    the single piece ``(-pi, pi)``. The set algebra is pure Python on a tuple of float pairs
    (about 1 µs for an intersection of two 3-piece sets); queries on arrays use numpy.

    Closed-set conventions:
        * ``complement`` returns the *closure* of the set-theoretic complement, so boundary
          points belong to both a set and its complement, and the complement of a single
          point (or of a piece shorter than the tolerance) is the whole circle.
        * ``difference`` returns the closure of ``self \\ other``: ``A - A`` is empty,
          ``[0, 2] - [1, 3] == [0, 1]`` (the shared boundary point stays) and removing a
          single point changes nothing; an isolated point of ``self`` outside ``other`` stays.
        * ``intersection`` is exact and can produce single points (``[0, 1] & [1, 2] == {1}``).

    Equality (``==``, ``hash``) compares the canonical pieces exactly; use `isclose` for a
    comparison with a tolerance.

    Args:
        pieces: iterable of ``(lo, hi)`` pairs [rad] (or an ``(n, 2)`` array). ``lo <= hi``
            inside [-pi, pi] is the interval ``[lo, hi]``; otherwise the pair is the arc
            from ``lo`` counter-clockwise (increasing angle) to ``hi``: ``lo > hi`` wraps
            through ±pi, values outside [-pi, pi] are wrapped, and an arc of length
            ``>= 2 pi`` is the whole circle. ``(lo, lo)`` is the single point ``lo``.
        tol: merge tolerance [rad].

    Raises:
        InputError: a pair is not two finite numbers.
    """

    __slots__ = ("_arr", "_p")

    _p: tuple[Piece, ...]
    _arr: tuple[NDArray[np.float64], NDArray[np.float64]] | None

    def __init__(self, pieces: Iterable[PieceLike] | IntervalSet = (), tol: float = TOL) -> None:
        p = pieces._p if isinstance(pieces, IntervalSet) else _pieces_from_pairs(pieces, tol)
        object.__setattr__(self, "_p", p)
        object.__setattr__(self, "_arr", None)

    @classmethod
    def from_canonical(cls, p: tuple[Piece, ...]) -> IntervalSet:
        """Wrap already-canonical pieces without checks (internal fast path)."""
        if not p:
            return _EMPTY
        if p is _FULL_P or p == _FULL_P:
            return _FULL
        obj = object.__new__(cls)
        object.__setattr__(obj, "_p", p)
        object.__setattr__(obj, "_arr", None)
        return obj

    @classmethod
    def from_pieces(cls, pieces: Iterable[PieceLike], tol: float = TOL) -> IntervalSet:
        """Same as ``IntervalSet(pieces, tol)``."""
        return cls(pieces, tol)

    @classmethod
    def empty(cls) -> IntervalSet:
        """The empty set."""
        return _EMPTY

    @classmethod
    def full(cls) -> IntervalSet:
        """The whole circle ``[-pi, pi]``."""
        return _FULL

    @classmethod
    def union_all(cls, sets: Iterable[IntervalSet]) -> IntervalSet:
        """Union of any number of sets in one sort-and-merge pass."""
        pieces: list[Piece] = []
        for s in sets:
            if s._p is _FULL_P:
                return _FULL
            pieces.extend(s._p)
        return cls.from_canonical(canonical_pieces(pieces, TOL))

    @classmethod
    def intersect_all(cls, sets: Iterable[IntervalSet]) -> IntervalSet:
        """Intersection of any number of sets; the full circle for none."""
        out = _FULL
        for s in sets:
            out = out.intersection(s)
            if not out._p:
                break
        return out

    # ---- basic protocol -------------------------------------------------------------------

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError("IntervalSet is immutable")

    def __delattr__(self, name: str) -> None:
        raise AttributeError("IntervalSet is immutable")

    def __reduce__(self) -> tuple[type[IntervalSet], tuple[tuple[Piece, ...]]]:
        return (IntervalSet, (self._p,))

    @property
    def intervals(self) -> list[Piece]:
        """The canonical pieces ``[(lo, hi), ...]`` [rad], sorted, inside [-pi, pi]."""
        return list(self._p)

    @property
    def is_empty(self) -> bool:
        """True for the empty set."""
        return not self._p

    @property
    def is_full(self) -> bool:
        """True for the whole circle."""
        return self._p is _FULL_P

    def __len__(self) -> int:
        return len(self._p)

    def __iter__(self) -> Iterator[Piece]:
        return iter(self._p)

    def __bool__(self) -> bool:
        return bool(self._p)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, IntervalSet):
            return NotImplemented
        return self._p == other._p

    def __hash__(self) -> int:
        return hash(self._p)

    def __repr__(self) -> str:
        if not self._p:
            return "IntervalSet.empty()"
        if self._p is _FULL_P:
            return "IntervalSet.full()"

        def fmt(v: float) -> str:
            return "pi" if v == PI else "-pi" if v == -PI else f"{v:.9g}"

        body = ", ".join(f"({fmt(lo)}, {fmt(hi)})" for lo, hi in self._p)
        return f"IntervalSet([{body}])"

    def __contains__(self, psi: object) -> bool:
        return bool(self.contains(float(psi)))  # type: ignore[arg-type]

    def isclose(self, other: SetLike, atol: float = 1e-9) -> bool:
        """True when the Hausdorff distance to `other` is at most `atol` [rad]."""
        return self.hausdorff(other) <= atol

    def hausdorff(self, other: SetLike) -> float:
        """Circular Hausdorff distance [rad] to `other` (0 for two empty sets, inf if one is)."""
        other = _coerce(other)
        if not self._p and not other._p:
            return 0.0
        if not self._p or not other._p:
            return math.inf
        return max(self._directed_hausdorff(other), other._directed_hausdorff(self))

    def _directed_hausdorff(self, other: IntervalSet) -> float:
        # sup over self of the distance to other: reached at an end of a piece of self or at
        # the middle of a gap of other that lies inside self.
        cand = [v for piece in self._p for v in piece]
        op = other._p
        gaps = [(op[i][1], op[i + 1][0]) for i in range(len(op) - 1)]
        if op[0][0] > -PI:
            gaps.append((op[-1][1], op[0][0] + TWO_PI))
        mids = np.array([0.5 * (g0 + g1) for g0, g1 in gaps])
        if mids.size:
            mids = wrap_angle(mids)
            cand.extend(mids[self.contains(mids)].tolist())
        return float(np.max(other.distance(np.array(cand))))

    # ---- set algebra ----------------------------------------------------------------------

    def union(self, other: SetLike) -> IntervalSet:
        """Set union (pieces touching within the tolerance merge)."""
        other = _coerce(other)
        a, b = self._p, other._p
        if not b or a is _FULL_P:
            return self
        if not a or b is _FULL_P:
            return other
        return IntervalSet.from_canonical(canonical_pieces(list(a + b), TOL))

    def intersection(self, other: SetLike) -> IntervalSet:
        """Set intersection (exact; may contain single points)."""
        other = _coerce(other)
        a, b = self._p, other._p
        if not a or b is _FULL_P:
            return self
        if not b or a is _FULL_P:
            return other
        out: list[Piece] = []
        i = j = 0
        na, nb = len(a), len(b)
        while i < na and j < nb:
            alo, ahi = a[i]
            blo, bhi = b[j]
            lo = alo if alo > blo else blo
            hi = ahi if ahi < bhi else bhi
            if lo <= hi:
                out.append((lo, hi))
            if ahi < bhi:
                i += 1
            else:
                j += 1
        return IntervalSet.from_canonical(tuple(out))

    def complement(self) -> IntervalSet:
        """Closure of the complement on the circle (boundary points are kept on both sides)."""
        p = self._p
        if not p:
            return _FULL
        if p is _FULL_P:
            return _EMPTY
        gaps: list[Piece] = []
        prev = -PI
        first = True
        for lo, hi in p:
            if not (first and lo == -PI):
                gaps.append((prev, lo))
            first = False
            prev = hi
        if prev < PI:
            gaps.append((prev, PI))
        return IntervalSet.from_canonical(canonical_pieces(gaps, TOL))

    def difference(self, other: SetLike) -> IntervalSet:
        """Closure of ``self \\ other``: ``A - A`` is empty, shared boundary points are kept."""
        other = _coerce(other)
        if not self._p or not other._p:
            return self
        if other._p is _FULL_P:
            return _EMPTY
        # open gaps of other, with flags telling whether an end is included: only the seam
        # ends of a gap that wraps through ±pi are (the seam point lies inside that gap)
        op = other._p
        gaps: list[tuple[float, float, bool, bool]] = []
        wraps = op[0][0] > -PI
        if wraps:
            gaps.append((-PI, op[0][0], True, False))
        gaps.extend((op[k][1], op[k + 1][0], False, False) for k in range(len(op) - 1))
        if wraps:
            gaps.append((op[-1][1], PI, False, True))
        out: list[Piece] = []
        a = self._p
        i = j = 0
        na, ng = len(a), len(gaps)
        while i < na and j < ng:
            alo, ahi = a[i]
            glo, ghi, glo_in, ghi_in = gaps[j]
            lo = alo if alo > glo else glo
            hi = ahi if ahi < ghi else ghi
            if lo < hi or (lo == hi and (alo > glo or glo_in) and (ahi < ghi or ghi_in)):
                out.append((lo, hi))  # closure of [alo, ahi] ∩ (glo, ghi)
            if ahi < ghi:
                i += 1
            else:
                j += 1
        return IntervalSet.from_canonical(canonical_pieces(out, TOL))

    def __or__(self, other: object) -> IntervalSet:
        return self.union(other) if isinstance(other, IntervalSet) else NotImplemented

    def __and__(self, other: object) -> IntervalSet:
        return self.intersection(other) if isinstance(other, IntervalSet) else NotImplemented

    def __sub__(self, other: object) -> IntervalSet:
        return self.difference(other) if isinstance(other, IntervalSet) else NotImplemented

    def __invert__(self) -> IntervalSet:
        return self.complement()

    # ---- measures and queries -------------------------------------------------------------

    def measure(self) -> float:
        """Length on the circle [rad]; the full circle measures 2 pi."""
        if self._p is _FULL_P:
            return TWO_PI
        return math.fsum(hi - lo for lo, hi in self._p)

    def _arrays(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        arr = self._arr
        if arr is None:
            a = np.array(self._p, dtype=np.float64).reshape(-1, 2)
            arr = (a[:, 0].copy(), a[:, 1].copy())
            object.__setattr__(self, "_arr", arr)
        return arr

    @overload
    def contains(self, psi: float, tol: float = 0.0) -> bool: ...
    @overload
    def contains(
        self, psi: NDArray[Any] | Sequence[float], tol: float = 0.0
    ) -> NDArray[np.bool_]: ...
    def contains(self, psi: ArrayLike, tol: float = 0.0) -> bool | NDArray[np.bool_]:
        """Membership test, vectorised.

        Args:
            psi: arm angle(s) [rad], wrapped to [-pi, pi) first.
            tol: also accept points within this circular distance of the set [rad].

        Returns:
            bool for scalar input, else a bool array of the shape of `psi`. nan is never
            contained.
        """
        if type(psi) is not float:
            psi = real_scalar(psi)  # type: ignore[assignment]  # NumPy scalars: the fast path too
        if type(psi) is float and tol == 0.0:  # fast scalar path
            x = psi if -PI <= psi < PI else wrap_angle(psi)
            for lo, hi in self._p:  # noqa: SIM110 (a loop beats any() here)
                if lo <= x <= hi:
                    return True
            return False
        if tol > 0.0:
            d = self.distance(psi)  # type: ignore[arg-type]
            return bool(d <= tol) if np.ndim(d) == 0 else np.asarray(d) <= tol
        if np.ndim(psi) == 0:
            x = wrap_angle(float(psi))  # type: ignore[arg-type]
            return any(lo <= x <= hi for lo, hi in self._p)
        x_arr = wrap_angle(np.asarray(psi, dtype=np.float64))
        if not self._p:
            return np.zeros(x_arr.shape, dtype=bool)
        los, his = self._arrays()
        idx = np.searchsorted(los, x_arr, side="right") - 1
        return (idx >= 0) & (x_arr <= his[np.maximum(idx, 0)])

    def _circ_dists(
        self, x: NDArray[np.float64]
    ) -> tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.float64]]:
        """Inside mask, and ccw distances x->lo and hi->x for every (point, piece)."""
        los, his = self._arrays()
        xc = x[..., None]
        inside: NDArray[np.bool_] = np.any((los <= xc) & (xc <= his), axis=-1)
        d_lo = los - xc
        d_lo = np.where(d_lo < 0.0, d_lo + TWO_PI, d_lo)
        d_hi = xc - his
        d_hi = np.where(d_hi < 0.0, d_hi + TWO_PI, d_hi)
        return inside, d_lo, d_hi

    @overload
    def distance(self, psi: float) -> float: ...
    @overload
    def distance(self, psi: NDArray[Any] | Sequence[float]) -> NDArray[np.float64]: ...
    def distance(self, psi: ArrayLike) -> float | NDArray[np.float64]:
        """Circular distance [rad] from `psi` to the set: 0 inside, inf for the empty set.

        Args:
            psi: arm angle(s) [rad], scalar or array.
        """
        scalar = np.ndim(psi) == 0
        x = np.atleast_1d(wrap_angle(np.asarray(psi, dtype=np.float64)))
        if not self._p:
            d = np.full(x.shape, np.inf)
        elif self._p is _FULL_P:
            d = np.where(np.isnan(x), np.nan, 0.0)
        else:
            inside, d_lo, d_hi = self._circ_dists(x)
            d = np.minimum(d_lo.min(axis=-1), d_hi.min(axis=-1))
            d[inside] = 0.0
        return float(d[0]) if scalar else d

    @overload
    def nearest(self, psi: float) -> float: ...
    @overload
    def nearest(self, psi: NDArray[Any] | Sequence[float]) -> NDArray[np.float64]: ...
    def nearest(self, psi: ArrayLike) -> float | NDArray[np.float64]:
        """The member of the set closest to `psi` along the circle, vectorised.

        Points inside are returned wrapped to [-pi, pi); on a tie between two boundaries the
        one reached first counter-clockwise wins.

        Args:
            psi: arm angle(s) [rad].

        Raises:
            InputError: the set is empty.
        """
        if not self._p:
            raise InputError("nearest: the interval set is empty, it has no nearest member")
        scalar = np.ndim(psi) == 0
        x = np.atleast_1d(wrap_angle(np.asarray(psi, dtype=np.float64)))
        if self._p is _FULL_P:
            out = x
        else:
            los, his = self._arrays()
            inside, d_lo, d_hi = self._circ_dists(x)
            d = np.concatenate([d_lo, d_hi], axis=-1)
            ends = np.concatenate([los, his])
            out = np.where(inside, x, ends[np.argmin(d, axis=-1)])
        return float(out[0]) if scalar else out

    # ---- arcs -----------------------------------------------------------------------------

    def arcs(self) -> list[Piece]:
        """Connected arcs, the two pieces of a ±pi-crossing arc joined as one ``(lo, hi)``
        with ``lo > hi`` (listed last); the full circle is ``[(-pi, pi)]``, the seam point
        alone is ``(pi, pi)``. ``IntervalSet(s.arcs()) == s``."""
        p = self._p
        if not p or p is _FULL_P:
            return list(p)
        if p[0][0] == -PI and p[-1][1] == PI:
            joined = (p[-1][0], p[0][1])
            if joined == (PI, -PI):
                joined = (PI, PI)
            return [*p[1:-1], joined]
        return list(p)

    def widest(self) -> Piece:
        """The widest arc ``(lo, hi)`` (joined across ±pi like `arcs`; first one on a tie).

        Raises:
            InputError: the set is empty.
        """
        arcs = self.arcs()
        if not arcs:
            raise InputError("widest: the interval set is empty, it has no arcs")
        if self._p is _FULL_P:
            return arcs[0]
        return max(arcs, key=lambda a: _arc_length(*a))

    def arc_midpoint(self) -> float:
        """Middle [rad] of the widest arc (the arc across ±pi counts as one), wrapped to [-pi, pi].

        Raises:
            InputError: the set is empty.
        """
        lo, hi = self.widest()
        return float(wrap_angle(lo + 0.5 * _arc_length(lo, hi)))

    def central_point(self, near: float, inner: float = 0.5) -> float:
        """The point [rad] nearest `near` within the central part of the arc nearest `near`.

        The central part of an arc of width w is the sub-arc of width ``inner * w`` centred on
        it (for ``inner = 0.5``, the middle half: a quarter of the width away from either end).
        Of the arcs, the one whose central part is nearest `near` wins (the wider on a tie);
        `near` itself is returned when it lies in that central part, or when the set is the
        whole circle.

        Args:
            near: the angle to stay close to [rad].
            inner: fraction of each arc's width that counts as central, in [0, 1].

        Raises:
            InputError: the set is empty, or `inner` is not in [0, 1].
        """
        if not 0.0 <= inner <= 1.0:
            raise InputError(f"inner: expected a fraction in [0, 1], got {inner!r}")
        arcs = self.arcs()
        if not arcs:
            raise InputError("central_point: the interval set is empty, it has no arcs")
        best: tuple[float, float, float] = (math.inf, 0.0, 0.0)  # (distance, -width, psi)
        for lo, hi in arcs:
            width = _arc_length(lo, hi)
            if width >= TWO_PI - 1e-12:
                return float(near)
            a, b = 0.5 * (1.0 - inner) * width, 0.5 * (1.0 + inner) * width
            t = (near - lo) % TWO_PI  # position of `near` along the arc, measured from lo
            if a <= t <= b:
                cand, dist = near, 0.0
            else:
                da = min(abs(t - a), TWO_PI - abs(t - a))
                db = min(abs(t - b), TWO_PI - abs(t - b))
                cand, dist = (lo + a, da) if da <= db else (lo + b, db)
            if (dist, -width) < best[:2]:
                best = (dist, -width, float(wrap_angle(cand)))
        return best[2]

    def prune(self, min_width: float) -> IntervalSet:
        """Drop arcs narrower than `min_width` [rad] (e.g. isolated points and slivers)."""
        if self._p is _FULL_P or not self._p:
            return self
        kept = [a for a in self.arcs() if _arc_length(*a) >= min_width]
        return IntervalSet(kept)

    def shrink(self, delta: float) -> IntervalSet:
        """Erode every arc by `delta` [rad] at both ends (arcs shorter than 2 delta vanish).

        The full circle is unchanged; a negative `delta` grows the set instead.

        Raises:
            InputError: `delta` is not finite.
        """
        delta = _check_delta(delta)
        if delta < 0.0:
            return self.grow(-delta)
        if delta == 0.0 or not self._p or self._p is _FULL_P:
            return self
        pieces: list[Piece] = []
        for lo, hi in self.arcs():
            length = _arc_length(lo, hi) - 2.0 * delta
            if length < -TOL:
                continue
            if length <= 0.0:
                mid = lo + 0.5 * _arc_length(lo, hi)
                split = _split_arc(mid, mid, 0.0, TOL)
            else:
                split = _split_arc(lo + delta, hi - delta, length, TOL)
            pieces.extend(split or ())
        return IntervalSet.from_canonical(canonical_pieces(pieces, TOL))

    def grow(self, delta: float) -> IntervalSet:
        """Dilate every arc by `delta` [rad] at both ends; a negative `delta` shrinks.

        Raises:
            InputError: `delta` is not finite.
        """
        delta = _check_delta(delta)
        if delta < 0.0:
            return self.shrink(-delta)
        if delta == 0.0 or not self._p or self._p is _FULL_P:
            return self
        pieces: list[Piece] = []
        for lo, hi in self.arcs():
            split = _split_arc(lo - delta, hi + delta, _arc_length(lo, hi) + 2.0 * delta, TOL)
            if split is None:
                return _FULL
            pieces.extend(split)
        return IntervalSet.from_canonical(canonical_pieces(pieces, TOL))

    def sample(self, n: int) -> NDArray[np.float64]:
        """`n` points of the set evenly spaced by arc length, ascending in [-pi, pi].

        The set's length is cut into `n` equal bins and the bin centres returned, so the spacing
        is ``measure() / n`` (also across ±pi). A set of isolated points only returns those
        points, repeated cyclically.

        Raises:
            InputError: `n` is not a positive integer or the set is empty.
        """
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise InputError(f"sample: n must be a positive integer, got {n!r}")
        if not self._p:
            raise InputError("sample: the interval set is empty, it has no points")
        los, his = self._arrays()
        lengths = his - los
        total = float(lengths.sum())
        if total <= 0.0:
            pts = los if not (los[0] == -PI and los[-1] == PI) else los[:-1]
            return np.sort(np.resize(pts, int(n)))
        t = (np.arange(int(n)) + 0.5) * (total / int(n))
        cum = np.cumsum(lengths)
        idx = np.minimum(np.searchsorted(cum, t, side="right"), len(cum) - 1)
        x = los[idx] + (t - (cum[idx] - lengths[idx]))
        return np.clip(x, los[idx], his[idx])

    def to_list(self) -> list[list[float]]:
        """JSON-ready pieces ``[[lo, hi], ...]`` [rad]."""
        return [[lo, hi] for lo, hi in self._p]


def _check_delta(delta: float) -> float:
    d = float(delta)
    if not math.isfinite(d):
        raise InputError(f"delta: expected a finite angle [rad], got {delta!r}")
    return d


def _coerce(other: Any) -> IntervalSet:
    return other if isinstance(other, IntervalSet) else IntervalSet(other)


_EMPTY = object.__new__(IntervalSet)
object.__setattr__(_EMPTY, "_p", ())
object.__setattr__(_EMPTY, "_arr", None)
_FULL = object.__new__(IntervalSet)
object.__setattr__(_FULL, "_p", _FULL_P)
object.__setattr__(_FULL, "_arr", None)


def arc(lo: float, hi: float) -> IntervalSet:
    """The closed arc from `lo` counter-clockwise to `hi` [rad] (wrapping allowed).

    ``arc(2, -2)`` is ``[2, pi] ∪ [-pi, -2]``; ``arc(x, x)`` is the point ``x``; an arc whose
    ``hi - lo >= 2 pi`` is the whole circle.
    """
    return IntervalSet(((lo, hi),))
