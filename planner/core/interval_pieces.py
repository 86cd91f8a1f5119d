"""The pieces of `planner.core.intervals.IntervalSet`: sorted, disjoint, closed ``(lo, hi)``
inside [-pi, pi], and how raw pairs and arcs become that canonical form."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planner.core.angles import PI, TWO_PI, wrap_angle
from planner.errors import InputError

__all__ = [
    "FULL_PIECES",
    "TOL",
    "Piece",
    "PieceLike",
    "arc_length",
    "canonical_pieces",
    "pieces_from_pairs",
    "split_arc",
]

#: Default merge tolerance [rad]: pieces closer than this are joined, ends this close to ±pi
#: are snapped onto the seam.
TOL = 1e-12

Piece = tuple[float, float]
PieceLike = Sequence[float] | NDArray[np.floating]

FULL_PIECES: tuple[Piece, ...] = ((-PI, PI),)


def arc_length(lo: float, hi: float) -> float:
    """Counter-clockwise length [rad] of a joined arc as returned by `IntervalSet.arcs`."""
    return hi - lo if lo <= hi else hi - lo + TWO_PI


def split_arc(lo: float, hi: float, length: float, tol: float) -> list[Piece] | None:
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
        return FULL_PIECES
    return tuple(out)


def pieces_from_pairs(pairs: Iterable[Any], tol: float) -> tuple[Piece, ...]:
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
                return FULL_PIECES
            raw.append((lo, hi))
            continue
        length = hi - lo if lo <= hi else (hi - lo) % TWO_PI
        split = split_arc(lo, hi, length, tol)
        if split is None:
            return FULL_PIECES
        raw.extend(split)
    return canonical_pieces(raw, tol)
