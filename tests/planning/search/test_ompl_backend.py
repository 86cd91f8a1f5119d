"""Tests of planning.search.ompl_backend: the directed motion validator and the planners' trees."""

from __future__ import annotations

import numpy as np
from psi_maps import (
    PI,
    corridor,
    quick,
    sine_map,
)

from planner.planning.search.motion_check import MotionChecker
from planner.planning.search.ompl_backend import OmplProblem, ompl_classes, sample_goal_states
from planner.planning.search.types import SearchSettings


def test_motion_validator_direction() -> None:
    from ompl import base as ob

    checker = MotionChecker(corridor(lambda s: 0.0 * s, PI), SearchSettings())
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

    validator = ompl_classes()["motion_validator"]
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


def test_rrtconnect_trees_grow_in_opposite_s_directions() -> None:
    from ompl import base as ob
    from ompl import util as ou

    oracle = sine_map()
    settings = quick(seed=7)
    checker = MotionChecker(oracle, settings)
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(7)
    problem = OmplProblem(
        checker, settings, [0.0], oracle.goal, sample_goal_states(checker, oracle.goal)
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
