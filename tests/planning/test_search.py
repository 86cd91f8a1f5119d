"""Tests of the OMPL (s, Ψ) search on synthetic feasibility maps."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import textwrap
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import settings as hsettings
from hypothesis import strategies as st

from planner.errors import InputError, NoPlanError
from planner.planning.search import (
    FeasibilityOracle,
    PsiPath,
    SearchSettings,
    available_algorithms,
    search_psi,
    straight_line_psi,
)

PI = math.pi
REPO = Path(__file__).resolve().parents[2]
ALGORITHMS = ("RRTConnect", "RRT", "RRTstar", "PRM", "KPIECE1", "BITstar")


def wrap(x: np.ndarray | float | list[float]) -> np.ndarray:
    """To [-pi, pi); values already inside are kept exactly (boundary states stay put)."""
    a = np.asarray(x, dtype=float)
    return np.where((a >= -PI) & (a < PI), a, (a + PI) % (2 * PI) - PI)


def arc_pieces(center: float, half_width: float) -> list[tuple[float, float]]:
    """[center - w, center + w] on the circle as pieces inside [-pi, pi]."""
    c = float(wrap(center))
    lo, hi = c - half_width, c + half_width
    if lo < -PI:
        return [(-PI, hi), (lo + 2 * PI, PI)]
    if hi > PI:
        return [(-PI, hi - 2 * PI), (lo, PI)]
    return [(lo, hi)]


class MapOracle:
    """A feasibility map given by a vectorised predicate valid(s, psi) and its end sets."""

    def __init__(
        self,
        valid: Callable[[np.ndarray, np.ndarray], np.ndarray],
        start: list[tuple[float, float]],
        goal: list[tuple[float, float]],
    ):
        self.valid = valid
        self.start = start
        self.goal = goal
        self.calls = 0

    def is_valid(self, s: float, psi: float) -> bool:
        self.calls += 1
        return bool(self.valid(np.array([s]), np.array([psi]))[0])

    def is_valid_batch(self, s: np.ndarray, psi: np.ndarray) -> np.ndarray:
        self.calls += len(s)
        return np.asarray(self.valid(np.asarray(s), np.asarray(psi)), dtype=bool)

    def start_set(self) -> list[tuple[float, float]]:
        return list(self.start)

    def goal_set(self) -> list[tuple[float, float]]:
        return list(self.goal)


def corridor(c: Callable[[np.ndarray], np.ndarray], w: float) -> MapOracle:
    """Ψ within w of c(s) (on the circle)."""

    def valid(s: np.ndarray, psi: np.ndarray) -> np.ndarray:
        return np.abs(wrap(psi - c(s))) <= w

    return MapOracle(
        valid,
        arc_pieces(float(c(np.array(0.0))), w),
        arc_pieces(float(c(np.array(1.0))), w),
    )


def sine_map(w: float = 0.3) -> MapOracle:
    return corridor(lambda s: 1.5 * np.sin(2 * PI * s), w)


def fork_map() -> MapOracle:
    """A trunk around Ψ = 0 forks at s = 0.25; the upper branch dead-ends at s = 0.8."""

    def valid(s: np.ndarray, psi: np.ndarray) -> np.ndarray:
        trunk = (s <= 0.32) & (np.abs(psi) <= 0.25)
        up = (s >= 0.25) & (s <= 0.8) & (np.abs(psi - 2.0 * (s - 0.25)) <= 0.25)
        down = (s >= 0.25) & (np.abs(psi + 2.0 * (s - 0.25)) <= 0.25)
        return trunk | up | down

    return MapOracle(valid, [(-0.25, 0.25)], [(-1.75, -1.25)])


def in_pieces(psi: float, pieces: list[tuple[float, float]], tol: float = 1e-9) -> bool:
    p = float(wrap(psi))
    return any(lo - tol <= p <= hi + tol for lo, hi in pieces)


def check_path(
    oracle: MapOracle,
    path: PsiPath,
    settings: SearchSettings,
    start_psi: float | None = None,
) -> None:
    """Independent dense check of a returned path against the map and the dΨ/ds bound."""
    s, psi = path.s, path.psi
    assert s.ndim == 1 and s.shape == psi.shape and s.size >= 2
    assert s[0] == 0.0 and s[-1] == 1.0
    assert np.all(np.diff(s) > 0.0)
    assert np.all(np.isfinite(psi))
    slope = np.abs(np.diff(psi)) / np.diff(s)
    assert slope.max() <= settings.max_dpsi_ds * (1 + 1e-9) + 1e-9
    # the contract: every state s_resolution / psi_resolution apart along each segment is valid
    for k in range(s.size - 1):
        n = max(
            1,
            math.ceil((s[k + 1] - s[k]) / settings.s_resolution - 1e-9),
            math.ceil(abs(psi[k + 1] - psi[k]) / settings.psi_resolution - 1e-9),
        )
        t = np.linspace(0.0, 1.0, n + 1)
        ss = s[k] + t * (s[k + 1] - s[k])
        pp = wrap(psi[k] + t * (psi[k + 1] - psi[k]))
        assert oracle.valid(ss, pp).all(), f"segment {k} leaves the map"
    # between those samples the curve stays within psi_resolution of the map
    fine = path.densify(0.1 * settings.s_resolution)
    d = settings.psi_resolution
    near = oracle.valid(fine.s, wrap(fine.psi))
    near |= oracle.valid(fine.s, wrap(fine.psi + d)) | oracle.valid(fine.s, wrap(fine.psi - d))
    assert near.all()
    if start_psi is None:
        assert in_pieces(psi[0], oracle.start)
    else:
        assert abs(float(wrap(psi[0] - start_psi))) < 1e-9
    assert in_pieces(psi[-1], oracle.goal)
    assert np.allclose(path.psi_wrapped, wrap(psi))


def quick(algorithm: str = "RRTConnect", **kw: object) -> SearchSettings:
    return SearchSettings(time_limit=float(kw.pop("time_limit", 2.0)), algorithm=algorithm, **kw)  # type: ignore[arg-type]


# --------------------------------------------------------------------------------------------
# settings and results


def test_all_requested_algorithms_available() -> None:
    assert set(ALGORITHMS) <= set(available_algorithms())


def test_unknown_algorithm_lists_valid_ones() -> None:
    with pytest.raises(InputError) as info:
        SearchSettings(algorithm="RRTFoo")
    msg = str(info.value)
    assert "RRTFoo" in msg and "RRTConnect" in msg and "BITstar" in msg


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("time_limit", 0.0),
        ("time_limit", math.inf),
        ("max_dpsi_ds", -1.0),
        ("s_resolution", 0.0),
        ("psi_resolution", math.nan),
        ("seed", 1.5),
        ("seed", True),
        ("simplify", "yes"),
    ],
)
def test_bad_settings_rejected(field: str, value: object) -> None:
    with pytest.raises(InputError, match=field):
        SearchSettings(**{field: value})  # type: ignore[arg-type]


def test_settings_defaults() -> None:
    s = SearchSettings()
    assert (s.time_limit, s.algorithm, s.max_dpsi_ds) == (5.0, "RRTConnect", 20.0)
    assert (s.s_resolution, s.psi_resolution, s.simplify) == (0.005, 0.01, True)


def test_psipath_interpolation_and_densify() -> None:
    p = PsiPath(np.array([0.0, 0.5, 1.0]), np.array([3.0, 4.0, 2.0]), "x", 0.1, 7)
    assert p.psi_at(0.25) == pytest.approx(3.5)
    assert np.allclose(p.psi_at([0.0, 0.75, 1.0]), [3.0, 3.0, 2.0])
    assert np.allclose(p.psi_wrapped, wrap([3.0, 4.0, 2.0]))
    assert p.psi_wrapped.min() >= -PI and p.psi_wrapped.max() < PI
    d = p.densify(0.03)
    assert d.s[0] == 0.0 and d.s[-1] == 1.0
    assert np.diff(d.s).max() <= 0.03 + 1e-12
    assert np.all(np.isin(p.s, d.s))
    assert np.allclose(d.psi, p.psi_at(d.s))
    assert (d.planner_name, d.states_checked) == ("x", 7)
    assert not d.s.flags.writeable
    with pytest.raises(InputError):
        p.psi_at(1.5)


@pytest.mark.parametrize(
    ("s", "psi"),
    [
        ([0.0, 0.5, 0.5, 1.0], [0, 0, 0, 0]),
        ([0.0, 0.9], [0, 0]),
        ([0.1, 1.0], [0, 0]),
        ([0.0, 1.0], [0, np.nan]),
        ([0.0, 1.0], [0, 0, 0]),
    ],
)
def test_psipath_validation(s: list[float], psi: list[float]) -> None:
    with pytest.raises(InputError):
        PsiPath(np.array(s, dtype=float), np.array(psi, dtype=float))


def test_protocol_is_satisfied_by_test_oracle() -> None:
    assert isinstance(sine_map(), FeasibilityOracle)


# --------------------------------------------------------------------------------------------
# searches on synthetic maps


@pytest.mark.parametrize("algorithm", ALGORITHMS)
def test_sine_corridor(algorithm: str) -> None:
    oracle = sine_map()
    settings = quick(algorithm, seed=3)
    path = search_psi(oracle, settings)
    check_path(oracle, path, settings)
    assert path.planner_name == algorithm
    assert path.states_checked > 0 and path.planning_time_s > 0.0
    # the corridor's centre line passes 1.5 at s = 0.25 and -1.5 at s = 0.75
    assert path.psi_at(0.25) > 1.1 and path.psi_at(0.75) < -1.1


@pytest.mark.parametrize("simplify", [False, True])
def test_corridor_across_the_seam(simplify: bool) -> None:
    oracle = corridor(lambda s: PI - 0.5 + s, 0.3)
    settings = quick(seed=1, simplify=simplify)
    path = search_psi(oracle, settings, start_psi=PI - 0.5)
    check_path(oracle, path, settings, start_psi=PI - 0.5)
    # unwrapped: continuous through +pi, not a 2 pi jump back
    assert path.psi[-1] - path.psi[0] == pytest.approx(1.0, abs=0.31)
    assert path.psi.max() > PI
    assert np.abs(np.diff(path.psi)).max() < 1.0
    assert path.psi_wrapped.min() < -2.5 and path.psi_wrapped.max() > 2.5


def test_multi_turn_ramp_unwraps_and_respects_bound() -> None:
    # Ψ must climb 8 rad (more than a full turn) over s in [0, 1]
    oracle = corridor(lambda s: 8.0 * s, 0.2)
    settings = quick("RRT", seed=0, max_dpsi_ds=12.0)
    path = search_psi(oracle, settings, start_psi=0.0)
    check_path(oracle, path, settings, start_psi=0.0)
    assert path.psi[-1] - path.psi[0] == pytest.approx(8.0, abs=0.21)


def test_ramp_steeper_than_the_bound_has_no_plan() -> None:
    oracle = corridor(lambda s: 8.0 * s, 0.2)
    settings = quick(seed=0, max_dpsi_ds=6.0, time_limit=0.3)
    with pytest.raises(NoPlanError) as info:
        search_psi(oracle, settings, start_psi=0.0)
    assert info.value.reason == "no path found"
    # from the centre line at slope <= 6 the corridor (slope 8, half-width 0.2) is left where
    # 2 s = 0.2
    assert info.value.s == pytest.approx(0.1, abs=0.015)


@pytest.mark.parametrize("algorithm", ["RRTConnect", "KPIECE1"])
def test_fork_takes_the_branch_that_reaches_the_goal(algorithm: str) -> None:
    oracle = fork_map()
    settings = quick(algorithm, seed=2)
    path = search_psi(oracle, settings, start_psi=0.0)
    check_path(oracle, path, settings, start_psi=0.0)
    assert path.psi_at(0.7) < -0.5


def test_dead_end_branch_alone_reports_where_it_ends() -> None:
    fork = fork_map()

    def valid(s: np.ndarray, psi: np.ndarray) -> np.ndarray:
        # the lower branch only exists near the goal: reachable from s = 1 but not from s = 0
        return fork.valid(s, psi) & ((s <= 0.3) | (psi > 0.0) | (s >= 0.9))

    oracle = MapOracle(valid, fork.start, fork.goal)
    with pytest.raises(NoPlanError) as info:
        search_psi(oracle, quick(seed=0, time_limit=0.3), start_psi=0.0)
    assert info.value.reason == "no path found"
    assert 0.8 - 2 * SearchSettings().s_resolution <= info.value.s <= 0.8


def test_goal_set_the_oracle_rejects() -> None:
    fork = fork_map()
    oracle = MapOracle(fork.valid, fork.start, [(1.25, 1.75)])  # claims the dead end reaches s=1
    with pytest.raises(NoPlanError) as info:
        search_psi(oracle, quick(), start_psi=0.0)
    assert info.value.s == 1.0 and info.value.reason == "goal set infeasible"


@pytest.mark.parametrize("algorithm", ["RRTConnect", "BITstar", "PRM"])
def test_empty_slice_reports_its_s(algorithm: str) -> None:
    base = sine_map()

    def valid(s: np.ndarray, psi: np.ndarray) -> np.ndarray:
        return base.valid(s, psi) & ~((s >= 0.6) & (s <= 0.61))

    oracle = MapOracle(valid, base.start, base.goal)
    settings = quick(algorithm, seed=0, time_limit=0.3)
    with pytest.raises(NoPlanError) as info:
        search_psi(oracle, settings)
    assert info.value.reason == "no path found"
    assert 0.6 - 2 * settings.s_resolution <= info.value.s < 0.6
    assert "0.6" in str(info.value) or "0.59" in str(info.value)


def test_invalid_start_psi() -> None:
    oracle = sine_map()
    with pytest.raises(NoPlanError) as info:
        search_psi(oracle, quick(), start_psi=2.0)
    assert info.value.s == 0.0
    assert info.value.reason == "start_psi infeasible"
    assert "start_psi" in str(info.value)
    for bad in (math.nan, math.inf, "0.1", [0.1]):
        with pytest.raises(InputError, match="start_psi"):
            search_psi(oracle, quick(), start_psi=bad)  # type: ignore[arg-type]


def test_empty_end_sets() -> None:
    base = sine_map()
    with pytest.raises(NoPlanError) as info:
        search_psi(MapOracle(base.valid, [], base.goal), quick())
    assert info.value.s == 0.0
    with pytest.raises(NoPlanError) as info:
        search_psi(MapOracle(base.valid, base.start, []), quick())
    assert info.value.s == 1.0


def test_start_psi_is_kept() -> None:
    oracle = sine_map()
    settings = quick(seed=5)
    path = search_psi(oracle, settings, start_psi=-0.2)
    check_path(oracle, path, settings, start_psi=-0.2)
    assert path.psi[0] == pytest.approx(-0.2, abs=1e-12)


@pytest.mark.parametrize("algorithm", ["RRTConnect", "PRM", "RRTstar"])
def test_same_seed_same_path(algorithm: str) -> None:
    oracle = sine_map()
    a = search_psi(oracle, quick(algorithm, seed=11))
    b = search_psi(oracle, quick(algorithm, seed=11))
    c = search_psi(oracle, quick(algorithm, seed=12))
    assert np.array_equal(a.s, b.s) and np.array_equal(a.psi, b.psi)
    assert a.states_checked == b.states_checked
    assert not (a.s.shape == c.s.shape and np.array_equal(a.psi, c.psi))


def test_smoothing_reduces_roughness() -> None:
    oracle = sine_map()
    raw = search_psi(oracle, quick(seed=4, simplify=False))
    smooth = search_psi(oracle, quick(seed=4, simplify=True))
    check_path(oracle, raw, quick(seed=4))
    check_path(oracle, smooth, quick(seed=4))

    def bending(p: PsiPath) -> float:
        # total turning of the slope, on a common grid
        g = p.densify(0.001)
        sl = np.diff(g.psi) / np.diff(g.s)
        return float(np.abs(np.diff(sl)).sum())

    assert bending(smooth) < 0.7 * bending(raw)


def test_oracle_errors_propagate() -> None:
    base = sine_map()

    class Broken(MapOracle):
        def is_valid_batch(self, s: np.ndarray, psi: np.ndarray) -> np.ndarray:
            if np.any(s > 0.5):
                raise RuntimeError("map lookup failed")
            return super().is_valid_batch(s, psi)

    with pytest.raises(RuntimeError, match="map lookup failed"):
        search_psi(Broken(base.valid, base.start, base.goal), quick())

    class WrongShape(MapOracle):
        def is_valid_batch(self, s: np.ndarray, psi: np.ndarray) -> np.ndarray:
            return np.ones(len(s) + 1, dtype=bool)

    with pytest.raises(InputError, match="is_valid_batch"):
        search_psi(WrongShape(base.valid, base.start, base.goal), quick())


@hsettings(deadline=None, max_examples=30)
@given(
    steps=st.lists(st.floats(1e-3, 1.0), min_size=1, max_size=12),
    psi=st.lists(st.floats(-20.0, 20.0), min_size=13, max_size=13),
    ds=st.floats(1e-3, 0.5),
)
def test_psipath_densify_keeps_the_curve(steps: list[float], psi: list[float], ds: float) -> None:
    s = np.concatenate([[0.0], np.cumsum(steps)])
    s /= s[-1]
    p = PsiPath(s, np.array(psi[: s.size]))
    d = p.densify(ds)
    assert np.diff(d.s).max() <= ds * (1 + 1e-9)
    assert np.all(np.isin(p.s, d.s))
    assert np.allclose(d.psi, p.psi_at(d.s), atol=1e-9)
    q = np.linspace(0.0, 1.0, 57)
    assert np.allclose(d.psi_at(q), p.psi_at(q), atol=1e-9)


@hsettings(deadline=None, max_examples=6)
@given(
    amp=st.floats(0.0, 2.5),
    phase=st.floats(-PI, PI),
    width=st.floats(0.15, 0.6),
    seed=st.integers(0, 1000),
)
def test_random_corridors(amp: float, phase: float, width: float, seed: int) -> None:
    oracle = corridor(lambda s: phase + amp * np.sin(2 * PI * s), width)
    settings = quick(seed=seed)
    path = search_psi(oracle, settings)
    check_path(oracle, path, settings)


# --------------------------------------------------------------------------------------------
# the directed motion validator inside OMPL


def test_motion_validator_direction() -> None:
    from ompl import base as ob

    from planner.planning.search import _Checker, _ompl_classes

    checker = _Checker(corridor(lambda s: 0.0 * s, PI), SearchSettings())
    space = ob.CompoundStateSpace()
    rv = ob.RealVectorStateSpace(1)
    b = ob.RealVectorBounds(1)
    b.setLow(0.0)
    b.setHigh(1.0)
    rv.setBounds(b)
    space.addSubspace(rv, 1.0)
    space.addSubspace(ob.SO2StateSpace(), 1.0)
    si = ob.SpaceInformation(space)

    def state(s: float, psi: float) -> object:
        x = si.allocState()
        x[0][0] = s
        x[1].value = psi
        return x

    validator = _ompl_classes()["motion_validator"]
    directed = validator(si, checker, False)
    symmetric = validator(si, checker, True)
    a, b2 = state(0.2, 0.0), state(0.3, 1.0)
    assert directed.checkMotion(a, b2)  # slope 10 <= 20
    assert not directed.checkMotion(b2, a)  # backwards in s
    assert symmetric.checkMotion(b2, a)
    assert not directed.checkMotion(a, state(0.2, 0.5))  # equal s
    assert not directed.checkMotion(a, state(0.25, 1.5))  # slope 30 > 20
    # across the seam the short way: 3.0 -> -3.0 is +0.28 rad, not -6 rad
    assert directed.checkMotion(state(0.5, 3.0), state(0.52, -3.0))
    del directed, symmetric, a, b2


def test_segment_check_matches_brute_force() -> None:
    """The (coarse-to-fine) batched segment check equals checking every state one by one."""
    from planner.planning.search import _Checker

    settings = SearchSettings()
    # thin obstacles, narrower than the coarse stride, so only the fine pass can see them
    oracle = MapOracle(
        lambda s, psi: (np.abs(np.sin(157.0 * s + 3.0 * psi)) > 0.02) & (np.abs(psi) < 3.0),
        [(-1.0, 1.0)],
        [(-1.0, 1.0)],
    )
    checker = _Checker(oracle, settings)
    rng = np.random.default_rng(5)
    s0 = rng.uniform(0.0, 0.9, 400)
    s1 = s0 + rng.uniform(-0.02, 0.5, 400)
    p0 = rng.uniform(-2.0, 2.0, 400)
    p1 = p0 + rng.uniform(-1.0, 1.0, 400) * 20.0 * np.abs(s1 - s0)
    got = checker.pairs_ok(s0, p0, s1, p1)
    want = np.zeros(400, dtype=bool)
    for k in range(400):
        ds, dp = s1[k] - s0[k], p1[k] - p0[k]
        if ds <= 0.0 or abs(dp) > 20.0 * ds:
            continue
        n = max(1, math.ceil(ds / 0.005 - 1e-9), math.ceil(abs(dp) / 0.01 - 1e-9))
        t = np.linspace(0.0, 1.0, n + 1)
        want[k] = all(oracle.is_valid(s0[k] + x * ds, float(wrap(p0[k] + x * dp))) for x in t)
    assert np.array_equal(got, want)
    assert 20 < want.sum() < 380  # both outcomes are exercised


def test_rrtconnect_trees_grow_in_opposite_s_directions() -> None:
    from ompl import base as ob
    from ompl import util as ou

    from planner.planning.search import _Checker, _goal_samples, _OmplProblem

    oracle = sine_map()
    settings = quick(seed=7)
    checker = _Checker(oracle, settings)
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(7)
    problem = _OmplProblem(
        checker, settings, [0.0], oracle.goal, _goal_samples(checker, oracle.goal)
    )
    try:
        assert problem.solve(2.0, 0)
        s, _ = problem.solution_states()
        assert s[0] == 0.0 and s[-1] == 1.0 and np.all(np.diff(s) > 0.0)
        pd = ob.PlannerData(problem.si)
        problem.planner.getPlannerData(pd)
        n = pd.numVertices()
        vs = np.array([pd.getVertex(i).getState()[0][0] for i in range(n)])
        tags = np.array([pd.getVertex(i).getTag() for i in range(n)])
        edges = [(i, j) for i in range(n) for j in pd.getEdges(i)]
        pd.clear()
        del pd
    finally:
        problem.close()
        ou.setLogLevel(level)
    # the goal tree (tag 2) grew backwards from s = 1, the start tree (tag 1) forwards
    assert np.any((tags == 2) & (vs < 0.95))
    assert np.any((tags == 1) & (vs > 0.05))
    # OMPL stores start-tree edges parent -> child and goal-tree edges child -> parent: with a
    # correctly directed validator every stored edge increases s
    assert edges and all(vs[i] < vs[j] for i, j in edges)


def test_tree_front_stops_at_the_empty_slice() -> None:
    from ompl import util as ou

    from planner.planning.search import _Checker, _goal_samples, _OmplProblem, _reached_front

    base = sine_map()

    def valid(s: np.ndarray, psi: np.ndarray) -> np.ndarray:
        return base.valid(s, psi) & ~((s >= 0.6) & (s <= 0.61))

    oracle = MapOracle(valid, base.start, base.goal)
    settings = quick(seed=3)
    checker = _Checker(oracle, settings)
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(3)
    problem = _OmplProblem(
        checker, settings, [0.0], oracle.goal, _goal_samples(checker, oracle.goal)
    )
    try:
        assert not problem.solve(0.3, 0)
        g = problem.graph()
        fs, _ = _reached_front(g, g.starts)
    finally:
        problem.close()
        ou.setLogLevel(level)
    # the start tree gets close to the slice but never past it (the goal tree is beyond it)
    assert 0.55 < fs.max() < 0.6
    assert g.s.max() > 0.61


def test_ompl_log_level_restored_and_nothing_printed(capfd: pytest.CaptureFixture[str]) -> None:
    from ompl import util as ou

    level = ou.getLogLevel()
    search_psi(sine_map(), quick("KPIECE1", seed=0))
    with pytest.raises(NoPlanError):
        search_psi(corridor(lambda s: 8.0 * s, 0.2), quick(max_dpsi_ds=6.0, time_limit=0.1))
    assert ou.getLogLevel() == level
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_no_nanobind_leaks_in_subprocess() -> None:
    code = textwrap.dedent(
        """
        import numpy as np
        from planner.errors import NoPlanError
        from planner.planning.search import SearchSettings, search_psi

        class M:
            def __init__(self, gap):
                self.gap = gap
            def is_valid_batch(self, s, psi):
                c = 1.5 * np.sin(2 * np.pi * s)
                ok = np.abs((psi - c + np.pi) % (2 * np.pi) - np.pi) <= 0.3
                return ok & ~((s >= self.gap) & (s <= self.gap + 0.01))
            def is_valid(self, s, psi):
                return bool(self.is_valid_batch(np.array([s]), np.array([psi]))[0])
            def start_set(self):
                return [(-0.3, 0.3)]
            def goal_set(self):
                return [(-0.3, 0.3)]

        for alg in ["RRTConnect", "RRT", "RRTstar", "PRM", "KPIECE1", "BITstar"]:
            search_psi(M(2.0), SearchSettings(time_limit=2.0, algorithm=alg))
            try:
                search_psi(M(0.6), SearchSettings(time_limit=0.1, algorithm=alg))
            except NoPlanError:
                pass
        print("done")
        """
    )
    env = dict(os.environ)
    env["PYTHONPATH"] = str(REPO) + os.pathsep + env.get("PYTHONPATH", "")
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=REPO,
        env=env,
        check=False,
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "done"  # nothing else printed (OMPL is silenced)
    assert "leaked" not in out.stderr
    assert out.stderr.strip() == ""


# --------------------------------------------------------------------------------------------
# straight-line baseline


def test_straight_line_feasible() -> None:
    oracle = corridor(lambda s: 0.3 * s, 0.5)
    path = straight_line_psi(oracle, 0.1, SearchSettings())
    assert path.planner_name == "straight_line"
    assert np.all(path.psi == 0.1)
    assert path.s[0] == 0.0 and path.s[-1] == 1.0
    assert np.diff(path.s).max() <= SearchSettings().s_resolution + 1e-12


def test_straight_line_reports_first_failing_s() -> None:
    # |0 - 2 s| <= 0.5 fails for s > 0.25
    oracle = corridor(lambda s: 2.0 * s, 0.5)
    with pytest.raises(NoPlanError) as info:
        straight_line_psi(oracle, 0.0, SearchSettings())
    assert info.value.s == pytest.approx(0.25, abs=1e-6)
    assert info.value.s > 0.25
    with pytest.raises(NoPlanError) as info:
        straight_line_psi(oracle, 2.5, SearchSettings())
    assert info.value.s == 0.0
