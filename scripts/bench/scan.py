"""The paper's uniform Ψ discretisation of the collision check (to compare the certified scan)."""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from planner.core.intervals import IntervalSet
from planner.robot.ik import GC
from planner.sets.collision import CollisionFreeResult, CollisionModel, ScanStats
from planner.sets.collision.checker import distances_at
from planner.sets.collision.scan import required_clearances
from planner.sets.collision.scan.pose import placements, pose_context


def uniform_scan(
    model: CollisionModel,
    T: ArrayLike,
    gc: ArrayLike | GC,
    n: int = 3600,
    *,
    margin: float | None = None,
    within: IntervalSet | None = None,
) -> CollisionFreeResult:
    """The paper's fixed discretisation: every pair at n equally spaced Ψ (for comparison).

    Samples are -pi + 2 pi k / n, k = 0..n-1 (only those inside `within`); every pair that
    varies with Ψ is queried at each. Runs of free samples [first, last] form the reported
    set, so each boundary is off by up to one spacing; features narrower than the spacing
    can be missed.

    Args:
        model: the scene's collision model.
        T: (4, 4) tip pose in the world frame [m].
        gc: configuration (arm, elbow, wrist).
        n: samples on the whole circle.
        margin: obstacle clearance [m]; None for the model's.
        within: keep only the samples inside this set; None for the whole circle.

    Raises:
        UnreachableError: the pose is out of reach.
    """
    t0 = time.perf_counter()
    req_clear = required_clearances(model, margin)
    scanned = IntervalSet.full() if within is None else within
    pose = pose_context(model, T, gc)
    n_queries = pose.n_queries
    tables = model.tables
    psi = -math.pi + 2.0 * math.pi * np.arange(n) / n
    if within is not None:
        psi = psi[within.contains(psi)]
    ok = np.ones(psi.shape[0], dtype=bool)
    if any(d < req_clear[i] for i, d in pose.const_dist.items()):
        ok[:] = False
    elif tables.scan_pairs and psi.size:
        X, _, _ = placements(model, pose, psi)
        Xall: Any = np.broadcast_to(pose.X0, (psi.shape[0], *pose.X0.shape)).copy()
        Xall[:, tables.moving] = X
        scan = tables.scan_pairs
        for m in range(psi.shape[0]):
            d = distances_at(model, scan, Xall[m])
            n_queries += len(d)
            ok[m] = all(dd >= req_clear[i] for dd, i in zip(d, scan, strict=True))
    pieces = []
    start = None
    for m in range(psi.shape[0]):
        if ok[m] and start is None:
            start = m
        if start is not None and (
            not ok[m] or m == psi.shape[0] - 1 or psi[m + 1] - psi[m] > 1.5 * 2 * math.pi / n
        ):
            end = m if ok[m] else m - 1
            pieces.append((float(psi[start]), float(psi[end])))
            start = None
    free = IntervalSet(pieces).intersection(scanned)
    stats = ScanStats(n_queries, int(psi.shape[0]), 0, 0, time.perf_counter() - t0)
    return CollisionFreeResult(free, scanned, stats, None)
