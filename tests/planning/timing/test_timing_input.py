"""Tests for planning.timing.inputs: the continuity check and the default toppra gridpoints."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.errors import NoPlanError
from planner.planning.timing import inputs as timing_input
from planner.planning.timing.inputs import check_continuity


def line_path(m: int = 200) -> tuple[np.ndarray, np.ndarray]:
    s = np.linspace(0.0, 1.0, m)
    q0 = np.array([0.1, -0.2, 0.3, -1.0, 0.2, 0.5, -0.4])
    delta = np.array([2.0, 0.3, -0.2, 0.4, 0.1, -0.3, 0.2])  # joint 1 dominates
    return s, q0 + np.outer(s, delta)


def test_check_continuity_reports_first_jump():
    s, q = line_path(100)
    check_continuity(s, q, max_step=0.05)
    q = q.copy()
    q[40:, 4] += 1.5  # branch flip between samples 39 and 40
    q[70:, 2] -= 0.9
    with pytest.raises(NoPlanError) as err:
        check_continuity(s, q, max_step=0.05)
    assert err.value.reason == "joint jump"
    assert err.value.s == s[40]
    assert "joint 5" in str(err.value)


@settings(deadline=None, max_examples=25)
@given(i=st.integers(1, 99), j=st.integers(0, 6), jump=st.floats(0.06, 6.0))
def test_check_continuity_property(i, j, jump):
    s, q = line_path(100)
    q = q.copy()
    q[i:, j] += jump
    with pytest.raises(NoPlanError) as err:
        check_continuity(s, q, max_step=0.05)
    assert err.value.s == s[i]


def test_default_gridpoints_follow_waypoints():
    s = np.sort(np.r_[0.0, np.random.default_rng(1).uniform(0, 1, 298), 1.0])
    grid = timing_input.default_gridpoints(s)
    assert grid[0] == 0.0 and grid[-1] == 1.0 and np.all(np.diff(grid) > 0)
    assert np.all(np.isin(s, grid))  # every knot is a gridpoint
    assert timing_input.MIN_STAGES <= grid.size - 1 <= timing_input.MAX_STAGES
    big = timing_input.default_gridpoints(np.linspace(0, 1, 5000))
    assert big.size - 1 <= timing_input.MAX_STAGES and big[-1] == 1.0
