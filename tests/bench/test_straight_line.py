"""Tests of the straight-line baseline (constant Ψ along the path) in scripts/bench."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest
from bench.straight_line import straight_line_psi

from planner.errors import NoPlanError
from planner.planning.search.types import SearchSettings


class _Corridor:
    """Ψ within w of c(s) on the circle: the feasibility oracle of these tests."""

    def __init__(self, c: Callable[[np.ndarray], np.ndarray], w: float):
        self.c, self.w = c, w

    def is_valid_batch(self, s: np.ndarray, psi: np.ndarray) -> np.ndarray:
        d = (np.asarray(psi) - self.c(np.asarray(s)) + math.pi) % (2 * math.pi) - math.pi
        return np.abs(d) <= self.w

    def is_valid(self, s: float, psi: float) -> bool:
        return bool(self.is_valid_batch(np.array([s]), np.array([psi]))[0])

    def start_set(self) -> list[tuple[float, float]]:
        return []

    def goal_set(self) -> list[tuple[float, float]]:
        return []


def corridor(c: Callable[[np.ndarray], np.ndarray], w: float) -> _Corridor:
    return _Corridor(c, w)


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
