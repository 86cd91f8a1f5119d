"""The connectivity sweep against an independent fine-grid sweep on analytic maps, and a refusal."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from bench_plan import BLOCKED_BALL

from planner.core.intervals import IntervalSet
from planner.planning.maps.connectivity import S_TOL, analyse_connectivity
from planner.planning.objectives.objective import Objective
from planner.planning.search.types import SearchSettings
from planner.planning.strategies.corridor import search_corridor
from planner.robot.ik import GC
from planner.sets.feasible import BlockerKind

FULL = IntervalSet.full()


class _Path:
    def pose(self, s):  # the "pose" is s itself: the fake robot reads the band from it
        return np.asarray(s, dtype=float)


class _Robot:
    def __init__(self, bands):
        self.bands = bands

    def joint_limit_intervals(self, T, gc, per_joint=False):
        f = _band_set(self.bands, float(T))
        return {1: f, **{j: FULL for j in range(2, 8)}} if per_joint else f


def _band_set(bands, s):
    pieces = [(lo(s), hi(s)) for s0, s1, lo, hi in bands if s0 <= s <= s1 and lo(s) <= hi(s)]
    return IntervalSet(pieces)


class FakeMap:
    """A feasibility map whose F(s) is a union of analytic bands (s0, s1, lo(s), hi(s))."""

    def __init__(self, bands, s):
        self.bands = bands
        self.s = np.asarray(s, dtype=float)
        self.feasible = tuple(_band_set(bands, float(x)) for x in self.s)
        self.limits = self.feasible
        self.blockers = tuple(None for _ in self.s)
        self.gc = GC(1, 1, 1)
        self.path = _Path()
        self.robot = _Robot(bands)
        self.collision = None

    def with_slices(self, extra):
        return FakeMap(self.bands, np.union1d(self.s, np.asarray(extra, dtype=float)))

    def is_valid_batch(self, s, psi):
        psi = (np.asarray(psi) + math.pi) % (2 * math.pi) - math.pi
        out = np.zeros(np.size(s), dtype=bool)
        for s0, s1, lo, hi in self.bands:
            lo_v, hi_v = lo(np.asarray(s)), hi(np.asarray(s))
            out |= (s0 <= s) & (s <= s1) & (lo_v <= psi) & (psi <= hi_v)
        return out


def grid_sweep(fmap: FakeMap, L: float, h: float = 2.5e-4):
    """Independent oracle: boolean masks on a fine (s, Ψ) grid, dilated by the slope bound
    (cells of L h / 2, so that a step moves exactly two cells)."""
    n = math.ceil(2 * math.pi / (L * h / 2))
    cell = 2 * math.pi / n
    psi = -math.pi + (np.arange(n) + 0.5) * cell
    reach = 2
    s_all = np.arange(0.0, 1.0 + 0.5 * h, h)
    mask = fmap.is_valid_batch(np.zeros(n), psi)
    last = 0.0
    for s in s_all[1:]:
        grown = mask.copy()
        for r in range(1, reach + 1):
            grown |= np.roll(mask, r) | np.roll(mask, -r)
        mask = grown & fmap.is_valid_batch(np.full(n, s), psi)
        if not mask.any():
            return False, last
        last = s
    return True, 1.0


def closing_bands():
    # band A narrows to nothing at s = 0.5; band B starts at s = 0.42 far away (Ψ near 1).
    return [
        (0.0, 0.5, lambda s: -1.0 - 0.3 * (0.5 - s) / 0.5, lambda s: -1.0 + 0.3 * (0.5 - s) / 0.5),
        (0.42, 1.0, lambda s: 0.95 + 0 * s, lambda s: 1.05 + 0 * s),
    ]


def passage_bands():
    # A: Ψ in [0, 0.1] up to s = 0.5; B: Ψ in [0.3, 0.4] from s = 0.49; joined only by a thin
    # slanted band C (0.04 rad wide, Ψ rising 0.3 over s in [0.49, 0.5]): crossing needs
    # |dΨ/ds| >= (0.3 - 0.04) / 0.01 = 26 rad per unit s.
    return [
        (0.0, 0.5, lambda s: 0.0 + 0 * s, lambda s: 0.1 + 0 * s),
        (0.49, 1.0, lambda s: 0.3 + 0 * s, lambda s: 0.4 + 0 * s),
        (0.49, 0.5, lambda s: 0.03 + 30 * (s - 0.49), lambda s: 0.07 + 30 * (s - 0.49)),
    ]


def test_band_closing_located_and_explained():
    fmap = FakeMap(closing_bands(), np.linspace(0, 1, 41))
    con, refined = analyse_connectivity(fmap, 20.0)
    joined, last = grid_sweep(fmap, 20.0)
    assert not joined and not con.joined
    # band A is 1.2 (0.5 - s) wide: the grid (cells of 2.5e-3 rad) loses it 2e-3 before 0.5
    assert abs(con.furthest_s - last) <= S_TOL + 2.5e-3
    assert con.closed_s - con.furthest_s <= S_TOL
    assert abs(con.band_s - 0.42) <= S_TOL
    lo, hi = con.band_psi.arcs()[0]
    assert 0.94 <= lo <= hi <= 1.06
    assert f"at Ψ {lo:.2f} to {hi:.2f}" in con.reason()
    assert con.blocker is not None and con.blocker.kind is BlockerKind.JOINT_LIMITS
    assert con.blocker.joint == 1
    msg = con.reason()
    assert f"at s = {con.closed_s:.3f}" in msg and "closed by joint limits (joint 1)" in msg
    assert f"start at s = {con.band_s:.3f}" in msg
    assert refined.s.size > fmap.s.size  # refined where the band closes


@pytest.mark.parametrize(("L", "expect"), [(35.0, True), (20.0, False), (31.0, True)])
def test_narrow_passage_against_grid_sweep(L, expect):
    fmap = FakeMap(passage_bands(), np.linspace(0, 1, 41))
    con, _ = analyse_connectivity(fmap, L)
    joined, last = grid_sweep(fmap, L)
    assert joined is expect
    assert con.joined is joined
    if not joined:
        assert abs(con.furthest_s - last) <= S_TOL + 1e-4


def test_narrow_passage_is_planned_inside_the_corridor():
    fmap = FakeMap(passage_bands(), np.linspace(0, 1, 41))
    con, fmap = analyse_connectivity(fmap, 35.0)
    assert con.joined
    settings = SearchSettings(time_limit=1.0, max_dpsi_ds=35.0, s_resolution=0.001)
    path = search_corridor(fmap, con, settings, Objective(type="length"))
    s = np.linspace(0, 1, 20001)
    psi = path.psi_at(s)
    assert np.all(fmap.is_valid_batch(s, psi))  # independent dense check of the analytic map
    assert path.max_dpsi_ds <= 35.0 * (1 + 1e-9)
    assert np.ptp(psi) > 0.25  # it really crossed from band A to band B


def test_corridor_contains_every_valid_state_of_a_joining_path():
    fmap = FakeMap(passage_bands(), np.linspace(0, 1, 41))
    con, _ = analyse_connectivity(fmap, 35.0)
    # a hand-made joining path: stay at 0.05, ride band C, stay at 0.35
    s = np.linspace(0, 1, 20001)
    psi = np.interp(s, [0, 0.49, 0.5, 1], [0.05, 0.05, 0.35, 0.35])
    assert np.all(fmap.is_valid_batch(s, psi))
    assert np.all(con.in_corridor(s, psi))


# The ball-on-the-path scene that `scripts/bench_plan.py --blocked` times (one copy).
BLOCKED_SCENE = BLOCKED_BALL + "planner: {time_limit: 5.0}\n"


def test_blocked_scene_refused_with_exit_3(tmp_path: Path):
    import io

    from planner.app.cli import main

    scene = tmp_path / "blocked.yaml"
    scene.write_text(BLOCKED_SCENE)
    out, err = io.StringIO(), io.StringIO()
    code = main(["plan", str(scene), "--out", str(tmp_path / "out"), "--json"], out=out, err=err)
    assert code == 3
    line = err.getvalue().strip()
    assert "ball" in line and line.count("\n") == 0
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["success"] is False
    entry = summary["configurations"]["1,1,1"]
    assert entry["joined"] is False
    assert f"s = {entry['closed_s']:.3f}" in line
    assert (tmp_path / "out" / "feasibility_map.png").stat().st_size > 0
    # independent check of the closing point: the tool (at the path point) meets the ball
    # where the segment enters the ball grown by the tool's radius; before it, the forward
    # band is alive, so the closing s lies before the tool centre reaches the ball's surface.
    s_surface = (0.25 - 0.06 - 0.01) / 0.5
    assert entry["closed_s"] < s_surface
    assert entry["closed_s"] - entry["furthest_s"] <= S_TOL + 1e-9
