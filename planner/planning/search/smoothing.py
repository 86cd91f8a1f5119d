"""Smoothing of a verified Ψ(s) polyline: string pulling and projected Laplacian sweeps."""

from __future__ import annotations

import logging
import math

import numpy as np

from planner.core.angles import wrap_angle
from planner.core.types import FloatArray
from planner.planning.search.motion_check import MotionChecker

__all__ = ["laplacian", "shortcut", "smooth_path", "unwrap_path"]

logger = logging.getLogger(__name__)

_SMOOTH_ITERS = 40  # projected Laplacian sweeps
_CHUNK = 8  # sweeps between checks while they pass
_MAX_CHECKS = 16  # exact checks of the smoothed curve (a tight corridor stops early)


def unwrap_path(s: FloatArray, psi_wrapped: FloatArray) -> FloatArray:
    """Ψ unwrapped along the polyline: each step is the shortest arc between wrapped samples."""
    d = wrap_angle(np.diff(psi_wrapped))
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
    the chord of its neighbours. Sweeps run in chunks of _CHUNK with one exact check of the
    chunk's result (far fewer checks than one per sweep); after a chunk that fails, one sweep
    whose moves that make an adjacent segment invalid or break the dΨ/ds bound are undone
    (only the segments with a moved end are re-checked), then chunks grow again. At most
    _MAX_CHECKS checks are spent. Every accepted iterate is checked, so it stays valid.
    """
    n = max(2, math.ceil(1.0 / checker.s_res - 1e-9))
    uni = np.linspace(0.0, 1.0, n + 1)
    near = np.min(np.abs(uni[:, None] - s[None, :]), axis=1) < 0.25 * checker.s_res
    grid = np.union1d(uni[~near], s)
    cur = np.interp(grid, s, psi)
    if not checker.path_ok(grid, cur):
        return s, psi
    w = (grid[1:-1] - grid[:-2]) / (grid[2:] - grid[:-2])

    def sweep(x: FloatArray) -> FloatArray:
        target = x[:-2] + w * (x[2:] - x[:-2])
        out = x.copy()
        out[1:-1] = 0.5 * x[1:-1] + 0.5 * target
        return out

    done, chunk, checks = 0, _CHUNK, 0
    while done < _SMOOTH_ITERS and checks < _MAX_CHECKS:
        # `chunk` sweeps with one check of the result; where that fails, one sweep whose
        # failing moves are undone, and chunks growing again from one sweep after it
        k = min(chunk, _SMOOTH_ITERS - done)
        trial = cur
        for _ in range(k):
            prev, trial = trial, sweep(trial)
        step = float(np.max(np.abs(trial - prev)))
        checks += 1
        if checker.path_ok(grid, trial):
            cur, done, chunk = trial, done + k, min(2 * chunk, _CHUNK)
            if step < 1e-6:
                break
            continue
        chunk = 1
        cand = sweep(cur)
        moved = np.zeros(cur.size, dtype=bool)
        moved[1:-1] = np.abs(cand[1:-1] - cur[1:-1]) > 1e-12
        passed = False
        while moved.any() and checks < _MAX_CHECKS:
            trial = np.where(moved, cand, cur)
            # only segments with a moved end can have changed (the others were verified)
            seg = np.flatnonzero(moved[:-1] | moved[1:])
            checks += 1
            ok = checker.pairs_ok(grid[seg], trial[seg], grid[seg + 1], trial[seg + 1])
            if ok.all():
                passed = True
                break
            bad = seg[~ok]
            moved[bad] = False
            moved[bad + 1] = False
        if not passed:
            break
        step = float(np.max(np.abs(trial - cur)))
        cur, done = trial, done + 1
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
