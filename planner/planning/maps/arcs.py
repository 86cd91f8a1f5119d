"""Arm-angle arithmetic on the circle [rad]: polyline subdivision and sets of pieces.

Wrapping is `planner.core.angles.wrap_angle` (to [-pi, pi), inside values unchanged).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from planner.core.angles import wrap_angle
from planner.core.types import FloatArray
from planner.errors import InputError

__all__ = [
    "PI",
    "TWO_PI",
    "check_pieces",
    "distance_to_set",
    "project_to_set",
    "subdivide",
]

PI = math.pi
TWO_PI = 2.0 * math.pi


def subdivide(
    s: FloatArray, psi: FloatArray, n: NDArray[np.int64]
) -> tuple[FloatArray, FloatArray]:
    """Split segment k of the polyline (s, psi) into n[k] equal parts; keeps all vertices."""
    total = int(n.sum())
    seg = np.repeat(np.arange(n.size), n)
    t = (np.arange(total) - np.repeat(np.cumsum(n) - n, n)) / np.repeat(n, n)
    ds = np.diff(s)
    dp = np.diff(psi)
    s_out = np.append(s[seg] + t * ds[seg], s[-1])
    p_out = np.append(psi[seg] + t * dp[seg], psi[-1])
    return s_out, p_out


def check_pieces(raw: Sequence[Sequence[float]], name: str) -> list[tuple[float, float]]:
    """Validate an oracle's ``[lo, hi]`` pieces [rad] (clipped to [-pi, pi]).

    Raises:
        InputError: a piece that is not a pair, not finite, reversed or outside [-pi, pi].
    """
    out: list[tuple[float, float]] = []
    for piece in raw:
        if len(piece) != 2:
            raise InputError(f"oracle.{name}: expected [lo, hi] pieces, got {piece!r}")
        lo, hi = float(piece[0]), float(piece[1])
        if not (math.isfinite(lo) and math.isfinite(hi)) or hi < lo:
            raise InputError(f"oracle.{name}: bad piece [{lo!r}, {hi!r}], expected lo <= hi")
        if lo < -PI - 1e-9 or hi > PI + 1e-9:
            raise InputError(f"oracle.{name}: piece [{lo!r}, {hi!r}] leaves [-pi, pi]")
        out.append((max(lo, -PI), min(hi, PI)))
    return out


def project_to_set(
    psi: FloatArray, pieces: Sequence[tuple[float, float]], margin: float = 0.0
) -> FloatArray:
    """Nearest point (on the circle) of the union of pieces, each shrunk by up to margin.

    A piece is shrunk by min(margin, a quarter of its length), so that projected points land
    strictly inside rather than on an end the oracle may round the other way.
    """
    psi = wrap_angle(psi)
    best = np.full(psi.shape, np.inf)
    out = psi.copy()
    for lo0, hi0 in pieces:
        m = min(margin, 0.25 * (hi0 - lo0))
        lo, hi = lo0 + m, hi0 - m
        inside = (psi >= lo) & (psi <= hi)
        for end in (lo, hi):
            d = np.abs(wrap_angle(psi - end))
            better = (d < best) & ~inside
            out = np.where(better, end, out)
            best = np.where(better, d, best)
        best = np.where(inside, 0.0, best)
        out = np.where(inside, psi, out)
    return out


def distance_to_set(psi: float, pieces: Sequence[tuple[float, float]]) -> float:
    """Distance on the circle [rad] from Ψ to the union of pieces (0 inside)."""
    best = math.inf
    for lo, hi in pieces:
        if lo <= psi <= hi:
            return 0.0
        best = min(best, abs(wrap_angle(psi - lo)), abs(wrap_angle(psi - hi)))
    return best
