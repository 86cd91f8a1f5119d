"""Smoothing of a verified Ψ(s) polyline: string pulling and projected Laplacian sweeps."""

from __future__ import annotations

import logging
import math

import numpy as np
from numpy.typing import NDArray

from planner.planning.arcs import wrap
from planner.planning.motion_check import MotionChecker

__all__ = ["laplacian", "shortcut", "smooth_path", "unwrap_path"]

logger = logging.getLogger(__name__)

_SMOOTH_ITERS = 40  # projected Laplacian sweeps

FloatArray = NDArray[np.float64]


def unwrap_path(s: FloatArray, psi_wrapped: FloatArray) -> FloatArray:
    """Ψ unwrapped along the polyline: each step is the shortest arc between wrapped samples."""
    d = wrap(np.diff(psi_wrapped))
    return np.concatenate([[psi_wrapped[0]], psi_wrapped[0] + np.cumsum(d)])


def shortcut(
    checker: MotionChecker, s: FloatArray, psi: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Greedy string pulling: from each kept vertex jump to the furthest directly reachable one.

    The candidate jumps from a vertex are checked in one batch.
    """
    keep = [0]
    i = 0
    m = s.size
    while i < m - 1:
        j = np.arange(i + 1, m)
        ok = checker.pairs_ok(np.full(j.size, s[i]), np.full(j.size, psi[i]), s[j], psi[j])
        ok[0] = True  # the path's own segment (already verified)
        i = int(j[np.flatnonzero(ok)[-1]])
        keep.append(i)
    return s[keep], psi[keep]


def laplacian(
    checker: MotionChecker, s: FloatArray, psi: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Projected Laplacian smoothing of Ψ on a dense s grid (ends fixed).

    The grid is the uniform s_resolution grid merged with the polyline's vertices, so the
    starting curve is the (valid) input itself. Each sweep moves every interior sample toward
    the chord of its neighbours; moves that make an adjacent segment invalid or break the
    dΨ/ds bound are undone, so every accepted iterate stays valid.
    """
    n = max(2, math.ceil(1.0 / checker.s_res - 1e-9))
    uni = np.linspace(0.0, 1.0, n + 1)
    near = np.min(np.abs(uni[:, None] - s[None, :]), axis=1) < 0.25 * checker.s_res
    grid = np.union1d(uni[~near], s)
    cur = np.interp(grid, s, psi)
    if not checker.path_ok(grid, cur):
        return s, psi
    w = (grid[1:-1] - grid[:-2]) / (grid[2:] - grid[:-2])
    for _ in range(_SMOOTH_ITERS):
        target = cur[:-2] + w * (cur[2:] - cur[:-2])
        cand = cur.copy()
        cand[1:-1] = 0.5 * cur[1:-1] + 0.5 * target
        moved = np.zeros(cur.size, dtype=bool)
        moved[1:-1] = np.abs(cand[1:-1] - cur[1:-1]) > 1e-12
        if not moved.any():
            break
        while True:
            trial = np.where(moved, cand, cur)
            bad = ~checker.segments_ok(grid, trial)
            if not bad.any():
                break
            undo = np.zeros(cur.size, dtype=bool)
            undo[:-1] |= bad
            undo[1:] |= bad
            moved &= ~undo
        step = float(np.max(np.abs(trial - cur)))
        cur = trial
        if step < 1e-6:
            break
    return grid, cur


def smooth_path(
    checker: MotionChecker, s: FloatArray, psi: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Shortcut then Laplacian-smooth a verified path; the input if the result fails the check."""
    s1, p1 = shortcut(checker, s, psi)
    s2, p2 = laplacian(checker, s1, p1)
    if checker.path_ok(s2, p2):
        return s2, p2
    logger.debug("smoothed path failed the final check; returning the planner path")
    return s, psi
