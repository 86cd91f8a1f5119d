"""OMPL backend of the (s, Ψ) search: problem set-up, validators, goal region, planners.

OMPL is imported on first use (:func:`import_ompl`), never at module import.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from planner.core.angles import wrap_angle
from planner.core.types import FloatArray
from planner.planning.maps.arcs import distance_to_set
from planner.planning.search.motion_check import MotionChecker
from planner.planning.search.roadmap import GOAL_MARGIN, RoadmapGraph
from planner.planning.search.types import SearchSettings

__all__ = ["OmplProblem", "import_ompl", "ompl_classes", "sample_goal_states"]

_GOAL_SAMPLES = 256  # goal states an OMPL goal region hands out
# Weight of s against Ψ [rad] in OMPL's distance. Tuned on narrow, steep corridors: the tree
# planners extend far better when s dominates (their nearest neighbour is then mostly one just
# behind in s); KPIECE1 samples "near" states with the distance split by these weights and
# needs Ψ to dominate to produce steep enough extensions.
_S_WEIGHT = 6.0
_KPIECE_S_WEIGHT = 0.1
_RRTSTAR_REFINE = 300  # RRT* iterations after its first solution
_BITSTAR_GOALS = 32  # BIT* tries edges to every goal state early: keep them few


def import_ompl() -> tuple[Any, Any, Any]:
    """(ompl.base, ompl.geometric, ompl.util), imported on first call."""
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    return ob, og, ou


class _Clock:
    """State of the planner termination condition (Python side, called once per iteration).

    Time ends a slice; for repeatability the other stops count calls (a deterministic clock):
    ``budget`` calls per PRM growth chunk, ``refine`` calls after RRT*'s first solution.
    """

    def __init__(self, checker: MotionChecker):
        self.checker = checker
        self.slice_end = 0.0
        self.budget: int | None = None
        self.calls = 0
        self.refine: int | None = None
        self.after = -1
        self.planner: Any = None

    def arm(self, seconds: float, budget: int | None = None) -> None:
        self.slice_end = time.perf_counter() + max(0.0, seconds)
        self.budget = budget
        self.calls = 0
        self.after = -1

    def __call__(self) -> bool:
        if self.checker.error is not None or time.perf_counter() >= self.slice_end:
            return True
        self.calls += 1
        if self.budget is not None and self.calls > self.budget:
            return True
        if self.refine is not None:
            if self.after < 0:
                if math.isfinite(self.planner.bestCost().value()):
                    self.after = 0
            else:
                self.after += 1
                return self.after >= self.refine
        return False


class OmplProblem:
    """One OMPL problem (space, validators, goal, planner) and its explicit teardown."""

    def __init__(
        self,
        checker: MotionChecker,
        settings: SearchSettings,
        starts: Sequence[float],
        goal_pieces: Sequence[tuple[float, float]],
        goal_samples: FloatArray,
    ):
        ob, og, _ = import_ompl()
        self.checker = checker
        self.algorithm = settings.algorithm
        self.roadmap_only = settings.algorithm == "PRM"
        space = ob.CompoundStateSpace()
        sub_s = ob.RealVectorStateSpace(1)
        bounds = ob.RealVectorBounds(1)
        bounds.setLow(0.0)
        bounds.setHigh(1.0)
        sub_s.setBounds(bounds)
        w_s = _KPIECE_S_WEIGHT if settings.algorithm == "KPIECE1" else _S_WEIGHT
        space.addSubspace(sub_s, w_s)
        space.addSubspace(ob.SO2StateSpace(), 1.0)
        classes = ompl_classes()
        self.projection = None
        if settings.algorithm == "KPIECE1":
            self.projection = classes["projection"](space)
            space.registerDefaultProjection(self.projection)
        si = ob.SpaceInformation(space)
        si.setStateValidityChecker(_make_state_checker(checker))
        # PRM links milestones one way only (new -> old) and keeps undirected edges: give it
        # the s-ordered check and search its roadmap ourselves with edges oriented by s.
        self.validator = classes["motion_validator"](si, checker, self.roadmap_only)
        si.setMotionValidator(self.validator)
        si.setup()
        pdef = ob.ProblemDefinition(si)
        for psi in starts:
            st = si.allocState()
            st[0][0] = 0.0
            st[1].value = float(psi)
            pdef.addStartState(st)
        if settings.algorithm == "BITstar":
            goal_samples = goal_samples[:_BITSTAR_GOALS]
        self.goal = classes["goal"](si, checker, goal_pieces, goal_samples)
        self.goal.setThreshold(1e-9)
        pdef.setGoal(self.goal)
        if settings.algorithm == "BITstar":
            # PathLength's informed sampler rejects compound spaces; a unit state-cost integral is
            # the same length objective with a plain rejection sampler.
            pdef.setOptimizationObjective(ob.StateCostIntegralObjective(si, False))
        planner = getattr(og, settings.algorithm)(si)
        self.clock = _Clock(checker)
        if settings.algorithm == "RRTstar":
            # RRT* reuses a neighbour's validity for the reverse edge unless checks are delayed;
            # with delayed checks only the parent (skipped in rewiring) is cached as valid.
            planner.setDelayCC(True)
            self.clock.refine = _RRTSTAR_REFINE
            self.clock.planner = planner
        if settings.algorithm == "BITstar":
            planner.setStopOnSolnImprovement(True)

        planner.setProblemDefinition(pdef)
        planner.setup()
        self.ptc = ob.PlannerTerminationCondition(self.clock)
        self.space, self.si, self.pdef, self.planner = space, si, pdef, planner
        self.sub_s, self.bounds = sub_s, bounds

    def solve(self, seconds: float, chunk: int) -> bool:
        """Run the planner for at most seconds; True if it reports an exact solution.

        PRM only grows its roadmap by about ``chunk`` iterations (PRM.solve() grows it in a C++
        thread that calls back into Python without the GIL and dead-locks).
        """
        if self.roadmap_only:
            self.clock.arm(seconds, budget=chunk)
            self.planner.growRoadmapPtc(self.ptc)
            return False
        self.clock.arm(seconds)
        self.planner.solve(self.ptc)
        return bool(self.pdef.hasExactSolution())

    def solution_states(self) -> tuple[FloatArray, FloatArray]:
        """(s, Ψ wrapped) of the states of the planner's solution path."""
        path = self.pdef.getSolutionPath()
        return _path_arrays(path)

    def simplified(self, s: FloatArray, psi_wrapped: FloatArray) -> tuple[FloatArray, FloatArray]:
        """OMPL's PathSimplifier (shortcutting through the custom motion validator)."""
        _, og, _ = import_ompl()
        path = og.PathGeometric(self.si)
        st = self.si.allocState()
        for s_k, p_k in zip(s, psi_wrapped, strict=True):
            st[0][0] = float(s_k)
            st[1].value = float(p_k)
            path.append(st)
        # shortcuts must keep s increasing: no s-ordering of the ends (PRM) from here on
        self.validator.symmetric = False
        simp = og.PathSimplifier(self.si, self.goal)
        simp.simplifyMax(path)
        out = _path_arrays(path)
        del simp, path
        return out

    @property
    def has_graph(self) -> bool:
        """Whether :meth:`graph` may be called for this planner."""
        # BITstar.getPlannerData() leaves a reference to the SpaceInformation behind (it and
        # the Python validators it holds then outlive the search): never ask BIT* for it.
        return self.algorithm != "BITstar"

    def graph(self) -> RoadmapGraph:
        """The planner's current tree or roadmap as a graph oriented by s."""
        ob, _, _ = import_ompl()
        pd = ob.PlannerData(self.si)
        self.planner.getPlannerData(pd)
        g = RoadmapGraph.from_planner_data(pd)
        pd.clear()
        del pd
        return g

    def close(self) -> None:
        """Release the planner's memory and every Python object OMPL holds."""
        try:
            self.planner.clear()
            self.pdef.clearSolutionPaths()
            self.pdef.clearStartStates()
            self.pdef.clearGoal()
        finally:
            self.clock.planner = None
            for name in (
                "ptc",
                "planner",
                "pdef",
                "goal",
                "validator",
                "si",
                "projection",
                "space",
                "sub_s",
                "bounds",
            ):
                if hasattr(self, name):
                    delattr(self, name)


def _path_arrays(path: Any) -> tuple[FloatArray, FloatArray]:
    states = path.getStates()
    s = np.array([st[0][0] for st in states], dtype=np.float64)
    psi = np.array([st[1].value for st in states], dtype=np.float64)
    return s, psi


def _make_state_checker(checker: MotionChecker) -> Callable[[Any], bool]:
    def is_valid(state: Any) -> bool:
        if checker.error is not None:
            return False
        try:
            return checker.valid(state[0][0], state[1].value)
        except BaseException as exc:  # re-raised by search_psi after the planner returns
            checker.error = exc
            return False

    return is_valid


def sample_goal_states(checker: MotionChecker, pieces: Sequence[tuple[float, float]]) -> FloatArray:
    """Feasible goal Ψ spread over the pieces (golden-ratio sequence over their total measure).

    Each sample is nudged inside its piece so that piece ends the oracle rounds the other way
    are not handed out; samples the oracle rejects are dropped.
    """
    lengths = np.array([hi - lo for lo, hi in pieces])
    total = float(lengths.sum())
    if total > 0.0:
        pos = ((0.5 + np.arange(_GOAL_SAMPLES) * 0.6180339887498949) % 1.0) * total
        cum = np.cumsum(lengths)
        k = np.minimum(np.searchsorted(cum, pos, side="right"), len(pieces) - 1)
        lo = np.array([p[0] for p in pieces])[k]
        hi = np.array([p[1] for p in pieces])[k]
        margin = np.minimum(GOAL_MARGIN, 0.25 * (hi - lo))
        samples = np.clip(lo + (pos - (cum[k] - lengths[k])), lo + margin, hi - margin)
    else:
        samples = np.array([0.5 * (lo + hi) for lo, hi in pieces])
    samples = wrap_angle(np.asarray(samples, dtype=np.float64))
    return samples[checker.valid_batch(np.ones(samples.size), samples)]


_CLASSES: dict[str, Any] = {}


def ompl_classes() -> dict[str, Any]:
    """Python subclasses of OMPL's MotionValidator, GoalSampleableRegion, ProjectionEvaluator.

    Built once, on first use, so that importing this module does not import OMPL.
    """
    if _CLASSES:
        return _CLASSES
    ob, _, _ = import_ompl()

    class MotionValidator(ob.MotionValidator):  # type: ignore[misc, name-defined]
        """Directed (s increasing) motion check; ``symmetric`` orders the ends by s first."""

        def __init__(self, si: Any, checker: MotionChecker, symmetric: bool):
            super().__init__(si)
            self.checker = checker
            self.symmetric = symmetric

        def checkMotion(self, a: Any, b: Any, *_: Any) -> bool:
            checker = self.checker
            if checker.error is not None:
                return False
            try:
                s0, p0, s1, p1 = a[0][0], a[1].value, b[0][0], b[1].value
                if self.symmetric and s1 < s0:
                    s0, p0, s1, p1 = s1, p1, s0, p0
                return checker.motion_ok(s0, p0, s1, p1)
            except BaseException as exc:  # re-raised by search_psi after the planner returns
                checker.error = exc
                return False

    class Goal(ob.GoalSampleableRegion):  # type: ignore[misc, name-defined]
        """s = 1 and Ψ in the goal set; samples cycle through a fixed spread of goal states."""

        def __init__(
            self,
            si: Any,
            checker: MotionChecker,
            pieces: Sequence[tuple[float, float]],
            samples: FloatArray,
        ):
            super().__init__(si)
            self.checker = checker
            self.pieces = list(pieces)
            self.samples = samples
            self.k = 0

        def distanceGoal(self, state: Any) -> float:
            try:
                return abs(1.0 - state[0][0]) + distance_to_set(state[1].value, self.pieces)
            except BaseException as exc:
                self.checker.error = exc
                return math.inf

        def sampleGoal(self, state: Any) -> None:
            psi = float(self.samples[self.k % self.samples.size])
            self.k += 1
            state[0][0] = 1.0
            state[1].value = psi

        def maxSampleCount(self) -> int:
            return int(self.samples.size)

        def couldSample(self) -> bool:
            return True

    class Projection(ob.ProjectionEvaluator):  # type: ignore[misc, name-defined]
        """KPIECE1's grid: (s, Ψ)."""

        def getDimension(self) -> int:
            return 2

        def project(self, state: Any, out: Any) -> None:
            out[0] = state[0][0]
            out[1] = state[1].value

    _CLASSES.update(motion_validator=MotionValidator, goal=Goal, projection=Projection)
    return _CLASSES
