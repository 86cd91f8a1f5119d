"""Closed arm-angle sets on the circle [-pi, pi]: IntervalSet and its algebra.

One immutable class in three modules: the canonical pieces (`planner.core.interval_pieces`),
the construction and set algebra (here) and the read-only queries
(`planner.core.interval_queries`, its base class); the angle wrap is `planner.core.angles`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator
from typing import Any, Union

import numpy as np
from numpy.typing import NDArray

from planner.core.angles import PI, TWO_PI, wrap_angle
from planner.core.interval_pieces import (
    FULL_PIECES,
    TOL,
    Piece,
    PieceLike,
    arc_length,
    canonical_pieces,
    pieces_from_pairs,
    split_arc,
)
from planner.core.interval_queries import SetQueries
from planner.errors import InputError

__all__ = [
    "TOL",
    "IntervalSet",
    "arc",
]

#: what the binary operations accept: a set, or raw pairs that `IntervalSet` would take
SetLike = Union["IntervalSet", Iterable[PieceLike]]


class IntervalSet(SetQueries):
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
        p = pieces._p if isinstance(pieces, IntervalSet) else pieces_from_pairs(pieces, tol)
        object.__setattr__(self, "_p", p)
        object.__setattr__(self, "_arr", None)

    @classmethod
    def from_canonical(cls, p: tuple[Piece, ...]) -> IntervalSet:
        """Wrap already-canonical pieces without checks (internal fast path)."""
        if not p:
            return _EMPTY
        if p is FULL_PIECES or p == FULL_PIECES:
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
            if s._p is FULL_PIECES:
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
        return self._p is FULL_PIECES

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
        if self._p is FULL_PIECES:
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
        if not b or a is FULL_PIECES:
            return self
        if not a or b is FULL_PIECES:
            return other
        return IntervalSet.from_canonical(canonical_pieces(list(a + b), TOL))

    def intersection(self, other: SetLike) -> IntervalSet:
        """Set intersection (exact; may contain single points)."""
        other = _coerce(other)
        a, b = self._p, other._p
        if not a or b is FULL_PIECES:
            return self
        if not b or a is FULL_PIECES:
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
        if p is FULL_PIECES:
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
        if other._p is FULL_PIECES:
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

    def prune(self, min_width: float) -> IntervalSet:
        """Drop arcs narrower than `min_width` [rad] (e.g. isolated points and slivers)."""
        if self._p is FULL_PIECES or not self._p:
            return self
        kept = [a for a in self.arcs() if arc_length(*a) >= min_width]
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
        if delta == 0.0 or not self._p or self._p is FULL_PIECES:
            return self
        pieces: list[Piece] = []
        for lo, hi in self.arcs():
            length = arc_length(lo, hi) - 2.0 * delta
            if length < -TOL:
                continue
            if length <= 0.0:
                mid = lo + 0.5 * arc_length(lo, hi)
                split = split_arc(mid, mid, 0.0, TOL)
            else:
                split = split_arc(lo + delta, hi - delta, length, TOL)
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
        if delta == 0.0 or not self._p or self._p is FULL_PIECES:
            return self
        pieces: list[Piece] = []
        for lo, hi in self.arcs():
            split = split_arc(lo - delta, hi + delta, arc_length(lo, hi) + 2.0 * delta, TOL)
            if split is None:
                return _FULL
            pieces.extend(split)
        return IntervalSet.from_canonical(canonical_pieces(pieces, TOL))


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
object.__setattr__(_FULL, "_p", FULL_PIECES)
object.__setattr__(_FULL, "_arr", None)


def arc(lo: float, hi: float) -> IntervalSet:
    """The closed arc from `lo` counter-clockwise to `hi` [rad] (wrapping allowed).

    ``arc(2, -2)`` is ``[2, pi] ∪ [-pi, -2]``; ``arc(x, x)`` is the point ``x``; an arc whose
    ``hi - lo >= 2 pi`` is the whole circle.
    """
    return IntervalSet(((lo, hi),))
