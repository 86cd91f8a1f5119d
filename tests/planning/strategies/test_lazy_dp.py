"""The compiled bottleneck programme and its lazy evaluation against a plain full-grid solve."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.errors import InternalError
from planner.planning.strategies.margin.bottleneck import window_max
from planner.planning.strategies.margin.lazy_dp import _back, _forward, dp_solve, lazy_bottleneck


def reference(m: np.ndarray, w: int, start: int = -1) -> float:
    """The programme with numpy rolls, written apart from the kernel (value only)."""
    n = m.shape[1]
    v = m[0].copy()
    if start >= 0:
        v[np.arange(n) != start] = -np.inf
    ww = min(w, n // 2)
    for k in range(1, m.shape[0]):
        win = np.max([np.roll(v, r) for r in range(-ww, ww + 1)], axis=0)
        v = np.minimum(m[k], win)
    return float(v.max())


def path_value(m: np.ndarray, cells: np.ndarray, w: int) -> float:
    """The value of a path, after checking it is one (a cell per row, steps within w)."""
    n = m.shape[1]
    assert cells.shape == (m.shape[0],)
    steps = (np.diff(cells) + n // 2) % n - n // 2
    assert np.all(np.abs(steps) <= w)
    return float(m[np.arange(m.shape[0]), cells].min())


def grids():
    @st.composite
    def make(draw):
        k, n = draw(st.integers(2, 12)), draw(st.integers(3, 40))
        seed = draw(st.integers(0, 2**31 - 1))
        rng = np.random.default_rng(seed)
        m = rng.normal(size=(k, n))
        m[rng.random((k, n)) < draw(st.floats(0.0, 0.6))] = -np.inf
        w = draw(st.integers(0, 5))
        start = draw(st.integers(-1, n - 1))
        return m, w, start, seed

    return make()


@settings(max_examples=200, deadline=None)
@given(grids())
def test_kernel_equals_numpy_programme(case):
    m, w, start, _ = case
    value, cells = dp_solve(m, w, start)
    ref = reference(m, w, start)
    assert value == ref
    if math.isfinite(ref):
        assert path_value(m, cells, w) == value
        if start >= 0:
            assert cells[0] == start
    else:
        assert cells.size == 0


def test_kernel_ties_match_window_max():
    rng = np.random.default_rng(3)
    for w in range(0, 12):
        v = rng.integers(0, 3, size=17).astype(float)  # many ties
        v[rng.random(17) < 0.2] = -np.inf
        best, arg = window_max(v, w)
        m = np.stack([v, np.full(17, np.inf)])
        fwd = _forward(m, w, -1)
        assert np.array_equal(fwd[1], best)
        # read back from each end cell: the parent is window_max's argmax (nearest on ties)
        for end in range(17):
            assert _back(fwd, w, end)[0] == arg[end]


@settings(max_examples=200, deadline=None)
@given(grids(), st.floats(0.0, 3.0))
def test_lazy_equals_full_evaluation(case, slack):
    """Exact values m, bound m + random slack: the lazy optimum is the full-grid optimum."""
    m, w, start, seed = case
    rng = np.random.default_rng(seed + 1)
    upper = m + slack * rng.random(m.shape)
    upper[rng.random(m.shape) < 0.1] = np.inf  # no bound at all at some states
    upper[np.isneginf(m) & (rng.random(m.shape) < 0.5)] = -np.inf  # some known infeasible
    asked = np.zeros(m.shape, dtype=bool)

    def exact(r, c):
        assert not np.any(asked[r, c]), "a state was evaluated twice"
        asked[r, c] = True
        return m[r, c]

    res = lazy_bottleneck(upper, exact, w, start=start)
    ref = reference(m, w, start)
    assert res.value == ref
    assert res.n_evaluated == int(asked.sum())
    if math.isfinite(ref):
        assert path_value(m, res.cells, w) == ref
        assert np.all(
            asked[np.arange(m.shape[0]), res.cells]
            | np.isneginf(upper[np.arange(m.shape[0]), res.cells])
        )
    # the reported values are exact where evaluated, nan where never asked
    seen = ~np.isnan(res.values)
    assert np.array_equal(res.values[seen & asked], m[seen & asked])
    assert not np.any(seen & ~asked & ~np.isneginf(upper))


def test_lazy_evaluates_fewer_states_with_a_tight_bound():
    """A wall across the middle row whose bound is tight on most of it (as the joint term is
    near a joint limit): only the states whose bound exceeds the optimum are asked."""
    k, n, w = 101, 360, 11
    rng = np.random.default_rng(0)
    m = 5.0 + rng.random((k, n))
    m[50, :] = np.linspace(0.0, 2.0, n)
    upper = m.copy()
    upper[50, :300] += 0.1
    upper[50, 300:] = 10.0  # no information there
    known = np.ones((k, n), dtype=bool)
    known[50, :] = False
    res = lazy_bottleneck(upper, lambda r, c: m[r, c], w, known=known)
    assert res.value == reference(m, w) == 2.0
    # needed: the 60 uninformed states and the ~17 whose bound exceeds 2.0; a few more are
    # asked as row neighbours of the paths
    assert 60 <= res.n_evaluated <= 120


def test_lazy_refuses_a_bound_below_the_value():
    m = np.zeros((3, 4))
    with pytest.raises(InternalError):
        lazy_bottleneck(m - 1.0, lambda r, c: m[r, c], 1)


@settings(max_examples=200, deadline=None)
@given(grids(), st.floats(0.0, 3.0))
def test_lazy_with_tightening_equals_full_evaluation(case, slack):
    """A `tighten` step (as the witness bounds) that lowers random open bounds towards the
    exact values and reveals some infeasible states: still the full-grid optimum, with no
    state asked twice or after it was revealed."""
    m, w, start, seed = case
    rng = np.random.default_rng(seed + 2)
    upper = m + slack * rng.random(m.shape)
    asked = np.zeros(m.shape, dtype=bool)
    calls = []

    def exact(r, c):
        assert not np.any(asked[r, c]), "a state was evaluated twice"
        asked[r, c] = True
        return m[r, c]

    def tighten(r, c, vals, done):
        calls.append(r.size)
        pick = ~done & (rng.random(m.shape) < 0.3)
        reveal = pick & np.isneginf(m)
        vals[reveal], done[reveal] = -np.inf, True
        lower = pick & ~reveal
        vals[lower] = np.minimum(vals[lower], m[lower] + slack * rng.random(m.shape)[lower])

    res = lazy_bottleneck(upper, exact, w, start=start, tighten=tighten)
    ref = reference(m, w, start)
    assert res.value == ref
    assert len(calls) == res.rounds - 1
    if math.isfinite(ref):
        assert path_value(m, res.cells, w) == ref
