"""Exact check of (s, Ψ) states and straight motions against a feasibility oracle."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from planner.core.angles import wrap_angle
from planner.core.types import FloatArray
from planner.errors import InputError
from planner.planning.search.types import FeasibilityOracle, SearchSettings

__all__ = ["MotionChecker"]

_BOUND_RTOL = 1e-9  # relative slack on the |dΨ/ds| bound (floating-point noise only)
_COARSE_MIN = 48  # motions with more states than this are checked coarse-to-fine
_COARSE_STRIDE = 8

BoolArray = NDArray[np.bool_]


class MotionChecker:
    """Oracle wrapper shared by the OMPL callbacks and the post-processing; counts states."""

    def __init__(self, oracle: FeasibilityOracle, settings: SearchSettings):
        self.oracle = oracle
        self.max_dpsi = float(settings.max_dpsi_ds)
        self.s_res = float(settings.s_resolution)
        self.psi_res = float(settings.psi_resolution)
        self.count = 0
        self.error: BaseException | None = None
        self.best_motion: tuple[float, float] = (0.0, 0.0)  # furthest end of a valid motion

    # -- point tests
    def valid(self, s: float, psi: float) -> bool:
        """Exact test of one state (s, Ψ unwrapped); counted."""
        self.count += 1
        return bool(self.oracle.is_valid(float(s), wrap_angle(float(psi))))

    def valid_batch(self, s: FloatArray, psi: FloatArray) -> BoolArray:
        """Exact test of (N,) states (Ψ unwrapped); counted. Returns (N,) bools."""
        n = s.size
        if n == 0:
            return np.zeros(0, dtype=bool)
        self.count += n
        out = np.asarray(self.oracle.is_valid_batch(s, wrap_angle(psi)), dtype=bool).reshape(-1)
        if out.shape != (n,):
            raise InputError(f"oracle.is_valid_batch: returned shape {out.shape}, expected ({n},)")
        return out

    # -- segment tests
    def within_bound(self, ds: FloatArray, dpsi: FloatArray) -> BoolArray:
        """Elementwise: ds > 0 and |dΨ| within the dΨ/ds bound (with a 1e-9 relative slack)."""
        return np.asarray(
            (ds > 0.0) & (np.abs(dpsi) <= self.max_dpsi * ds * (1.0 + _BOUND_RTOL) + 1e-12),
            dtype=bool,
        )

    def pairs_ok(self, s0: FloatArray, p0: FloatArray, s1: FloatArray, p1: FloatArray) -> BoolArray:
        """Validity of the straight segments (s0, p0) -> (s1, p1), Ψ unwrapped, in one batch.

        A segment is valid if s increases, |dΨ/ds| is within the bound and every state at
        most s_resolution / psi_resolution apart along it (both ends included) is feasible.
        """
        ds = s1 - s0
        dp = p1 - p0
        ok = self.within_bound(ds, dp)
        if not np.any(ok):
            return ok
        idx = np.flatnonzero(ok)
        n = np.maximum.reduce(
            [
                np.ceil(ds[idx] / self.s_res - 1e-9),
                np.ceil(np.abs(dp[idx]) / self.psi_res - 1e-9),
                np.ones(idx.size),
            ]
        ).astype(np.int64)
        cnt = n + 1  # samples per segment, ends included
        first = np.cumsum(cnt) - cnt
        seg = np.repeat(np.arange(idx.size), cnt)
        local = np.arange(int(cnt.sum())) - first[seg]
        t = local / n[seg]
        i0 = idx[seg]
        s_all = s0[i0] + t * ds[i0]
        p_all = p0[i0] + t * dp[i0]
        if s_all.size <= _COARSE_MIN:
            vals = self.valid_batch(s_all, p_all)
        else:
            # Coarse pass first (every _COARSE_STRIDE-th state and the ends): long motions that
            # fail, most of them, then cost a fraction of a full check with a costly oracle.
            coarse = (local % _COARSE_STRIDE == 0) | (local == n[seg])
            vals = np.ones(s_all.size, dtype=bool)
            vals[coarse] = self.valid_batch(s_all[coarse], p_all[coarse])
            alive = np.logical_and.reduceat(vals, first)
            fine = ~coarse & alive[seg]
            vals[fine] = self.valid_batch(s_all[fine], p_all[fine])
        ok[idx] = np.logical_and.reduceat(vals, first)
        return ok

    def segments_ok(self, s: FloatArray, psi: FloatArray) -> BoolArray:
        """(M-1,) validity of the polyline's segments (psi unwrapped: the segment follows it)."""
        return self.pairs_ok(s[:-1], psi[:-1], s[1:], psi[1:])

    def path_ok(self, s: FloatArray, psi: FloatArray) -> bool:
        """Whether every segment of the polyline (s, Ψ unwrapped) is valid."""
        return bool(s.size >= 2 and np.all(self.segments_ok(s, psi)))

    def motion_ok(self, s0: float, p0: float, s1: float, p1: float) -> bool:
        """Directed motion on the circle (shortest arc), as the OMPL motion validator sees it."""
        if not s1 > s0:
            return False
        p1u = p0 + wrap_angle(p1 - p0)
        ok = bool(self.segments_ok(np.array([s0, s1]), np.array([p0, p1u]))[0])
        if ok and s1 > self.best_motion[0]:
            self.best_motion = (s1, p1)
        return ok
