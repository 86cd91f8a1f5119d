"""The certified Ψ scan: collision-free arm-angle sets of one pose and configuration.

Lipschitz bound and what `collision_free_intervals` guarantees
--------------------------------------------------------------
Every pair distance d_p(Ψ) is Lipschitz in Ψ with a per-pair constant s_p [m/rad]: the speed
of either member's set under the members' relative motion (`planner.sets.collision.scan.motion`:
relative twists about S and W, shape radii from `radii`, joint-rate bounds from the fixed angles
of the pose). For geometry that only swings about the S-W line (all of the packaged iiwa's
moving geometry) s_p holds on the whole circle; with general carriers (links 1, 2, 5, 6 off
their joint axes, as in Drake's iiwa URDF) it holds on the window it was computed for, and
certificates are capped at that window (`evaluate.evaluate`).

The scan evaluates pair distances at sample points. A sample where every pair is clear by an
excess e_p certifies the window |ΔΨ| <= min_p e_p / s_p as collision-free; a sample where a pair
lacks clearance by e_p certifies |ΔΨ| <= e_p / s_p as colliding. Per pair certificates are
inherited by sub-windows, so far-away pairs are not queried again, and a pair whose
bounding-volume lower bound (ball about the robot shape, world box around the obstacle piece)
already certifies it needs no coal query at all. Starting from a grid of spacing
`INITIAL_STEP` (including the ends of every scanned piece), each uncertified gap gets `SPLIT`
evenly spaced samples (bisection for 1) per level, until every gap is at most `tol` wide. All
samples of a level are placed with one vectorised call. With exact distances this gives:

1. every Ψ of a certified window has the reported status (free windows: all pairs clear);
2. the uncertified rest is a set of *windows* each at most `tol` wide; a window between free
   and colliding windows is reported colliding (so each reported boundary is a certified free
   point within `tol` of a true boundary), a window between two free windows is reported free;
3. hence no free or colliding interval wider than `tol` is missed, reported boundaries lie
   within `tol` of true ones, and a reported free Ψ can only lack clearance inside a window
   between two free ones, by at most L·tol/2 (L the largest pair speed bound; < 5e-5 m for
   the iiwa at tol = 1e-4). Distances are coal's: positive ones to `GJK_TOLERANCE` (1e-9),
   penetration depths to EPA's default 1e-6 (a tighter EPA tolerance makes coal fail with
   -DBL_MAX on penetrating cylinders; such failures are read as a contact of unknown depth).

"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from planner.core.intervals import IntervalSet
from planner.errors import InputError
from planner.robot.ik import GC
from planner.sets.collision.checker import Clearance, minima, summarise
from planner.sets.collision.pairs import Pair
from planner.sets.collision.scan.evaluate import FREE, evaluate_samples
from planner.sets.collision.scan.pose import PoseContext, placements, pose_context

if TYPE_CHECKING:
    from planner.sets.collision.tables import CollisionData

#: Default boundary tolerance [rad] of `CollisionModel.collision_free_intervals`.
DEFAULT_TOL = 1e-4
#: Grid spacing [rad] of the first pass of the scan (the ends of every piece are sampled too).
INITIAL_STEP = 0.5
#: Samples placed evenly inside every uncertified gap per refinement level.
SPLIT = 1


class ScanStats(NamedTuple):
    """Work done by one collision scan.

    Attributes:
        n_queries: coal distance queries.
        n_samples: arm angles evaluated.
        n_levels: bisection levels after the first grid.
        n_windows: uncertified windows left (each at most `tol` wide).
        time_s: wall time [s].
    """

    n_queries: int
    n_samples: int
    n_levels: int
    n_windows: int
    time_s: float


class CollisionFreeResult(NamedTuple):
    """Collision-free arm angles of one pose and configuration.

    Attributes:
        free: the set of Ψ with every pair clear (within the scanned set).
        scanned: the set that was scanned (the whole circle unless restricted).
        stats: work counters.
        blocking: names of the pair that blocks most of the scanned set (None if none does).
        blocking_pair: that pair (its kind says obstacle or self), None if none does.
    """

    free: IntervalSet
    scanned: IntervalSet
    stats: ScanStats
    blocking: tuple[str, str] | None
    blocking_pair: Pair | None = None


def _names(pair: Pair | None) -> tuple[str, str] | None:
    return None if pair is None else pair.names


def clearance(model: CollisionData, T: ArrayLike, gc: ArrayLike | GC, psi: ArrayLike) -> Clearance:
    """Minimum signed distance over all checked pairs at arm angles psi.

    Args:
        model: the collision model's data (`CollisionModel.data`).
        T: (4, 4) tip pose in the world frame [m].
        gc: configuration (arm, elbow, wrist).
        psi: (N,) arm angles [rad] (a scalar is treated as (1,)).

    Raises:
        InputError: psi is not a finite 1-D array.
        UnreachableError: the pose is out of reach.
    """
    psi_arr = np.atleast_1d(np.asarray(psi, dtype=float))
    if psi_arr.ndim != 1 or not np.all(np.isfinite(psi_arr)):
        raise InputError("psi: expected a finite 1-D array of arm angles [rad]")
    pose = pose_context(model, T, gc)
    tables = model.tables
    N = psi_arr.shape[0]
    seed = {"obstacle": (math.inf, -1), "self": (math.inf, -1)}
    for i, d in pose.const_dist.items():
        kind = model.pairs[i].kind
        if d < seed[kind][0]:
            seed[kind] = (d, i)
    Xall = np.broadcast_to(pose.X0, (N, *pose.X0.shape)).copy()
    if tables.moving:
        Xall[:, tables.moving] = placements(model, pose, psi_arr)[0]
    od, oi, sd, si, n = minima(
        model, Xall, tables.scan_pairs, tables.bounds_scan, seed["obstacle"], seed["self"]
    )
    return summarise(model, psi_arr, od, oi, sd, si, pose.n_queries + n)


def required_clearances(model: CollisionData, margin: float | None) -> list[float]:
    """Per pair, the clearance [m] it needs: `margin` (None: the model's) or the self margin.

    Raises:
        InputError: margin is negative or not finite.
    """
    if margin is None:
        return model.tables.required
    if not (math.isfinite(margin) and margin >= 0):
        raise InputError(f"margin: expected a finite clearance >= 0 [m], got {margin!r}")
    return [margin if p.kind == "obstacle" else model.self_margin for p in model.pairs]


def collision_free(
    model: CollisionData,
    T: ArrayLike,
    gc: ArrayLike | GC,
    *,
    margin: float | None = None,
    tol: float = DEFAULT_TOL,
    within: IntervalSet | None = None,
) -> CollisionFreeResult:
    """The certified set of Ψ where every pair is clear, with work counters and blocker.

    See the module docstring for what is guaranteed.

    Args:
        model: the collision model's data (`CollisionModel.data`).
        T: (4, 4) tip pose in the world frame [m].
        gc: configuration (arm, elbow, wrist).
        margin: obstacle clearance [m]; None for the model's.
        tol: width [rad] below which uncertified windows are not split further.
        within: scan only this set (e.g. the joint-limit set); None for the whole circle.

    Raises:
        InputError: tol is not positive, or margin is negative.
        UnreachableError: the pose is out of reach.
    """
    if not (math.isfinite(tol) and tol > 0):
        raise InputError(f"tol: expected a positive width [rad], got {tol!r}")
    t0 = time.perf_counter()
    req_clear = required_clearances(model, margin)
    scanned = IntervalSet.full() if within is None else within
    pose = pose_context(model, T, gc)
    blocking_pair: Pair | None = None
    bad = [i for i, d in pose.const_dist.items() if d < req_clear[i]]
    if bad or scanned.is_empty:
        if bad:
            blocking_pair = model.pairs[min(bad, key=lambda i: pose.const_dist[i])]
        stats = ScanStats(pose.n_queries, 0, 0, 0, time.perf_counter() - t0)
        return CollisionFreeResult(
            IntervalSet.empty(), scanned, stats, _names(blocking_pair), blocking_pair
        )
    pieces, n_queries, n_samples, n_levels, n_windows, blocker = _scan(
        model, pose, scanned.intervals, tol, req_clear
    )
    free = IntervalSet(pieces)
    if blocker is not None:
        blocking_pair = model.pairs[blocker]
    stats = ScanStats(
        pose.n_queries + n_queries, n_samples, n_levels, n_windows, time.perf_counter() - t0
    )
    return CollisionFreeResult(free, scanned, stats, _names(blocking_pair), blocking_pair)


def _scan(
    model: CollisionData,
    pose: PoseContext,
    ranges: list[tuple[float, float]],
    tol: float,
    req_clear: Sequence[float],
) -> tuple[list[tuple[float, float]], int, int, int, int, int | None]:
    """Certified bisection scan over the ranges.

    Returns:
        (free pieces, coal queries, samples, levels, windows left, most blocking pair or None).
    """
    scan = model.tables.scan_pairs
    if not scan:
        return list(ranges), 0, 0, 0, 0, None
    blockers: dict[int, int] = {}
    segments: list[tuple[float, float, int]] = []
    windows: list[tuple[float, float, int, int]] = []
    n_samples = n_queries = 0

    def evaluate(
        psis: list[float], needs: list[list[int]], halves: list[float]
    ) -> list[tuple[int, float, set[int]]]:
        nonlocal n_samples, n_queries
        n_samples += len(psis)
        out, n = evaluate_samples(model, pose, psis, needs, halves, req_clear, blockers)
        n_queries += n
        return out

    # level 0: a grid including the ends of every range
    grid: list[float] = []
    spans: list[tuple[int, int]] = []
    for lo, hi in ranges:
        n = max(1, math.ceil((hi - lo) / INITIAL_STEP)) if hi > lo else 0
        pts = [lo + (hi - lo) * t / n for t in range(n)] + [hi] if n else [lo]
        spans.append((len(grid), len(grid) + len(pts)))
        grid.extend(pts)
    step = [INITIAL_STEP] * len(grid)
    res0 = evaluate(grid, [scan] * len(grid), step)
    gaps: list[tuple[float, float, list[int], int, int]] = []
    for (lo, hi), (s0, s1) in zip(ranges, spans, strict=True):
        prev_end, prev_st = lo, res0[s0][0]
        for t in range(s0, s1):
            st, r, _ = res0[t]
            a, b = max(lo, grid[t] - r), min(hi, grid[t] + r)
            segments.append((a, b, st))
            if t > s0 and a > prev_end:
                cov = res0[t - 1][2] | res0[t][2]
                need = [i for i in scan if i not in cov]
                gaps.append((prev_end, a, need, prev_st, st))
            if b >= prev_end:
                prev_end, prev_st = b, st
    # refinement levels: SPLIT evenly spaced samples inside every gap wider than tol
    n_levels = 0
    while gaps:
        todo = [g for g in gaps if g[1] - g[0] > tol]
        windows.extend((g[0], g[1], g[3], g[4]) for g in gaps if g[1] - g[0] <= tol)
        if not todo:
            break
        n_levels += 1
        psis: list[float] = []
        needs: list[list[int]] = []
        halves: list[float] = []
        ks: list[int] = []
        for a, b, need, _, _ in todo:
            k = max(1, min(SPLIT, math.ceil((b - a) / tol) - 1))
            h = (b - a) / (k + 1)
            ks.append(k)
            psis.extend(a + h * (j + 1) for j in range(k))
            needs.extend([need] * k)
            halves.extend([h] * k)
        res = evaluate(psis, needs, halves)
        gaps = []
        at = 0
        for (a, b, need, ls, rs), k in zip(todo, ks, strict=True):
            prev_end, prev_st = a, ls
            prev_cov: set[int] = set()
            for j in range(at, at + k):
                st, r, cov = res[j]
                lo_c, hi_c = max(a, psis[j] - r), min(b, psis[j] + r)
                segments.append((lo_c, hi_c, st))
                if lo_c > prev_end:
                    child = [i for i in need if i not in prev_cov and i not in cov]
                    gaps.append((prev_end, lo_c, child, prev_st, st))
                if hi_c >= prev_end:
                    prev_end, prev_st = hi_c, st
                prev_cov = cov
            if b > prev_end:
                gaps.append((prev_end, b, [i for i in need if i not in prev_cov], prev_st, rs))
            at += k
    pieces = [(a, b) for a, b, st in segments if st == FREE and b >= a]
    pieces += [(a, b) for a, b, ls, rs in windows if ls == FREE and rs == FREE]
    blocker = max(blockers, key=lambda i: blockers[i]) if blockers else None
    return pieces, n_queries, n_samples, n_levels, len(windows), blocker
