"""Tests of planning.search.roadmap: the front of the start tree reached by a failed search."""

from __future__ import annotations

import numpy as np
from psi_maps import (
    MapOracle,
    quick,
    sine_map,
)

from planner.planning.search.motion_check import MotionChecker
from planner.planning.search.ompl_backend import OmplProblem, sample_goal_states
from planner.planning.search.roadmap import reached_front


def test_tree_front_stops_at_the_empty_slice() -> None:
    from ompl import util as ou

    base = sine_map()

    def valid(s: np.ndarray, psi: np.ndarray) -> np.ndarray:
        return base.valid(s, psi) & ~((s >= 0.6) & (s <= 0.61))

    oracle = MapOracle(valid, base.start, base.goal)
    settings = quick(seed=3)
    checker = MotionChecker(oracle, settings)
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(3)
    problem = OmplProblem(
        checker, settings, [0.0], oracle.goal, sample_goal_states(checker, oracle.goal)
    )
    try:
        assert not problem.solve(2.0, 0)  # time, not a call count: generous on a loaded machine
        g = problem.graph()
        fs, _ = reached_front(g, g.starts)
    finally:
        problem.close()
        ou.setLogLevel(level)
    # the start tree gets close to the slice but never past it (the goal tree is beyond it)
    assert 0.55 < fs.max() < 0.6
    assert g.s.max() > 0.61
