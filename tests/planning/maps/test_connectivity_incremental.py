"""The incremental connectivity sweep against the plain one (every sweep redone from scratch)."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.core.intervals import IntervalSet, arc
from planner.planning.maps.connectivity import (
    _MAX_REFINE,
    PSI_TOL,
    S_TOL,
    analyse_connectivity,
    first_alive,
    first_jump,
    last_alive,
    sweep,
)
from planner.robot.ik import GC


class BandMap:
    """A map whose F(s) is a union of arcs with centres and widths linear in s."""

    def __init__(self, bands, s):
        self.bands = bands
        self.s = np.asarray(s, dtype=float)
        self.feasible = tuple(self.at(float(x)) for x in self.s)
        self.limits = self.feasible
        self.blockers = tuple(None for _ in self.s)
        self.gc = GC(1, 1, 1)
        self.collision = None
        self.path = self  # pose(s) is s itself; the "robot" reads the bands from it
        self.robot = self

    def pose(self, s):
        return np.asarray(s, dtype=float)

    def joint_limit_intervals(self, T, gc, per_joint=False):
        f = self.at(float(T))
        return {1: f, **{j: IntervalSet.full() for j in range(2, 8)}} if per_joint else f

    def at(self, s):
        arcs = []
        for s0, s1, c0, c1, w0, w1 in self.bands:
            if s0 <= s <= s1:
                t = (s - s0) / (s1 - s0)
                c, w = c0 + t * (c1 - c0), w0 + t * (w1 - w0)
                if w >= 0:
                    arcs.append(arc(c - w, c + w))
        return IntervalSet.union_all(arcs)

    def with_slices(self, extra):
        extra = np.asarray(extra, dtype=float)
        extra = extra[~np.isin(extra, self.s)]
        if extra.size == 0:
            return self
        return BandMap(self.bands, np.union1d(self.s, extra))


def plain(fmap, max_dpsi_ds, start_psi=None, s_tol=S_TOL, tol=PSI_TOL):
    """The refinement loop with every sweep and jump scan redone from scratch."""
    added = 0
    while True:
        s = fmap.s
        f0 = fmap.feasible[0]
        init = f0 if start_psi is None else f0 & IntervalSet([(start_psi - tol, start_psi + tol)])
        fwd = sweep(fmap.feasible, s, max_dpsi_ds, init, tol=tol)
        k = last_alive(fwd)
        if 0 <= k < s.size - 1 and s[k + 1] - s[k] > s_tol and added < _MAX_REFINE:
            fmap, added = fmap.with_slices([0.5 * (s[k] + s[k + 1])]), added + 1
            continue
        j = first_jump(fwd, s, max_dpsi_ds, backward=False)
        if j >= 0 and added < _MAX_REFINE:
            fmap, added = fmap.with_slices([0.5 * (s[j] + s[j + 1])]), added + 1
            continue
        bwd = sweep(fmap.feasible, s, max_dpsi_ds, fmap.feasible[-1], backward=True, tol=tol)
        k0 = first_alive(bwd)
        if 0 < k0 < s.size and s[k0] - s[k0 - 1] > s_tol and added < _MAX_REFINE:
            fmap, added = fmap.with_slices([0.5 * (s[k0 - 1] + s[k0])]), added + 1
            continue
        j = first_jump(bwd, s, max_dpsi_ds, backward=True)
        if j >= 0 and added < _MAX_REFINE:
            fmap, added = fmap.with_slices([0.5 * (s[j] + s[j + 1])]), added + 1
            continue
        return s, fwd, bwd


@st.composite
def band_maps(draw):
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    bands = []
    for _ in range(draw(st.integers(1, 5))):
        s0, s1 = np.sort(rng.uniform(-0.2, 1.2, 2))
        c0, c1 = rng.uniform(-math.pi, math.pi, 2)
        w0, w1 = rng.uniform(-0.1, 0.6, 2)
        bands.append((s0, s1 + 1e-3, c0, c1, w0, w1))
    return BandMap(bands, np.linspace(0, 1, draw(st.integers(3, 41)))), seed


@settings(max_examples=60, deadline=None)
@given(band_maps(), st.sampled_from([2.0, 8.0, 20.0]), st.booleans())
def test_incremental_sweep_equals_plain(case, L, fixed_start):
    fmap, seed = case
    start = float(np.random.default_rng(seed).uniform(-3, 3)) if fixed_start else None
    if start is not None and not fmap.feasible[0].is_empty:
        start = float(fmap.feasible[0].central_point(start))
    con, refined = analyse_connectivity(fmap, L, start_psi=start)
    s, fwd, bwd = plain(fmap, L, start_psi=start)
    assert np.array_equal(con.s, s) and np.array_equal(refined.s, s)
    assert list(con.forward) == list(fwd)
    assert list(con.backward) == list(bwd)
