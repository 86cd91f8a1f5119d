"""Tests for planner.core.intervals: circle interval sets and the sinusoid inequality solver."""

from __future__ import annotations

import copy
import itertools
import json
import math
import pickle

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from planner.core.angles import wrap_angle
from planner.core.intervals import (
    TOL,
    IntervalSet,
    arc,
)
from planner.core.sinusoid import sinusoid_between, sinusoid_geq, sinusoid_geq_batch
from planner.errors import InputError, PlannerError

PI = math.pi
TWO_PI = 2.0 * math.pi

#: dense membership grid for the set algebra (20,000 points on the circle)
GRID = np.linspace(-PI, PI, 20_000, endpoint=False) + 1.234e-5
#: grid points this close to a boundary are not compared [rad]
EDGE = 1e-9

#: fine grid (step 1e-5) for the sinusoid solver
STEP = 1e-5
FINE = np.arange(-PI, PI, STEP)
FINE_SIN = np.sin(FINE)
FINE_COS = np.cos(FINE)

SETTINGS = settings(deadline=None, max_examples=150, suppress_health_check=[HealthCheck.too_slow])


# ---------------------------------------------------------------------------------------------
# helpers and strategies


def circ(x: np.ndarray | float, y: float) -> np.ndarray:
    """Circular distance, computed independently of the module."""
    d = np.abs(np.mod(np.asarray(x) - y, TWO_PI))
    return np.minimum(d, TWO_PI - d)


def near_any(x: np.ndarray, ends: list[float], eps: float) -> np.ndarray:
    mask = np.zeros(x.shape, dtype=bool)
    for e in ends:
        mask |= circ(x, e) <= eps
    return mask


def ends_of(*sets: IntervalSet) -> list[float]:
    return [v for s in sets for piece in s.intervals for v in piece]


def raw_member(pairs: list[tuple[float, float]], x: np.ndarray) -> np.ndarray:
    """Reference membership of the arcs described by raw (lo, hi) pairs."""
    out = np.zeros(x.shape, dtype=bool)
    for lo, hi in pairs:
        length = hi - lo if lo <= hi else (hi - lo) % TWO_PI
        if length >= TWO_PI:
            out[:] = True
            continue
        out |= np.mod(x - lo, TWO_PI) <= length
    return out


def check_canonical(s: IntervalSet) -> None:
    p = s.intervals
    for lo, hi in p:
        assert -PI <= lo <= hi <= PI
    for (_, h0), (l1, _) in itertools.pairwise(p):
        assert l1 - h0 > TOL
    if p:
        assert (p[0][0] == -PI) == (p[-1][1] == PI)
    assert s.is_full == (p == [(-PI, PI)])


ANGLES = st.one_of(
    st.floats(-4.0, 4.0, allow_nan=False),
    st.sampled_from([-PI, PI, 0.0, 1.0, -1.0, 2.0, -2.5, -PI + 1e-13, PI - 1e-13]),
)
PAIRS = st.one_of(
    st.tuples(ANGLES, ANGLES),
    ANGLES.map(lambda x: (x, x)),
    ANGLES.map(lambda x: (x, x + 3e-13)),
    st.tuples(ANGLES, st.floats(0.0, 7.0)).map(lambda t: (t[0], t[0] + t[1])),
)
RAW = st.lists(PAIRS, max_size=4)
SETS = RAW.map(IntervalSet)


# ---------------------------------------------------------------------------------------------
# wrap_angle, arc, construction


def test_wrap_angle_scalar_and_array() -> None:
    assert wrap_angle(0.5) == 0.5
    assert wrap_angle(-PI) == -PI
    assert wrap_angle(PI) == -PI
    assert wrap_angle(3 * PI) == pytest.approx(-PI)
    assert wrap_angle(-0.5 - 4 * PI) == pytest.approx(-0.5, abs=1e-12)
    assert isinstance(wrap_angle(1), float)
    assert math.isnan(wrap_angle(math.inf))
    x = np.linspace(-50.0, 50.0, 100_001)
    w = wrap_angle(x)
    assert w.shape == x.shape
    assert np.all((w >= -PI) & (w < PI))
    assert np.allclose(np.cos(w), np.cos(x), atol=1e-12)
    assert np.allclose(np.sin(w), np.sin(x), atol=1e-12)
    inside = (x >= -PI) & (x < PI)
    assert np.array_equal(w[inside], x[inside])  # bit for bit
    tiny_below = np.nextafter(-PI, -4.0)
    assert -PI <= wrap_angle(tiny_below) < PI
    assert wrap_angle(np.array([[PI, -PI]])).tolist() == [[-PI, -PI]]


def test_empty_and_full() -> None:
    e, f = IntervalSet.empty(), IntervalSet.full()
    assert e.is_empty and not e and len(e) == 0 and e.intervals == []
    assert f.is_full and f and len(f) == 1 and f.intervals == [(-PI, PI)]
    assert IntervalSet() == e and IntervalSet([]) == e and IntervalSet(np.zeros((0, 2))) == e
    assert e.measure() == 0.0 and f.measure() == TWO_PI
    assert ~e == f and ~f == e
    assert e | f == f and e & f == e and f - e == f and e - f == e and f - f == e
    assert f.arcs() == [(-PI, PI)] and e.arcs() == []
    assert repr(e) == "IntervalSet.empty()" and repr(f) == "IntervalSet.full()"


def test_construction_cases() -> None:
    assert IntervalSet([(0.0, 1.0)]).intervals == [(0.0, 1.0)]
    # lo > hi wraps through ±pi
    assert IntervalSet([(2.0, -2.0)]).intervals == [(-PI, -2.0), (2.0, PI)]
    # values outside [-pi, pi] are wrapped
    s = IntervalSet([(3.0, 4.0)])
    assert s.isclose(IntervalSet([(3.0, PI), (-PI, 4.0 - TWO_PI)]), atol=1e-15)
    s = IntervalSet([(-4.0, -3.5)])
    assert s.isclose(IntervalSet([(-4.0 + TWO_PI, -3.5 + TWO_PI)]), atol=1e-15)
    # 2 pi or more is the whole circle, also out of range and for lo > hi just below 2 pi
    assert IntervalSet([(-PI, PI)]).is_full
    assert IntervalSet([(-10.0, 10.0)]).is_full
    assert IntervalSet([(1.0, 1.0 + TWO_PI)]).is_full
    assert IntervalSet([(1.0, 1.0 - 1e-14)]).is_full
    # lo == hi is a point, also at the seam
    assert IntervalSet([(1.0, 1.0)]).intervals == [(1.0, 1.0)]
    assert IntervalSet([(PI, PI)]).intervals == [(-PI, -PI), (PI, PI)]
    assert IntervalSet([(-PI, -PI)]) == IntervalSet([(PI, PI)]) == IntervalSet([(PI, -PI)])
    # overlapping and touching pieces merge, within the tolerance too
    assert IntervalSet([(0.0, 1.0), (0.5, 2.0), (-1.0, -0.5)]).intervals == [
        (-1.0, -0.5),
        (0.0, 2.0),
    ]
    assert IntervalSet([(0.0, 1.0), (1.0, 2.0)]).intervals == [(0.0, 2.0)]
    assert IntervalSet([(0.0, 1.0), (1.0 + 5e-13, 2.0)]).intervals == [(0.0, 2.0)]
    assert len(IntervalSet([(0.0, 1.0), (1.0 + 1e-9, 2.0)])) == 2
    assert IntervalSet([(0.0, 1.0), (1.0 + 1e-9, 2.0)], tol=1e-8).intervals == [(0.0, 2.0)]
    # ends within the tolerance of ±pi snap onto the seam and join across it
    assert IntervalSet([(2.0, PI - 1e-13), (-PI + 1e-13, -2.0)]).intervals == [
        (-PI, -2.0),
        (2.0, PI),
    ]
    # a set touching the seam on one side is written on both
    assert IntervalSet([(2.0, PI)]).intervals == [(-PI, -PI), (2.0, PI)]
    assert IntervalSet([(-PI, 0.0)]).intervals == [(-PI, 0.0), (PI, PI)]
    # pieces covering everything
    assert IntervalSet([(-PI, 0.0), (0.0, PI)]).is_full
    assert IntervalSet([(2.0, 1.0), (0.5, 2.5)]).is_full
    # numpy input, other iterables, IntervalSet input, from_pieces
    a = IntervalSet(np.array([[0.0, 1.0], [2.0, 3.0]]))
    assert a == IntervalSet.from_pieces([[0.0, 1.0], [2.0, 3.0]]) == IntervalSet(a)
    assert arc(2.0, -2.0) == IntervalSet([(2.0, -2.0)])
    assert arc(0.3, 0.3).intervals == [(0.3, 0.3)]


@pytest.mark.parametrize(
    "bad",
    [[(0.0, math.nan)], [(math.inf, 1.0)], [(1.0,)], [(1.0, 2.0, 3.0)], ["ab"], [None]],
)
def test_construction_rejects_bad_pairs(bad: list) -> None:
    with pytest.raises(InputError, match=r"pieces\[0\]"):
        IntervalSet(bad)


def test_construction_rejects_bad_array_shape() -> None:
    with pytest.raises(InputError, match="shape"):
        IntervalSet(np.zeros((2, 3)))
    assert issubclass(InputError, PlannerError) and issubclass(InputError, ValueError)


@SETTINGS
@given(RAW)
def test_construction_matches_reference_membership(pairs: list[tuple[float, float]]) -> None:
    s = IntervalSet(pairs)
    check_canonical(s)
    ends = [float(wrap_angle(v)) for pair in pairs for v in pair] + [-PI]
    ok = ~near_any(GRID, ends, EDGE)
    assert np.array_equal(s.contains(GRID)[ok], raw_member(pairs, GRID)[ok])


# ---------------------------------------------------------------------------------------------
# value semantics


def test_immutable_hashable_picklable() -> None:
    s = IntervalSet([(0.0, 1.0), (2.0, -2.0)])
    with pytest.raises(AttributeError):
        s._p = ()  # type: ignore[misc]
    with pytest.raises(AttributeError):
        s.foo = 1  # type: ignore[attr-defined]
    with pytest.raises(AttributeError):
        del s._p
    assert s == IntervalSet([(2.0, -2.0), (0.0, 1.0)])
    assert hash(s) == hash(IntervalSet([(2.0, -2.0), (0.0, 1.0)]))
    assert len({s, IntervalSet(s.intervals), IntervalSet.full()}) == 2
    assert s != IntervalSet([(0.0, 1.0)])
    assert s != "not a set"
    for t in (pickle.loads(pickle.dumps(s)), copy.copy(s), copy.deepcopy(s)):
        assert t == s
    assert pickle.loads(pickle.dumps(IntervalSet.full())).is_full
    s.intervals.append((5.0, 6.0))  # a copy: the set does not change
    assert len(s) == 3


def test_iter_len_bool_repr_to_list() -> None:
    s = IntervalSet([(0.0, 1.0), (2.0, -2.0)])
    assert list(s) == [(-PI, -2.0), (0.0, 1.0), (2.0, PI)]
    assert len(s) == 3 and bool(s)
    assert repr(s) == "IntervalSet([(-pi, -2), (0, 1), (2, pi)])"
    text = json.dumps(s.to_list())
    assert IntervalSet(json.loads(text)) == s
    assert s.to_list() == [[-PI, -2.0], [0.0, 1.0], [2.0, PI]]
    assert 0.5 in s and 1.5 not in s and PI in s and -PI in s


def test_isclose_and_hausdorff() -> None:
    a = IntervalSet([(0.0, 1.0)])
    assert a.hausdorff(a) == 0.0
    assert a.isclose(IntervalSet([(1e-10, 1.0 - 1e-10)]))
    assert not a.isclose(IntervalSet([(0.0, 1.1)]))
    assert a.hausdorff(IntervalSet([(0.0, 1.1)])) == pytest.approx(0.1)
    # a hole in the middle of the other set is seen
    holed = IntervalSet([(0.0, 0.4), (0.6, 1.0)])
    assert a.hausdorff(holed) == pytest.approx(0.1)
    # an extra point far away is seen
    assert a.hausdorff(a | arc(3.0, 3.0)) == pytest.approx(2.0)
    # across the seam
    b = IntervalSet([(3.0, -3.0)])
    assert b.isclose(IntervalSet([(3.0 + 1e-11, -3.0 - 1e-11)]), atol=1e-10)
    assert IntervalSet.empty().hausdorff(IntervalSet.empty()) == 0.0
    assert IntervalSet.empty().hausdorff(a) == math.inf
    assert a.hausdorff(IntervalSet.full()) == pytest.approx(PI - 0.5)  # farthest: 0.5 + pi
    assert IntervalSet.full().isclose(IntervalSet([(-PI, PI - 1e-10)]))


@SETTINGS
@given(SETS, SETS)
def test_hausdorff_is_symmetric_and_matches_grid(a: IntervalSet, b: IntervalSet) -> None:
    h = a.hausdorff(b)
    assert h == b.hausdorff(a)
    if not (a and b):
        assert h == (0.0 if a == b else math.inf)
        return

    def directed(x: IntervalSet, y: IntervalSet) -> float:
        # distance to y is 1-Lipschitz: sampling x on the grid plus its own ends is within
        # one grid step of the supremum
        pts = np.concatenate([GRID[x.contains(GRID)], np.array(ends_of(x))])
        return float(np.max(y.distance(pts)))

    approx = max(directed(a, b), directed(b, a))
    assert approx <= h + 1e-12
    assert h <= approx + TWO_PI / GRID.size + 1e-12
    assert a.isclose(b, atol=h + 1e-15) and (h < 1e-300 or not a.isclose(b, atol=0.5 * h))


# ---------------------------------------------------------------------------------------------
# set algebra


def test_operations_by_hand() -> None:
    a = IntervalSet([(0.0, 1.0)])
    b = IntervalSet([(1.0, 2.0)])
    assert (a | b).intervals == [(0.0, 2.0)]
    assert (a & b).intervals == [(1.0, 1.0)]  # closed sets meet in a point
    assert (a - b) == a  # closure of a \ b keeps the shared end
    assert (a - a).is_empty
    assert (~a).intervals == [(-PI, 0.0), (1.0, PI)]
    assert ~~a == a
    # complement of a point (or of a sliver shorter than the tolerance) is everything
    assert (~arc(0.5, 0.5)).is_full
    assert (~IntervalSet([(0.5, 0.5 + 1e-13)])).is_full
    assert (~IntervalSet([(PI, PI)])).is_full
    # complement across the seam
    c = IntervalSet([(2.0, -2.0)])
    assert (~c).intervals == [(-2.0, 2.0)]
    assert ~IntervalSet([(-2.0, 2.0)]) == c
    assert (~IntervalSet([(-PI, 0.0)])).intervals == [(-PI, -PI), (0.0, PI)]
    # intersection across the seam
    assert (c & IntervalSet([(2.5, -2.5)])).intervals == [(-PI, -2.5), (2.5, PI)]
    assert (c & IntervalSet([(-2.5, 2.5)])).intervals == [(-2.5, -2.0), (2.0, 2.5)]
    # union through the seam closes the circle
    assert (c | IntervalSet([(-2.0, 2.0)])).is_full
    # difference
    assert (IntervalSet([(0.0, 2.0)]) - IntervalSet([(1.0, 3.0)])).intervals == [(0.0, 1.0)]
    assert (IntervalSet([(0.0, 2.0)]) - arc(1.0, 1.0)).intervals == [(0.0, 2.0)]
    assert (arc(1.5, 1.5) - IntervalSet([(0.0, 1.0)])).intervals == [(1.5, 1.5)]
    assert (arc(1.0, 1.0) - IntervalSet([(0.0, 1.0)])).is_empty
    assert (IntervalSet([(PI, PI)]) - a).intervals == [(-PI, -PI), (PI, PI)]
    assert (IntervalSet([(PI, PI)]) - c).is_empty
    assert (c - IntervalSet([(-PI, -2.0)])).intervals == [(-PI, -PI), (2.0, PI)]
    assert (c - IntervalSet([(PI, PI)])) == c
    full_minus = IntervalSet.full() - IntervalSet([(0.0, 1.0)])
    assert full_minus == ~IntervalSet([(0.0, 1.0)])
    # operators and method forms agree, methods take raw pairs too
    assert a | b == a.union(b) == a.union([(1.0, 2.0)])
    assert a & b == a.intersection(b)
    assert a - b == a.difference(b)
    assert ~a == a.complement()
    with pytest.raises(TypeError):
        _ = a | 3  # type: ignore[operator]


def test_union_all_and_intersect_all() -> None:
    sets = [IntervalSet([(k * 0.5, k * 0.5 + 0.6)]) for k in range(-6, 6)]
    u = IntervalSet.union_all(sets)
    acc = IntervalSet.empty()
    for s in sets:
        acc = acc | s
    assert u == acc
    i = IntervalSet.intersect_all([IntervalSet([(-1.0, 2.0)]), arc(0.0, 3.0), arc(1.0, -3.0)])
    assert i.intervals == [(1.0, 2.0)]
    assert IntervalSet.intersect_all([]).is_full
    assert IntervalSet.union_all([]).is_empty
    assert IntervalSet.union_all([sets[0], IntervalSet.full()]).is_full


def test_tiny_pieces_are_kept_exactly() -> None:
    tiny = IntervalSet([(0.3, 0.3 + 1e-11)])
    assert len(tiny) == 1 and tiny.measure() == pytest.approx(1e-11, rel=1e-4)
    assert tiny.contains(0.3 + 5e-12) and not tiny.contains(0.3 + 2e-11)
    assert (tiny | IntervalSet([(0.0, 0.2)])).intervals == [(0.0, 0.2), (0.3, 0.3 + 1e-11)]
    assert (tiny & IntervalSet([(0.0, 0.2)])).is_empty


@SETTINGS
@given(SETS, SETS)
def test_algebra_matches_grid(a: IntervalSet, b: IntervalSet) -> None:
    ca, cb = a.contains(GRID), b.contains(GRID)
    ok = ~near_any(GRID, [*ends_of(a, b), -PI], EDGE)
    results = {
        "union": (a | b, ca | cb),
        "intersection": (a & b, ca & cb),
        "complement": (~a, ~ca),
        "difference": (a - b, ca & ~cb),
    }
    for name, (s, expected) in results.items():
        check_canonical(s)
        assert np.array_equal(s.contains(GRID)[ok], expected[ok]), name


@SETTINGS
@given(SETS, SETS)
def test_de_morgan_and_measures(a: IntervalSet, b: IntervalSet) -> None:
    ok = ~near_any(GRID, [*ends_of(a, b), -PI], EDGE)
    lhs, rhs = ~(a | b), ~a & ~b
    assert np.array_equal(lhs.contains(GRID)[ok], rhs.contains(GRID)[ok])
    assert lhs.measure() == pytest.approx(rhs.measure(), abs=1e-9)
    # closure of a union is the union of closures, so this one holds as sets
    assert (~(a & b)).isclose(~a | ~b, atol=1e-9)
    assert (a | b).measure() + (a & b).measure() == pytest.approx(
        a.measure() + b.measure(), abs=1e-9
    )
    assert (~a).measure() == pytest.approx(TWO_PI - a.measure(), abs=1e-9)
    assert (a - b).measure() == pytest.approx(a.measure() - (a & b).measure(), abs=1e-9)
    assert (a - b & b).measure() == pytest.approx(0.0, abs=1e-9)
    assert a.measure() == pytest.approx(
        np.count_nonzero(a.contains(GRID)) * TWO_PI / GRID.size,
        abs=(len(a) + 1) * TWO_PI / GRID.size,
    )
    assert 0.0 <= a.measure() <= TWO_PI
    # laws that hold exactly
    assert a | b == b | a and a & b == b & a
    assert a | a == a and a & a == a and (a - a).is_empty
    assert a | IntervalSet.empty() == a and a & IntervalSet.full() == a
    assert (a & b) | a == a


@SETTINGS
@given(SETS)
@example(IntervalSet([(0.0, 1.3e-12), (0.5, 1.0)]))
def test_complement_involution_on_regular_sets(a: IntervalSet) -> None:
    r = a.prune(1e-9)
    assert ~~r == r
    # in general ~~a drops exactly the isolated points and the slivers narrower than TOL
    twice = (~~a).arcs()
    own = a.arcs()
    assert all(x in own for x in twice)
    lengths = [hi - lo if lo <= hi else hi - lo + TWO_PI for lo, hi in own]
    assert all(x in twice for x, w in zip(own, lengths, strict=True) if w > 2 * TOL)


# ---------------------------------------------------------------------------------------------
# queries


def test_contains_scalar_array_and_tolerance() -> None:
    s = IntervalSet([(0.0, 1.0), (2.5, -2.5)])
    assert s.contains(0.0) is True and s.contains(1.0) is True and s.contains(1.0001) is False
    assert s.contains(PI) and s.contains(-PI) and s.contains(3 * PI) and s.contains(0.5 + TWO_PI)
    assert s.contains(1) is True and s.contains(np.float32(0.5)) is True
    assert not s.contains(math.nan)
    arr = np.array([[0.5, 1.5], [-2.6, 2.6 + TWO_PI]])
    got = s.contains(arr)
    assert got.dtype == bool and got.shape == (2, 2)
    assert got.tolist() == [[True, False], [True, True]]
    assert s.contains([0.5, -2.0]).tolist() == [True, False]
    assert s.contains(1.0 + 1e-7, tol=1e-6) and not s.contains(1.0 + 1e-5, tol=1e-6)
    assert s.contains(np.array([1.0 + 1e-7, 1.1]), tol=1e-6).tolist() == [True, False]
    # tolerance across the seam
    t = IntervalSet([(2.0, PI - 1e-9)])
    assert t.contains(-PI + 1e-9, tol=3e-9) and not t.contains(-PI + 1e-9)
    assert IntervalSet.empty().contains(GRID).sum() == 0
    assert IntervalSet.full().contains(GRID).all()


def test_distance_and_nearest_by_hand() -> None:
    s = IntervalSet([(0.0, 1.0), (2.5, -2.5)])
    assert s.distance(0.5) == 0.0
    assert s.distance(1.5) == pytest.approx(0.5)
    assert s.distance(-0.25) == pytest.approx(0.25)
    assert s.distance(-2.0) == pytest.approx(0.5)
    assert s.nearest(1.2) == 1.0 and s.nearest(-0.1) == 0.0
    assert s.nearest(0.5) == 0.5
    assert s.nearest(-2.4) == -2.5
    assert s.nearest(2.4) == 2.5
    assert s.nearest(PI) == -PI  # inside: returned wrapped
    np.testing.assert_allclose(s.nearest(np.array([1.2, 2.4, 7.0])), [1.0, 2.5, 0.7168146928204138])
    assert IntervalSet.empty().distance(0.3) == math.inf
    assert (
        IntervalSet.full().distance(0.3) == 0.0 and IntervalSet.full().nearest(4.0) == 4.0 - TWO_PI
    )
    with pytest.raises(InputError, match="empty"):
        IntervalSet.empty().nearest(0.0)
    # across the seam: the point pi - 0.1 is 0.2 from -pi + 0.1 but 0.3 from pi - 0.4
    t = IntervalSet([(-PI + 0.1, 0.0), (1.0, PI - 0.4)])
    assert t.distance(PI - 0.1) == pytest.approx(0.2)
    assert t.nearest(PI - 0.1) == pytest.approx(-PI + 0.1)


@SETTINGS
@given(SETS)
def test_distance_and_nearest_match_reference(s: IntervalSet) -> None:
    x = GRID[::7]
    if s.is_empty:
        assert np.all(s.distance(x) == math.inf)
        return
    ref = np.full(x.shape, np.inf)
    for lo, hi in s.intervals:
        inside = (x >= lo) & (x <= hi)
        ref = np.minimum(ref, np.where(inside, 0.0, np.minimum(circ(x, lo), circ(x, hi))))
    d = s.distance(x)
    np.testing.assert_allclose(d, ref, atol=1e-12)
    n = s.nearest(x)
    assert np.all(s.contains(n, tol=1e-12))
    np.testing.assert_allclose(circ(n - x, 0.0), d, atol=1e-12)
    assert np.array_equal(d == 0.0, s.contains(x))


def test_arcs_and_widest() -> None:
    s = IntervalSet([(0.0, 1.0), (2.5, -2.0), (-1.0, -0.5)])
    assert s.arcs() == [(-1.0, -0.5), (0.0, 1.0), (2.5, -2.0)]
    assert s.widest() == (2.5, -2.0)
    assert IntervalSet([(0.0, 1.0), (2.0, 2.5)]).widest() == (0.0, 1.0)
    assert IntervalSet([(PI, PI)]).arcs() == [(PI, PI)]
    assert IntervalSet([(2.0, PI)]).arcs() == [(2.0, -PI)]
    assert IntervalSet.full().widest() == (-PI, PI)
    with pytest.raises(InputError, match="empty"):
        IntervalSet.empty().widest()


@SETTINGS
@given(SETS)
def test_arcs_round_trip(s: IntervalSet) -> None:
    arcs = s.arcs()
    assert IntervalSet(arcs) == s
    lengths = [hi - lo if lo <= hi else hi - lo + TWO_PI for lo, hi in arcs]
    assert math.fsum(lengths) == pytest.approx(s.measure(), abs=1e-12)
    assert sum(1 for lo, hi in arcs if lo > hi) <= 1
    if arcs:
        lo, hi = s.widest()
        w = hi - lo if lo <= hi else hi - lo + TWO_PI
        assert w == pytest.approx(max(lengths), abs=1e-15)
    assert s.prune(1e-6).measure() == pytest.approx(s.measure(), abs=len(s) * 1e-6)


# ---------------------------------------------------------------------------------------------
# grow, shrink, sample


def test_grow_shrink_by_hand() -> None:
    s = IntervalSet([(0.0, 1.0)])
    assert s.grow(0.5).intervals == [(-0.5, 1.5)]
    assert s.shrink(0.25).intervals == [(0.25, 0.75)]
    assert s.shrink(0.5).intervals == [(0.5, 0.5)]  # exactly 2 delta wide: a point survives
    assert s.shrink(0.6).is_empty
    assert s.shrink(-0.5) == s.grow(0.5)
    assert s.grow(0.0) == s and s.shrink(0.0) == s
    assert s.grow(3.0).is_full
    # across the seam
    c = IntervalSet([(2.5, -2.5)])
    assert c.shrink(0.1).isclose(IntervalSet([(2.6, -2.6)]), atol=1e-15)
    assert c.grow(0.1).isclose(IntervalSet([(2.4, -2.4)]), atol=1e-15)
    assert IntervalSet([(2.0, 3.0)]).grow(0.5).isclose(IntervalSet([(1.5, 3.5 - TWO_PI)]), 1e-15)
    assert IntervalSet([(2.0, 3.0)]).grow(0.5).arcs()[0][1] == pytest.approx(3.5 - TWO_PI)
    # growing merges neighbours, across the seam too
    two = IntervalSet([(-3.0, -2.0), (2.0, 3.0)])
    assert len(two.grow(0.2).arcs()) == 1
    assert IntervalSet.full().shrink(1.0).is_full and IntervalSet.empty().grow(1.0).is_empty
    assert arc(1.0, 1.0).grow(0.1).isclose(IntervalSet([(0.9, 1.1)]), atol=1e-15)
    with pytest.raises(InputError, match="delta"):
        s.grow(math.nan)


@SETTINGS
@given(SETS, st.floats(1e-4, 2.0))
def test_grow_shrink_match_grid(s: IntervalSet, delta: float) -> None:
    g = s.grow(delta)
    check_canonical(g)
    d = s.distance(GRID)
    ok = np.abs(d - delta) > 1e-9
    assert np.array_equal(g.contains(GRID)[ok], (d <= delta)[ok])
    e = s.shrink(delta)
    check_canonical(e)
    # x survives erosion iff the whole closed ball [x - delta, x + delta] lies in s
    dc = (~s).distance(GRID) if not s.is_full else np.full(GRID.shape, np.inf)
    ok = np.abs(dc - delta) > 1e-9
    assert np.array_equal(e.contains(GRID)[ok], (dc >= delta)[ok])


def test_sample() -> None:
    s = IntervalSet([(0.0, 1.0)])
    np.testing.assert_allclose(s.sample(4), [0.125, 0.375, 0.625, 0.875])
    c = IntervalSet([(3.0, -3.0)])
    x = c.sample(2)
    assert x.tolist() == pytest.approx([-PI + (PI - 3.0) / 2, 3.0 + (PI - 3.0) / 2])
    assert np.sort(arc(0.5, 0.5).sample(3)).tolist() == [0.5, 0.5, 0.5]
    assert IntervalSet([(PI, PI)]).sample(2).tolist() == [-PI, -PI]
    assert IntervalSet.full().sample(4).tolist() == pytest.approx(
        [-3 * PI / 4, -PI / 4, PI / 4, 3 * PI / 4]
    )
    for bad in (0, -1, 2.5, True):
        with pytest.raises(InputError, match="n must"):
            s.sample(bad)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="empty"):
        IntervalSet.empty().sample(3)


@SETTINGS
@given(SETS, st.integers(1, 50))
def test_sample_is_evenly_spaced_inside(s: IntervalSet, n: int) -> None:
    if s.is_empty:
        return
    x = s.sample(n)
    assert x.shape == (n,)
    assert np.all(np.diff(x) >= 0.0)
    assert np.all(s.contains(x))
    m = s.measure()
    if m > 1e-6 and n > 1:
        # the set's length between consecutive samples (circularly) is m / n
        for k in range(n):
            between = s & arc(float(x[k]), float(x[(k + 1) % n]))
            assert between.measure() == pytest.approx(m / n, abs=1e-9)


# ---------------------------------------------------------------------------------------------
# sinusoid inequalities


def f_grid(a: float, b: float, c: float) -> np.ndarray:
    return a * FINE_SIN + b * FINE_COS + c


def check_solution(s: IntervalSet, f: np.ndarray, scale: float) -> None:
    """Compare a solution set with the sign of a sampled function on the fine grid."""
    check_canonical(s)
    ends = [v for lo, hi in s.intervals for v in (lo, hi) if abs(v) != PI]
    ok = ~near_any(FINE, ends, 2 * STEP) & (np.abs(f) > 1e-9 * scale)
    assert np.array_equal(s.contains(FINE)[ok], (f >= 0.0)[ok])
    slack = (2 * len(s) + 2) * STEP
    surely_in = np.count_nonzero(f > 1e-9 * scale) * STEP
    maybe_in = np.count_nonzero(f >= -1e-9 * scale) * STEP
    assert surely_in - slack <= s.measure() <= maybe_in + slack


def sin_value(a: float, b: float, c: float, psi: float) -> float:
    return a * math.sin(psi) + b * math.cos(psi) + c


def test_sinusoid_geq_by_hand() -> None:
    assert sinusoid_geq(1.0, 0.0, 0.0).intervals == [(-PI, -PI), (0.0, PI)]  # sin >= 0
    assert sinusoid_geq(-1.0, 0.0, 0.0).intervals == [(-PI, 0.0), (PI, PI)]
    s = sinusoid_geq(0.0, 1.0, -0.5)  # cos >= 1/2
    assert s.isclose(IntervalSet([(-PI / 3, PI / 3)]), atol=1e-15)
    s = sinusoid_geq(0.0, -2.0, -1.0)  # cos <= -1/2
    assert s.isclose(IntervalSet([(2 * PI / 3, -2 * PI / 3)]), atol=1e-15)
    # constant functions
    assert sinusoid_geq(0.0, 0.0, 0.0).is_full
    assert sinusoid_geq(0.0, 0.0, 1.0).is_full
    assert sinusoid_geq(0.0, 0.0, -1e-300).is_empty
    assert sinusoid_geq(1e-20, 0.0, 1.0).is_full and sinusoid_geq(1e-20, 0.0, -1.0).is_empty
    assert sinusoid_geq(1e-13, 0.0, 0.0, atol=1e-12).is_full
    assert sinusoid_geq(1e-13, 0.0, 0.0).isclose(sinusoid_geq(1.0, 0.0, 0.0), atol=0.0)
    # tangency: exactly, and within the relative tolerance
    r, phi = math.hypot(0.6, 0.8), math.atan2(0.6, 0.8)
    assert sinusoid_geq(0.6, 0.8, r).is_full
    assert sinusoid_geq(0.6, 0.8, r * (1 - 1e-13)).is_full
    assert sinusoid_geq(0.6, 0.8, -r).intervals == [(phi, phi)]
    assert sinusoid_geq(0.6, 0.8, -r * (1 - 1e-13)).intervals == [(phi, phi)]
    assert sinusoid_geq(0.6, 0.8, -r * (1 + 1e-13)).intervals == [(phi, phi)]
    assert sinusoid_geq(0.6, 0.8, -r * (1 + 1e-9)).is_empty
    assert sinusoid_geq(0.6, 0.8, r * (1 + 1e-9)).is_full
    assert sinusoid_geq(0.0, -1.0, -1.0).intervals == [(-PI, -PI), (PI, PI)]  # -cos >= 1
    # just beyond the tolerance: a genuine tiny arc / gap
    s = sinusoid_geq(0.6, 0.8, -r * (1 - 1e-9))
    assert len(s.arcs()) == 1 and s.measure() == pytest.approx(2 * math.sqrt(2e-9), rel=1e-6)
    g = ~sinusoid_geq(0.6, 0.8, r * (1 - 1e-9))
    assert g.measure() == pytest.approx(2 * math.sqrt(2e-9), rel=1e-6)
    for bad in ((math.nan, 0.0, 0.0), (0.0, math.inf, 0.0), (0.0, 0.0, -math.inf)):
        with pytest.raises(InputError):
            sinusoid_geq(*bad)


def test_sinusoid_geq_half_width_is_precise_near_tangency() -> None:
    # c = -R cos(w0): the half-width must come back as w0 (to the conditioning of c itself)
    cases = [(w0, 1e-12) for w0 in (1e-5, 1e-4, 1e-2, 0.5, 1.5, 3.0, PI - 1e-4, PI - 1e-5)]
    cases += [(1e-7, 0.0), (1e-6, 0.0), (PI - 1e-6, 0.0)]  # below the snapping tolerance
    for w0, tol in cases:
        a, b = 0.3, -1.7
        r = math.hypot(a, b)
        c = -r * math.cos(w0)
        s = sinusoid_geq(a, b, c, tol=tol)
        lo, hi = s.widest()
        width = hi - lo if lo <= hi else hi - lo + TWO_PI
        # sensitivity of w to a one-ulp change of c/R is eps / sin(w0)
        assert width / 2 == pytest.approx(w0, abs=4e-16 / math.sin(w0) + 1e-15)
        for v in (lo, hi):
            assert abs(sin_value(a, b, c, v)) <= 4e-16 * r
    # with the default tolerance, arcs this narrow snap to the touching point
    assert sinusoid_geq(0.3, -1.7, -math.hypot(0.3, -1.7) * math.cos(1e-6)).measure() == 0.0


def test_sinusoid_geq_is_scale_invariant() -> None:
    rng = np.random.default_rng(3)
    for _ in range(50):
        a, b = rng.normal(size=2)
        c = rng.uniform(-1.2, 1.2) * math.hypot(a, b)
        ref = sinusoid_geq(a, b, c)
        for scale in (2.0**-1000, 2.0**-20, 2.0**40, 2.0**1000):
            assert sinusoid_geq(a * scale, b * scale, c * scale).isclose(ref, atol=1e-15)
        assert sinusoid_geq(a * 1e-170, b * 1e-170, c * 1e-170).isclose(ref, atol=1e-14)
    # amplitude far below the constant: decided by the sign of c
    assert sinusoid_geq(5e-324, 0.0, 1e-300).is_full
    assert sinusoid_geq(5e-324, 0.0, -1e-300).is_empty
    assert sinusoid_geq(0.0, 5e-324, 0.0) == sinusoid_geq(0.0, 1.0, 0.0)


def sinusoid_coeffs() -> st.SearchStrategy[tuple[float, float, float]]:
    # subnormal coefficients are covered by the scale test; here they would only make the
    # sampled reference function itself round to zero
    mags = st.one_of(
        st.floats(-10.0, 10.0, allow_subnormal=False), st.sampled_from([0.0, 1.0, -1.0, 1e-7])
    )

    @st.composite
    def build(draw: st.DrawFn) -> tuple[float, float, float]:
        a, b = draw(mags), draw(mags)
        r = math.hypot(a, b)
        kind = draw(st.sampled_from(["uniform", "tangent", "near", "zero", "big"]))
        if kind == "uniform":
            c = draw(st.floats(-1.5, 1.5, allow_subnormal=False)) * max(r, 1e-3)
        elif kind == "tangent":
            c = draw(st.sampled_from([-1.0, 1.0])) * r
        elif kind == "near":
            rel = draw(st.sampled_from([1e-14, 1e-12, 1e-10, 1e-8, 1e-6, 1e-3]))
            c = draw(st.sampled_from([-1.0, 1.0])) * r * (1 + draw(st.sampled_from([-1, 1])) * rel)
        elif kind == "zero":
            c = 0.0
        else:
            c = draw(st.floats(-1e3, 1e3, allow_subnormal=False))
        return a, b, c

    return build()


@settings(deadline=None, max_examples=60)
@given(sinusoid_coeffs())
def test_sinusoid_geq_matches_dense_sampling(abc: tuple[float, float, float]) -> None:
    a, b, c = abc
    s = sinusoid_geq(a, b, c)
    scale = math.hypot(a, b) + abs(c)
    f = f_grid(a, b, c)
    check_solution(s, f, scale)
    assert len(s.arcs()) <= 1
    for lo, hi in s.intervals:
        for v in (lo, hi):
            if abs(v) != PI:
                assert abs(sin_value(a, b, c, v)) <= 1e-9 * scale
    # the batch form agrees
    (bs,) = sinusoid_geq_batch([a], [b], [c])
    assert len(bs) == len(s) and bs.isclose(s, atol=1e-14)


@settings(deadline=None, max_examples=60)
@given(
    sinusoid_coeffs(),
    st.floats(-2.0, 2.0, allow_subnormal=False),
    st.floats(0.0, 3.0, allow_subnormal=False),
)
@example(abc=(0.0, 2.2250738585072014e-308, 1.0), lo=0.0, width=1.0)
def test_sinusoid_between_matches_dense_sampling(
    abc: tuple[float, float, float], lo: float, width: float
) -> None:
    a, b, c = abc
    hi = lo + width
    s = sinusoid_between(a, b, c, lo, hi)
    f = f_grid(a, b, c)
    scale = math.hypot(a, b) + abs(c) + abs(lo) + abs(hi)
    g = np.minimum(f - lo, hi - f)  # >= 0 exactly on the solution set
    check_solution(s, g, scale)
    assert len(s.arcs()) <= 2
    for p in s.intervals:
        for v in p:
            if abs(v) != PI:
                val = sin_value(a, b, c, v)
                assert min(abs(val - lo), abs(val - hi)) <= 1e-9 * scale
    assert s == sinusoid_geq(a, b, c - lo) & sinusoid_geq(-a, -b, hi - c)


def test_sinusoid_between_by_hand_and_paper_form() -> None:
    # eq. 30: C <= A sin(beta) + B cos(beta) <= D
    s = sinusoid_between(1.0, 0.0, 0.0, -0.5, 0.5)  # |sin| <= 1/2
    expected = IntervalSet([(-PI / 6, PI / 6), (5 * PI / 6, -5 * PI / 6)])
    assert s.isclose(expected, atol=1e-15)
    assert sinusoid_between(0.0, 1.0, 0.0, -1.0, 1.0).is_full
    assert sinusoid_between(0.0, 1.0, 0.0, 2.0, 3.0).is_empty
    assert sinusoid_between(0.0, 1.0, 0.0, 1.0, 1.0).intervals == [(0.0, 0.0)]
    level = sinusoid_between(0.0, 1.0, 0.0, 0.0, 0.0)  # cos == 0: two points
    assert level.isclose(IntervalSet([(-PI / 2, -PI / 2), (PI / 2, PI / 2)]), atol=1e-15)
    assert sinusoid_between(0.0, 1.0, 0.0, -math.inf, 0.5) == sinusoid_geq(0.0, -1.0, 0.5)
    assert sinusoid_between(0.0, 1.0, 0.0, 0.5, math.inf) == sinusoid_geq(0.0, 1.0, -0.5)
    assert sinusoid_between(0.0, 1.0, 0.0, -math.inf, math.inf).is_full
    assert sinusoid_between(0.0, 1.0, 0.0, math.inf, math.inf).is_empty
    assert sinusoid_between(0.0, 1.0, 0.0, -math.inf, -math.inf).is_empty
    with pytest.raises(InputError, match="lo <= hi"):
        sinusoid_between(1.0, 0.0, 0.0, 0.5, -0.5)
    with pytest.raises(InputError, match="lo <= hi"):
        sinusoid_between(1.0, 0.0, 0.0, math.nan, 0.5)


def test_sinusoid_geq_batch() -> None:
    rng = np.random.default_rng(7)
    a, b = rng.normal(size=300), rng.normal(size=300)
    r = np.hypot(a, b)
    c = np.concatenate([rng.uniform(-1.5, 1.5, 200) * r[:200], r[200:250], -r[250:]])
    c[0] = 0.0
    a[1] = b[1] = 0.0
    out = sinusoid_geq_batch(a, b, c)
    assert len(out) == 300
    for k in range(300):
        ref = sinusoid_geq(a[k], b[k], c[k])
        assert len(out[k]) == len(ref) and out[k].isclose(ref, atol=1e-14), k
    # broadcasting and shapes
    out2 = sinusoid_geq_batch(np.ones((2, 3)), 0.0, [-0.5, 0.0, 0.5])
    assert len(out2) == 6 and out2[1] == sinusoid_geq(1.0, 0.0, 0.0)
    with pytest.raises(InputError, match="broadcast"):
        sinusoid_geq_batch([1.0, 2.0], [1.0, 2.0, 3.0], 0.0)
    with pytest.raises(InputError, match="finite"):
        sinusoid_geq_batch([1.0], [math.nan], [0.0])


def test_central_point_stays_in_the_middle_half_nearest_the_start() -> None:
    F = IntervalSet([(0.0, 1.0), (2.0, 2.4)])
    assert F.central_point(0.5) == pytest.approx(0.5)  # inside the middle half: itself
    assert F.central_point(0.1) == pytest.approx(0.25)
    assert F.central_point(1.3) == pytest.approx(0.75)  # 0.55 from [0.25, 0.75], 0.8 from 2.1
    assert F.central_point(1.6) == pytest.approx(2.1)  # 0.5 from [2.1, 2.3], 0.85 from 0.75
    assert F.central_point(2.1) == pytest.approx(2.1)
    assert F.arc_midpoint() == pytest.approx(0.5)  # widest arc's middle
    wrap = IntervalSet([(3.0, -3.0)])  # an arc across ±pi, width 2 pi - 6
    w = 2 * math.pi - 6.0
    assert abs(math.remainder(wrap.arc_midpoint() - (3.0 + w / 2), 2 * math.pi)) < 1e-12
    assert abs(math.remainder(wrap.central_point(2.0) - (3.0 + 0.25 * w), 2 * math.pi)) < 1e-12
    assert abs(math.remainder(wrap.central_point(-2.0) - (3.0 + 0.75 * w), 2 * math.pi)) < 1e-12
    assert -math.pi <= wrap.central_point(-2.0) <= math.pi
    # inner = 0: the arc's exact middle; inner = 1: anywhere in the arc
    assert F.central_point(0.1, inner=0.0) == pytest.approx(0.5)
    assert F.central_point(0.1, inner=1.0) == pytest.approx(0.1)
    with pytest.raises(InputError, match="inner"):
        F.central_point(0.1, inner=1.5)
