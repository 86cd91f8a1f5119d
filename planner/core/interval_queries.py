"""The read-only queries of `planner.core.intervals.IntervalSet`: measure, membership,
distances, nearest members, arcs, central points and samples (its base class `SetQueries`)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner.core.angles import PI, TWO_PI, wrap_angle
from planner.core.interval_pieces import FULL_PIECES, Piece, arc_length
from planner.core.types import real_scalar
from planner.errors import InputError

__all__ = ["SetQueries"]


class SetQueries:
    """The queries of an `IntervalSet` on its canonical pieces ``_p`` (see there)."""

    __slots__ = ()

    _p: tuple[Piece, ...]
    _arr: tuple[NDArray[np.float64], NDArray[np.float64]] | None

    def measure(self) -> float:
        """Length on the circle [rad]; the full circle measures 2 pi."""
        if self._p is FULL_PIECES:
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
        elif self._p is FULL_PIECES:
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
        if self._p is FULL_PIECES:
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
        if not p or p is FULL_PIECES:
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
        if self._p is FULL_PIECES:
            return arcs[0]
        return max(arcs, key=lambda a: arc_length(*a))

    def arc_midpoint(self) -> float:
        """Middle [rad] of the widest arc (the arc across ±pi counts as one), wrapped to [-pi, pi].

        Raises:
            InputError: the set is empty.
        """
        lo, hi = self.widest()
        return float(wrap_angle(lo + 0.5 * arc_length(lo, hi)))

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
        if type(near) is not float:
            near = real_scalar(near)  # type: ignore[assignment]  # float arithmetic below
        arcs = self.arcs()
        if not arcs:
            raise InputError("central_point: the interval set is empty, it has no arcs")
        best: tuple[float, float, float] = (math.inf, 0.0, 0.0)  # (distance, -width, psi)
        for lo, hi in arcs:
            width = arc_length(lo, hi)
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
