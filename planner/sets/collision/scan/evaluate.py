"""One level of the certified Ψ scan: status and certified radius of a batch of arm angles.

All samples of a level are placed in one vectorised call (`pose.placements`), their
bounding-volume lower bounds and per-pair speed bounds computed in one go (`kernels.speed_table`
for general carriers), then only the pairs a sample still needs are queried with coal, one
transform update per moving geometry and one `coal.distance` per pair.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from planner.sets.collision.checker import bounds
from planner.sets.collision.scan.motion import RADIUS_FRACTIONS
from planner.sets.collision.scan.pose import PoseContext, placements
from planner.sets.collision.world import query

if TYPE_CHECKING:
    from planner.sets.collision.tables import CollisionData

#: Sample status: free (every needed pair clear) or colliding.
FREE, COLL = 1, 0
_FRACTIONS = np.asarray(RADIUS_FRACTIONS)
_F1, _NF = RADIUS_FRACTIONS[1], len(RADIUS_FRACTIONS)


def evaluate_samples(
    model: CollisionData,
    pose: PoseContext,
    psis: list[float],
    needs: list[list[int]],
    halves: list[float],
    req_clear: Sequence[float],
    blockers: dict[int, int],
) -> tuple[list[tuple[int, float, set[int]]], int]:
    """Status, certified radius [rad] and the pairs certified free over ±half, per sample.

    Only the pairs in needs[m] are examined at sample m; a pair whose bounding-volume
    bound already certifies it over ±half needs no coal query. A colliding sample stops
    as soon as one pair certifies the whole ±half window as colliding.

    Returns:
        (per sample (status, radius, covered pairs), coal queries made).
    """
    tables = model.tables
    X, th_s, th_w = placements(model, pose, np.asarray(psis))
    C = np.empty((X.shape[0], len(model.geometries), 3))
    C[:] = pose.X0[:, :3, 3]
    if tables.moving:
        C[:, tables.moving] = X[:, :, :3, 3]
    LB = bounds(C, tables.bounds_scan, len(tables.scan_pairs)).tolist()
    R, t = X[..., :3, :3], X[..., :3, 3]
    out: list[tuple[int, float, set[int]]] = []
    sc = model.scratch()
    tfs, qargs, req, res = sc.tfs, sc.qargs, sc.req, sc.res
    col, movers, surface = tables.column, tables.movers, tables.surface
    pspeed = pose.pair_speed
    n_queries = 0
    table = None
    if pspeed is None and th_s is not None and th_w is not None:
        # Ψ-dependent speed bounds of every scanned pair at the window and its fractions.
        from planner.sets.collision.scan.kernels import speed_table

        hs = np.asarray(halves)[:, None] * _FRACTIONS[None, :]
        ang = pose.angles.flat()
        psi_a = np.asarray(psis, dtype=float)
        # only the pairs some sample needs (few, past the first level); slot[c] is the place
        # of scanned pair c in the table
        cols = sorted({col[i] for need in needs for i in need})
        slot = [0] * len(tables.scan_pairs)
        for k, c in enumerate(cols):
            slot[c] = k
        wanted = np.array(cols, dtype=np.int64)
        table = speed_table(ang, th_s, th_w, psi_a, hs, pose.weights, pose.forms.starts, wanted)
        table = table.tolist()
    for m in range(len(psis)):
        half = halves[m]
        lb = LB[m]
        Rm, tm = R[m], t[m]
        sp = table[m] if table is not None else None  # per scanned pair, per fraction
        done: set[int] = set()
        coll_r, free_r, worst = -1.0, math.inf, -1
        covered: set[int] = set()
        for i in needs[m]:
            if sp is None:
                s = pspeed[i]  # type: ignore[index]
            else:
                spd = sp[slot[col[i]]]
                s = spd[0]
            rq = req_clear[i]
            e_lb = lb[col[i]] - rq
            if e_lb > 0.0 and e_lb >= half * s:
                covered.add(i)
                if e_lb < free_r * s:
                    # a window's bound certifies that window only
                    free_r = e_lb / s if sp is None else half
                continue
            for k, sl in movers[i]:
                if k not in done:
                    tf = tfs[k]
                    tf.setRotation(Rm[sl])
                    tf.setTranslation(tm[sl])
                    done.add(k)
            d = query(qargs[i], req, res, surface[i])
            n_queries += 1
            e = d - rq
            ae = abs(e)
            r = ae / s if s > 0.0 else math.inf
            if sp is not None:  # the bound holds on the window only
                r = min(r, half)
            if sp is not None and r < half * _F1:
                # a smaller window has a smaller speed bound: r = max_j min(h_j, |e| / s_j),
                # where window j only matters while r < h_j
                for j in range(1, _NF):
                    h = half * RADIUS_FRACTIONS[j]
                    if r >= h:
                        break
                    sh = spd[j]
                    r = max(r, h if sh <= 0.0 or ae >= h * sh else ae / sh)
            if e < 0.0:
                if r > coll_r:
                    coll_r, worst = r, i
                if coll_r >= half:
                    break
            else:
                if r < free_r:
                    free_r = r
                if r >= half:
                    covered.add(i)
        if coll_r >= 0.0:
            blockers[worst] = blockers.get(worst, 0) + 1
            out.append((COLL, coll_r, covered))
        else:
            out.append((FREE, free_r, covered))
    return out, n_queries
