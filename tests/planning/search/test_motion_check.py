"""Tests of planning.search.motion_check: the batched (coarse-to-fine) segment check."""

from __future__ import annotations

import math

import numpy as np
import pytest
from psi_maps import (
    MapOracle,
    wrap,
)

from planner.planning.search.motion_check import MotionChecker
from planner.planning.search.types import SearchSettings


@pytest.mark.slow
def test_segment_check_matches_brute_force() -> None:
    """The (coarse-to-fine) batched segment check equals checking every state one by one."""

    settings = SearchSettings()
    # thin obstacles, narrower than the coarse stride, so only the fine pass can see them
    oracle = MapOracle(
        lambda s, psi: (np.abs(np.sin(157.0 * s + 3.0 * psi)) > 0.02) & (np.abs(psi) < 3.0),
        [(-1.0, 1.0)],
        [(-1.0, 1.0)],
    )
    checker = MotionChecker(oracle, settings)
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
