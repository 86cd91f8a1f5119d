"""OMPL search for an arm-angle curve Ψ(s) through a feasible (s, Ψ) map, s in [0, 1]."""

from __future__ import annotations

import gc
import logging
import math
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, overload, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner.errors import InputError, NoPlanError

__all__ = [
    "SUPPORTED_ALGORITHMS",
    "FeasibilityOracle",
    "PsiPath",
    "SearchSettings",
    "available_algorithms",
    "search_psi",
    "straight_line_psi",
]

logger = logging.getLogger(__name__)

PI = math.pi
TWO_PI = 2.0 * math.pi

#: OMPL geometric planners this module knows how to drive (those missing from the installed
#: bindings are left out by :func:`available_algorithms`).
SUPPORTED_ALGORITHMS: tuple[str, ...] = (
    "RRTConnect",
    "RRT",
    "RRTstar",
    "PRM",
    "KPIECE1",
    "BITstar",
)

_BOUND_RTOL = 1e-9  # relative slack on the |dΨ/ds| bound (floating-point noise only)
_GOAL_SAMPLES = 256  # goal states an OMPL goal region hands out
_GOAL_MARGIN = 1e-7  # [rad] goal states are placed this far inside the goal pieces
# Weight of s against Ψ [rad] in OMPL's distance. Tuned on narrow, steep corridors: the tree
# planners extend far better when s dominates (their nearest neighbour is then mostly one just
# behind in s); KPIECE1 samples "near" states with the distance split by these weights and
# needs Ψ to dominate to produce steep enough extensions.
_S_WEIGHT = 6.0
_KPIECE_S_WEIGHT = 0.1
_MAX_STARTS = 16  # start states added to the problem when start_psi is None
_GRAPH_LINKS = 24  # start/goal connection attempts when querying a roadmap ourselves
_SMOOTH_ITERS = 40  # projected Laplacian sweeps
_RRTSTAR_REFINE = 300  # RRT* iterations after its first solution
_PRM_CHUNK = 50  # PRM growth iterations before the first roadmap query (doubles each time)
_BITSTAR_GOALS = 32  # BIT* tries edges to every goal state early: keep them few
_COARSE_MIN = 48  # motions with more states than this are checked coarse-to-fine
_COARSE_STRIDE = 8
_SWEEP_STATES = 20_000  # oracle budget of the failure-point sweep


FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


@runtime_checkable
class FeasibilityOracle(Protocol):
    """What the search needs to know about the feasible set F(s) on the circle.

    The search always passes Ψ wrapped to [-pi, pi) and s in [0, 1].
    """

    def is_valid(self, s: float, psi: float) -> bool:
        """Exact test: is the state (s, Ψ) feasible? s in [0, 1], Ψ [rad] in [-pi, pi)."""
        ...

    def is_valid_batch(self, s: NDArray[np.float64], psi: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Vectorised :meth:`is_valid` over (N,) arrays; returns a bool (N,) array."""
        ...

    def start_set(self) -> list[tuple[float, float]]:
        """Feasible Ψ pieces ``[lo, hi]`` (in [-pi, pi], sorted, disjoint) at s = 0."""
        ...

    def goal_set(self) -> list[tuple[float, float]]:
        """Feasible Ψ pieces ``[lo, hi]`` (in [-pi, pi], sorted, disjoint) at s = 1."""
        ...


def available_algorithms() -> tuple[str, ...]:
    """Names from :data:`SUPPORTED_ALGORITHMS` present in the installed OMPL bindings."""
    try:
        from ompl import geometric as og
    except ImportError:  # pragma: no cover - ompl is a hard dependency
        return ()
    return tuple(n for n in SUPPORTED_ALGORITHMS if hasattr(og, n))


@dataclass(frozen=True)
class SearchSettings:
    """Options of :func:`search_psi`.

    Attributes:
        time_limit: wall-clock budget of the OMPL search [s] (restarts included; simplification
            and the final checks come on top).
        algorithm: OMPL geometric planner name, one of :func:`available_algorithms`.
        seed: seed of OMPL's RNG (restarts use derived seeds); same seed, same result as long as
            the search finishes before the time limit.
        max_dpsi_ds: bound on |dΨ/ds| [rad per unit s].
        s_resolution: largest step in s between checked states along a motion.
        psi_resolution: largest step in Ψ [rad] between checked states along a motion.
        simplify: shortcut and smooth the planner's path (each change re-verified).
    """

    time_limit: float = 5.0
    algorithm: str = "RRTConnect"
    seed: int = 0
    max_dpsi_ds: float = 20.0
    s_resolution: float = 0.005
    psi_resolution: float = 0.01
    simplify: bool = True

    def __post_init__(self) -> None:
        _check_positive("time_limit", self.time_limit)
        _check_positive("max_dpsi_ds", self.max_dpsi_ds)
        _check_positive("s_resolution", self.s_resolution, upper=0.5)
        _check_positive("psi_resolution", self.psi_resolution, upper=1.0)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int | np.integer):
            raise InputError(f"seed: expected an int, got {self.seed!r}")
        if not isinstance(self.simplify, bool | np.bool_):
            raise InputError(f"simplify: expected a bool, got {self.simplify!r}")
        valid = available_algorithms()
        if self.algorithm not in valid:
            raise InputError(
                f"algorithm: unknown OMPL planner {self.algorithm!r}, expected one of "
                + ", ".join(valid)
            )


def _angle(name: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise InputError(f"{name}: expected a finite angle [rad], got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise InputError(f"{name}: expected a finite angle [rad], got {v!r}")
    return v


def _check_positive(name: str, value: object, upper: float = math.inf) -> None:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise InputError(f"{name}: expected a number, got {value!r}")
    v = float(value)
    if not (math.isfinite(v) and 0.0 < v <= upper):
        bound = f" and <= {upper:g}" if math.isfinite(upper) else ""
        raise InputError(f"{name}: expected a finite value > 0{bound}, got {v!r}")


@dataclass(frozen=True, eq=False)
class PsiPath:
    """An arm-angle curve Ψ(s), linear between samples.

    Attributes:
        s: (M,) path parameter, strictly increasing from exactly 0 to exactly 1.
        psi: (M,) arm angle [rad], unwrapped (continuous; may leave [-pi, pi]).
        planner_name: what produced it (OMPL planner name, or ``straight_line``).
        planning_time_s: wall time spent producing it [s].
        states_checked: number of (s, Ψ) states the oracle evaluated.

    Equality compares s, psi and planner_name (not the timing or the counts).
    """

    s: FloatArray
    psi: FloatArray
    planner_name: str = ""
    planning_time_s: float = 0.0
    states_checked: int = 0

    def __post_init__(self) -> None:
        s = np.array(self.s, dtype=np.float64).reshape(-1)
        psi = np.array(self.psi, dtype=np.float64).reshape(-1)
        if s.shape != psi.shape or s.size < 2:
            raise InputError(
                f"PsiPath: s and psi must be 1-D of equal length >= 2, got {s.shape} and "
                f"{psi.shape}"
            )
        if not (np.all(np.isfinite(s)) and np.all(np.isfinite(psi))):
            raise InputError("PsiPath: s and psi must be finite")
        if not np.all(np.diff(s) > 0.0):
            raise InputError("PsiPath: s must be strictly increasing")
        if abs(s[0]) > 1e-9 or abs(s[-1] - 1.0) > 1e-9:
            raise InputError(f"PsiPath: s must run from 0 to 1, got {s[0]!r} .. {s[-1]!r}")
        s[0], s[-1] = 0.0, 1.0
        s.flags.writeable = False
        psi.flags.writeable = False
        object.__setattr__(self, "s", s)
        object.__setattr__(self, "psi", psi)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, PsiPath):
            return NotImplemented
        return bool(
            np.array_equal(self.s, other.s)
            and np.array_equal(self.psi, other.psi)
            and self.planner_name == other.planner_name
        )

    @property
    def psi_wrapped(self) -> FloatArray:
        """(M,) Ψ wrapped to [-pi, pi) [rad]."""
        return _wrap(self.psi)

    @property
    def max_dpsi_ds(self) -> float:
        """Largest |dΨ/ds| over the segments [rad per unit s]."""
        return float(np.max(np.abs(np.diff(self.psi)) / np.diff(self.s)))

    @overload
    def psi_at(self, s_query: float) -> float: ...
    @overload
    def psi_at(self, s_query: ArrayLike) -> FloatArray: ...
    def psi_at(self, s_query: ArrayLike) -> float | FloatArray:
        """Unwrapped Ψ [rad] at s_query in [0, 1] by linear interpolation.

        Raises:
            InputError: s_query outside [0, 1] or not finite.
        """
        q = np.asarray(s_query, dtype=np.float64)
        if not np.all(np.isfinite(q)) or np.any(q < -1e-12) or np.any(q > 1.0 + 1e-12):
            raise InputError(f"s_query: expected values in [0, 1], got {s_query!r}")
        out = np.interp(q, self.s, self.psi)
        return float(out) if out.ndim == 0 else out

    def densify(self, ds: float) -> PsiPath:
        """The same curve resampled so that consecutive s differ by at most ds.

        Every original sample is kept; each segment is split evenly.
        """
        _check_positive("ds", ds)
        n = np.maximum(1, np.ceil(np.diff(self.s) / float(ds) - 1e-9)).astype(np.int64)
        s, psi = _subdivide(self.s, self.psi, n)
        return PsiPath(s, psi, self.planner_name, self.planning_time_s, self.states_checked)


# --------------------------------------------------------------------------------------------
# numerical helpers


def _wrap(x: FloatArray) -> FloatArray:
    """Wrap to [-pi, pi); values already inside are returned unchanged (bit for bit)."""
    a = np.asarray(x, dtype=np.float64)
    return np.where((a >= -PI) & (a < PI), a, (a + PI) % TWO_PI - PI)


def _wrap1(x: float) -> float:
    return x if -PI <= x < PI else (x + PI) % TWO_PI - PI


def _subdivide(
    s: FloatArray, psi: FloatArray, n: NDArray[np.int64]
) -> tuple[FloatArray, FloatArray]:
    """Split segment k of the polyline (s, psi) into n[k] equal parts; keeps all vertices."""
    total = int(n.sum())
    seg = np.repeat(np.arange(n.size), n)
    t = (np.arange(total) - np.repeat(np.cumsum(n) - n, n)) / np.repeat(n, n)
    ds = np.diff(s)
    dp = np.diff(psi)
    s_out = np.append(s[seg] + t * ds[seg], s[-1])
    p_out = np.append(psi[seg] + t * dp[seg], psi[-1])
    return s_out, p_out


def _pieces(raw: Sequence[Sequence[float]], name: str) -> list[tuple[float, float]]:
    out: list[tuple[float, float]] = []
    for piece in raw:
        if len(piece) != 2:
            raise InputError(f"oracle.{name}: expected [lo, hi] pieces, got {piece!r}")
        lo, hi = float(piece[0]), float(piece[1])
        if not (math.isfinite(lo) and math.isfinite(hi)) or hi < lo:
            raise InputError(f"oracle.{name}: bad piece [{lo!r}, {hi!r}], expected lo <= hi")
        if lo < -PI - 1e-9 or hi > PI + 1e-9:
            raise InputError(f"oracle.{name}: piece [{lo!r}, {hi!r}] leaves [-pi, pi]")
        out.append((max(lo, -PI), min(hi, PI)))
    return out


def _project_to_set(
    psi: FloatArray, pieces: Sequence[tuple[float, float]], margin: float = 0.0
) -> FloatArray:
    """Nearest point (on the circle) of the union of pieces, each shrunk by up to margin.

    A piece is shrunk by min(margin, a quarter of its length), so that projected points land
    strictly inside rather than on an end the oracle may round the other way.
    """
    psi = _wrap(psi)
    best = np.full(psi.shape, np.inf)
    out = psi.copy()
    for lo0, hi0 in pieces:
        m = min(margin, 0.25 * (hi0 - lo0))
        lo, hi = lo0 + m, hi0 - m
        inside = (psi >= lo) & (psi <= hi)
        for end in (lo, hi):
            d = np.abs(_wrap(psi - end))
            better = (d < best) & ~inside
            out = np.where(better, end, out)
            best = np.where(better, d, best)
        best = np.where(inside, 0.0, best)
        out = np.where(inside, psi, out)
    return out


def _distance_to_set(psi: float, pieces: Sequence[tuple[float, float]]) -> float:
    best = math.inf
    for lo, hi in pieces:
        if lo <= psi <= hi:
            return 0.0
        best = min(best, abs(_wrap1(psi - lo)), abs(_wrap1(psi - hi)))
    return best


class _Checker:
    """Oracle wrapper shared by the OMPL callbacks and the post-processing; counts states."""

    def __init__(self, oracle: FeasibilityOracle, settings: SearchSettings):
        self.oracle = oracle
        self.max_dpsi = float(settings.max_dpsi_ds)
        self.s_res = float(settings.s_resolution)
        self.psi_res = float(settings.psi_resolution)
        self.count = 0
        self.error: BaseException | None = None
        self.best_motion: tuple[float, float] = (0.0, 0.0)  # furthest end of a valid motion

    # -- point tests
    def valid(self, s: float, psi: float) -> bool:
        self.count += 1
        return bool(self.oracle.is_valid(float(s), _wrap1(float(psi))))

    def valid_batch(self, s: FloatArray, psi: FloatArray) -> BoolArray:
        n = s.size
        if n == 0:
            return np.zeros(0, dtype=bool)
        self.count += n
        out = np.asarray(self.oracle.is_valid_batch(s, _wrap(psi)), dtype=bool).reshape(-1)
        if out.shape != (n,):
            raise InputError(f"oracle.is_valid_batch: returned shape {out.shape}, expected ({n},)")
        return out

    # -- segment tests
    def within_bound(self, ds: FloatArray, dpsi: FloatArray) -> BoolArray:
        return np.asarray(
            (ds > 0.0) & (np.abs(dpsi) <= self.max_dpsi * ds * (1.0 + _BOUND_RTOL) + 1e-12),
            dtype=bool,
        )

    def pairs_ok(self, s0: FloatArray, p0: FloatArray, s1: FloatArray, p1: FloatArray) -> BoolArray:
        """Validity of the straight segments (s0, p0) -> (s1, p1), Ψ unwrapped, in one batch.

        A segment is valid if s increases, |dΨ/ds| is within the bound and every state at
        most s_resolution / psi_resolution apart along it (both ends included) is feasible.
        """
        ds = s1 - s0
        dp = p1 - p0
        ok = self.within_bound(ds, dp)
        if not np.any(ok):
            return ok
        idx = np.flatnonzero(ok)
        n = np.maximum.reduce(
            [
                np.ceil(ds[idx] / self.s_res - 1e-9),
                np.ceil(np.abs(dp[idx]) / self.psi_res - 1e-9),
                np.ones(idx.size),
            ]
        ).astype(np.int64)
        cnt = n + 1  # samples per segment, ends included
        first = np.cumsum(cnt) - cnt
        seg = np.repeat(np.arange(idx.size), cnt)
        local = np.arange(int(cnt.sum())) - first[seg]
        t = local / n[seg]
        i0 = idx[seg]
        s_all = s0[i0] + t * ds[i0]
        p_all = p0[i0] + t * dp[i0]
        if s_all.size <= _COARSE_MIN:
            vals = self.valid_batch(s_all, p_all)
        else:
            # Coarse pass first (every _COARSE_STRIDE-th state and the ends): long motions that
            # fail, most of them, then cost a fraction of a full check with a costly oracle.
            coarse = (local % _COARSE_STRIDE == 0) | (local == n[seg])
            vals = np.ones(s_all.size, dtype=bool)
            vals[coarse] = self.valid_batch(s_all[coarse], p_all[coarse])
            alive = np.logical_and.reduceat(vals, first)
            fine = ~coarse & alive[seg]
            vals[fine] = self.valid_batch(s_all[fine], p_all[fine])
        ok[idx] = np.logical_and.reduceat(vals, first)
        return ok

    def segments_ok(self, s: FloatArray, psi: FloatArray) -> BoolArray:
        """(M-1,) validity of the polyline's segments (psi unwrapped: the segment follows it)."""
        return self.pairs_ok(s[:-1], psi[:-1], s[1:], psi[1:])

    def path_ok(self, s: FloatArray, psi: FloatArray) -> bool:
        return bool(s.size >= 2 and np.all(self.segments_ok(s, psi)))

    def motion_ok(self, s0: float, p0: float, s1: float, p1: float) -> bool:
        """Directed motion on the circle (shortest arc), as the OMPL motion validator sees it."""
        if not s1 > s0:
            return False
        p1u = p0 + _wrap1(p1 - p0)
        ok = bool(self.segments_ok(np.array([s0, s1]), np.array([p0, p1u]))[0])
        if ok and s1 > self.best_motion[0]:
            self.best_motion = (s1, p1)
        return ok


# --------------------------------------------------------------------------------------------
# OMPL problem construction


def _import_ompl() -> tuple[Any, Any, Any]:
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    return ob, og, ou


class _Clock:
    """State of the planner termination condition (Python side, called once per iteration).

    Time ends a slice; for repeatability the other stops count calls (a deterministic clock):
    ``budget`` calls per PRM growth chunk, ``refine`` calls after RRT*'s first solution.
    """

    def __init__(self, checker: _Checker):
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


class _OmplProblem:
    """One OMPL problem (space, validators, goal, planner) and its explicit teardown."""

    def __init__(
        self,
        checker: _Checker,
        settings: SearchSettings,
        starts: Sequence[float],
        goal_pieces: Sequence[tuple[float, float]],
        goal_samples: FloatArray,
    ):
        ob, og, _ = _import_ompl()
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
        classes = _ompl_classes()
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
        path = self.pdef.getSolutionPath()
        return _path_arrays(path)

    def simplified(self, s: FloatArray, psi_wrapped: FloatArray) -> tuple[FloatArray, FloatArray]:
        """OMPL's PathSimplifier (shortcutting through the custom motion validator)."""
        _, og, _ = _import_ompl()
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
        # BITstar.getPlannerData() leaves a reference to the SpaceInformation behind (it and
        # the Python validators it holds then outlive the search): never ask BIT* for it.
        return self.algorithm != "BITstar"

    def graph(self) -> _Graph:
        ob, _, _ = _import_ompl()
        pd = ob.PlannerData(self.si)
        self.planner.getPlannerData(pd)
        g = _Graph.from_planner_data(pd)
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


def _make_state_checker(checker: _Checker) -> Callable[[Any], bool]:
    def is_valid(state: Any) -> bool:
        if checker.error is not None:
            return False
        try:
            return checker.valid(state[0][0], state[1].value)
        except BaseException as exc:  # re-raised by search_psi after the planner returns
            checker.error = exc
            return False

    return is_valid


def _goal_samples(checker: _Checker, pieces: Sequence[tuple[float, float]]) -> FloatArray:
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
        margin = np.minimum(_GOAL_MARGIN, 0.25 * (hi - lo))
        samples = np.clip(lo + (pos - (cum[k] - lengths[k])), lo + margin, hi - margin)
    else:
        samples = np.array([0.5 * (lo + hi) for lo, hi in pieces])
    samples = _wrap(np.asarray(samples, dtype=np.float64))
    return samples[checker.valid_batch(np.ones(samples.size), samples)]


_CLASSES: dict[str, Any] = {}


def _ompl_classes() -> dict[str, Any]:
    """Python subclasses of OMPL's MotionValidator, GoalSampleableRegion, ProjectionEvaluator.

    Built once, on first use, so that importing this module does not import OMPL.
    """
    if _CLASSES:
        return _CLASSES
    ob, _, _ = _import_ompl()

    class MotionValidator(ob.MotionValidator):  # type: ignore[misc, name-defined]
        """Directed (s increasing) motion check; ``symmetric`` orders the ends by s first."""

        def __init__(self, si: Any, checker: _Checker, symmetric: bool):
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
            checker: _Checker,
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
                return abs(1.0 - state[0][0]) + _distance_to_set(state[1].value, self.pieces)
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


# --------------------------------------------------------------------------------------------
# roadmap / tree graphs (for PRM queries, repairs and the failure point)


@dataclass
class _Graph:
    """Vertices (s, Ψ wrapped) and edges oriented towards increasing s."""

    s: FloatArray
    psi: FloatArray
    edges: NDArray[np.int64]  # (E, 2), s[edges[:, 0]] < s[edges[:, 1]]
    starts: NDArray[np.int64]

    @classmethod
    def from_planner_data(cls, pd: Any) -> _Graph:
        n = int(pd.numVertices())
        s = np.empty(n)
        psi = np.empty(n)
        pairs: list[tuple[int, int]] = []
        for i in range(n):
            st = pd.getVertex(i).getState()
            s[i] = st[0][0]
            psi[i] = st[1].value
            pairs.extend((i, j) for j in pd.getEdges(i))
        starts = np.array(
            [pd.getStartIndex(k) for k in range(int(pd.numStartVertices()))], dtype=np.int64
        )
        e = np.array(pairs, dtype=np.int64).reshape(-1, 2)
        if e.size:
            e = e[(e[:, 0] < n) & (e[:, 1] < n)]
            swap = s[e[:, 0]] > s[e[:, 1]]
            e[swap] = e[swap][:, ::-1]
            e = e[s[e[:, 0]] < s[e[:, 1]]]
            e = np.unique(e, axis=0)
        return cls(s, psi, e, starts[starts < n])

    def add_vertices(self, s: FloatArray, psi: FloatArray) -> NDArray[np.int64]:
        idx = np.arange(self.s.size, self.s.size + s.size, dtype=np.int64)
        self.s = np.concatenate([self.s, s])
        self.psi = np.concatenate([self.psi, _wrap(psi)])
        return idx

    def add_edges(self, e: NDArray[np.int64]) -> None:
        if e.size:
            self.edges = np.concatenate([self.edges, e.reshape(-1, 2)])

    def shortest(self, sources: NDArray[np.int64]) -> tuple[FloatArray, NDArray[np.int32]]:
        """Dijkstra over the directed edges: (dist, predecessor) from any source."""
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import dijkstra

        n = self.s.size
        e = self.edges
        if sources.size == 0:
            return np.full(n, np.inf), np.full(n, -9999, dtype=np.int32)
        w = np.hypot(
            self.s[e[:, 1]] - self.s[e[:, 0]], _wrap(self.psi[e[:, 1]] - self.psi[e[:, 0]])
        )
        mat = coo_matrix((np.maximum(w, 1e-12), (e[:, 0], e[:, 1])), shape=(n, n)).tocsr()
        dist, pred, _ = dijkstra(
            mat, directed=True, indices=sources, return_predecessors=True, min_only=True
        )
        return np.asarray(dist), np.asarray(pred)

    def connect_starts(self, checker: _Checker, starts: Sequence[float]) -> NDArray[np.int64]:
        """Add start states (s = 0) linked to nearby vertices by checked motions."""
        idx = self.add_vertices(np.zeros(len(starts)), np.asarray(starts, dtype=np.float64))
        new: list[tuple[int, int]] = []
        for i in idx:
            cand = np.flatnonzero(
                checker.within_bound(self.s - self.s[i], _wrap(self.psi - self.psi[i]))
            )
            d = np.hypot(self.s[cand], _wrap(self.psi[cand] - self.psi[i]))
            for j in cand[np.argsort(d, kind="stable")][:_GRAPH_LINKS]:
                if checker.motion_ok(0.0, self.psi[i], self.s[j], self.psi[j]):
                    new.append((int(i), int(j)))
        self.add_edges(np.array(new, dtype=np.int64))
        return idx

    def connect_goal(
        self, checker: _Checker, pieces: Sequence[tuple[float, float]]
    ) -> NDArray[np.int64]:
        """Goal vertices: existing ones at s = 1 in the set, plus checked links to new ones."""
        at_goal = np.array(
            [
                i
                for i in np.flatnonzero(self.s >= 1.0 - 1e-12)
                if _distance_to_set(float(self.psi[i]), pieces) == 0.0
            ],
            dtype=np.int64,
        )
        target = _project_to_set(self.psi, pieces, margin=_GOAL_MARGIN)
        gap = 1.0 - self.s
        dpsi = _wrap(target - self.psi)
        cand = np.flatnonzero(checker.within_bound(gap, dpsi))
        order = cand[np.lexsort((np.abs(dpsi[cand]), gap[cand]))][:_GRAPH_LINKS]
        ok = [int(j) for j in order if checker.motion_ok(self.s[j], self.psi[j], 1.0, target[j])]
        if ok:
            gidx = self.add_vertices(np.ones(len(ok)), target[ok])
            self.add_edges(np.stack([np.array(ok, dtype=np.int64), gidx], axis=1))
            return np.concatenate([at_goal, gidx])
        return at_goal

    def path_to(self, pred: NDArray[np.int32], end: int) -> tuple[FloatArray, FloatArray]:
        chain = [end]
        while pred[chain[-1]] >= 0:
            chain.append(int(pred[chain[-1]]))
        chain.reverse()
        return self.s[chain].copy(), self.psi[chain].copy()


def _query(
    graph: _Graph,
    checker: _Checker,
    sources: NDArray[np.int64],
    goal_pieces: Sequence[tuple[float, float]],
) -> tuple[FloatArray, FloatArray] | None:
    goals = graph.connect_goal(checker, goal_pieces)
    if goals.size == 0 or sources.size == 0:
        return None
    dist, pred = graph.shortest(sources)
    reach = goals[np.isfinite(dist[goals])]
    if reach.size == 0:
        return None
    return graph.path_to(pred, int(reach[np.argmin(dist[reach])]))


def _reached_front(
    graph: _Graph, sources: NDArray[np.int64], k: int = 8
) -> tuple[FloatArray, FloatArray]:
    """The k vertices of largest s reachable from the sources."""
    dist, _ = graph.shortest(sources)
    reach = np.flatnonzero(np.isfinite(dist))
    reach = reach[np.argsort(-graph.s[reach], kind="stable")][:k]
    return graph.s[reach], graph.psi[reach]


def _sweep(checker: _Checker, seed_s: FloatArray, seed_psi: FloatArray) -> float:
    """Largest s a grid sweep of the dΨ/ds cone reaches from the seed states.

    Propagates a reachable-Ψ mask (cells of psi_resolution or coarser, dilated by at most the
    dΨ/ds bound per step) forward in steps of s_resolution until it dies out, reaches s = 1 or
    has used _SWEEP_STATES oracle states past the last seed; only cells in the mask are
    checked. Used only to locate a failure: it extends the planner's furthest vertices to where
    the feasible set actually pinches off.
    """
    if seed_s.size == 0:
        return 0.0
    h = checker.s_res
    # cells of psi_resolution, or of half the Ψ reach of one step if that is coarser
    n_psi = max(8, math.ceil(TWO_PI / max(checker.psi_res, 0.5 * checker.max_dpsi * h)))
    cell = TWO_PI / n_psi
    grid_psi = np.asarray(-PI + (np.arange(n_psi) + 0.5) * cell, dtype=np.float64)
    reach = math.floor(checker.max_dpsi * h / cell + 1e-9)  # never faster than the bound
    k_seed = np.floor(seed_s / h + 1e-9).astype(np.int64)
    c_seed = np.floor((_wrap(seed_psi) + PI) / cell).astype(np.int64) % n_psi
    k_first, k_last = int(k_seed.min()), int(k_seed.max())
    mask = np.zeros(n_psi, dtype=bool)
    best = float(seed_s.max())
    used = 0
    for k in range(k_first, math.ceil(1.0 / h - 1e-9) + 1):
        if k > k_first and reach > 0:
            grown = mask.copy()
            for r in range(1, min(reach, n_psi) + 1):
                grown |= np.roll(mask, r) | np.roll(mask, -r)
            mask = grown
        mask[c_seed[k_seed == k]] = True
        s_k = min(1.0, k * h)
        idx = np.flatnonzero(mask)
        if idx.size:
            ok = checker.valid_batch(np.full(idx.size, s_k), grid_psi[idx])
            mask[idx[~ok]] = False
            used += idx.size
        if mask.any():
            best = max(best, s_k)
        elif k >= k_last:
            break
        if used > _SWEEP_STATES and k >= k_last:
            break
    return min(1.0, best)


# --------------------------------------------------------------------------------------------
# smoothing


def _unwrap_path(s: FloatArray, psi_wrapped: FloatArray) -> FloatArray:
    d = _wrap(np.diff(psi_wrapped))
    return np.concatenate([[psi_wrapped[0]], psi_wrapped[0] + np.cumsum(d)])


def _shortcut(checker: _Checker, s: FloatArray, psi: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Greedy string pulling: from each kept vertex jump to the furthest directly reachable one.

    The candidate jumps from a vertex are checked in one batch.
    """
    keep = [0]
    i = 0
    m = s.size
    while i < m - 1:
        j = np.arange(i + 1, m)
        ok = checker.pairs_ok(np.full(j.size, s[i]), np.full(j.size, psi[i]), s[j], psi[j])
        ok[0] = True  # the path's own segment (already verified)
        i = int(j[np.flatnonzero(ok)[-1]])
        keep.append(i)
    return s[keep], psi[keep]


def _laplacian(checker: _Checker, s: FloatArray, psi: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Projected Laplacian smoothing of Ψ on a dense s grid (ends fixed).

    The grid is the uniform s_resolution grid merged with the polyline's vertices, so the
    starting curve is the (valid) input itself. Each sweep moves every interior sample toward
    the chord of its neighbours; moves that make an adjacent segment invalid or break the
    dΨ/ds bound are undone, so every accepted iterate stays valid.
    """
    n = max(2, math.ceil(1.0 / checker.s_res - 1e-9))
    uni = np.linspace(0.0, 1.0, n + 1)
    near = np.min(np.abs(uni[:, None] - s[None, :]), axis=1) < 0.25 * checker.s_res
    grid = np.union1d(uni[~near], s)
    cur = np.interp(grid, s, psi)
    if not checker.path_ok(grid, cur):
        return s, psi
    w = (grid[1:-1] - grid[:-2]) / (grid[2:] - grid[:-2])
    for _ in range(_SMOOTH_ITERS):
        target = cur[:-2] + w * (cur[2:] - cur[:-2])
        cand = cur.copy()
        cand[1:-1] = 0.5 * cur[1:-1] + 0.5 * target
        moved = np.zeros(cur.size, dtype=bool)
        moved[1:-1] = np.abs(cand[1:-1] - cur[1:-1]) > 1e-12
        if not moved.any():
            break
        while True:
            trial = np.where(moved, cand, cur)
            bad = ~checker.segments_ok(grid, trial)
            if not bad.any():
                break
            undo = np.zeros(cur.size, dtype=bool)
            undo[:-1] |= bad
            undo[1:] |= bad
            moved &= ~undo
        step = float(np.max(np.abs(trial - cur)))
        cur = trial
        if step < 1e-6:
            break
    return grid, cur


# --------------------------------------------------------------------------------------------
# public entry points


def _start_states(checker: _Checker, pieces: Sequence[tuple[float, float]]) -> list[float]:
    """Midpoints of the start pieces plus evenly spread extra points in wide pieces."""
    cand: list[float] = []
    for lo, hi in pieces:
        cand.append(0.5 * (lo + hi))
    for lo, hi in pieces:
        k = min(_MAX_STARTS, int((hi - lo) // 0.5))
        if k >= 2:
            cand.extend(np.linspace(lo, hi, k + 2)[1:-1].tolist())
    seen: list[float] = []
    for c in cand:
        if all(abs(_wrap1(c - q)) > 1e-6 for q in seen):
            seen.append(c)
    seen = seen[: max(_MAX_STARTS, len(pieces))]
    ok = checker.valid_batch(np.zeros(len(seen)), np.asarray(seen, dtype=np.float64))
    return [float(_wrap1(q)) for q, v in zip(seen, ok, strict=True) if v]


def _ompl_seed(seed: int, attempt: int) -> int:
    return 1 + (int(seed) * 1_000_003 + attempt * 7_919) % (2**31 - 2)


def search_psi(
    oracle: FeasibilityOracle,
    settings: SearchSettings | None = None,
    start_psi: float | None = None,
) -> PsiPath:
    """Find Ψ(s), s in [0, 1], inside the feasible map with |dΨ/ds| <= settings.max_dpsi_ds.

    OMPL searches the compound space R(s in [0, 1]) x SO2(Ψ) with a directed motion
    validator: a motion must strictly increase s, respect the dΨ/ds bound along the shortest
    arc, and pass the oracle at every state s_resolution / psi_resolution apart. The goal is
    s = 1 with Ψ in ``oracle.goal_set()``. Failed attempts restart with derived seeds until the
    time limit. The path is then simplified (OMPL's PathSimplifier, greedy shortcutting and
    projected Laplacian smoothing, each step re-verified) and re-checked densely; if the
    smoothed path fails the check, the verified planner path is returned instead.

    Planner notes: PRM's solve() runs a C++ thread that calls the Python validators without
    the GIL (a dead-lock), so its roadmap is grown in this thread in chunks of iterations and
    queried here (edges oriented by s, Dijkstra). RRT* stops a fixed number of iterations after
    its first solution and BIT* at its first solution, so that results repeat for a seed.

    Not thread-safe: OMPL's log level and RNG seed are process-global.

    Args:
        oracle: the feasible set (see :class:`FeasibilityOracle`).
        settings: search options (default :class:`SearchSettings()`).
        start_psi: Ψ at s = 0 [rad]; None lets the search start anywhere in ``start_set()``.

    Returns:
        The curve, Ψ unwrapped, from s = 0 to s = 1.

    Raises:
        InputError: bad start_psi or a malformed oracle answer.
        NoPlanError: start_psi infeasible (s = 0), empty start set (s = 0) or goal set (s = 1),
            or no path within the time limit (reason ``no path found``; s = the largest s
            reachable from the start: the planners' furthest vertex connected to a start state,
            extended by a grid sweep of the dΨ/ds cone to where the feasible set pinches off).
    """
    settings = SearchSettings() if settings is None else settings
    if not isinstance(settings, SearchSettings):
        raise InputError(f"settings: expected SearchSettings, got {type(settings).__name__}")
    t0 = time.perf_counter()
    checker = _Checker(oracle, settings)
    goal_pieces = _pieces(oracle.goal_set(), "goal_set")
    if start_psi is not None:
        psi0 = _wrap1(_angle("start_psi", start_psi))
        if not checker.valid(0.0, psi0):
            raise NoPlanError(
                f"start_psi: {float(start_psi):.6g} rad is not feasible at s = 0",
                s=0.0,
                reason="start_psi infeasible",
            )
        starts = [psi0]
    else:
        start_pieces = _pieces(oracle.start_set(), "start_set")
        starts = _start_states(checker, start_pieces)
        if not starts:
            raise NoPlanError(
                "start_set: no feasible arm angle at s = 0", s=0.0, reason="empty start set"
            )
    if not goal_pieces:
        raise NoPlanError(
            "goal_set: no feasible arm angle at s = 1", s=1.0, reason="empty goal set"
        )
    goal_samples = _goal_samples(checker, goal_pieces)
    if goal_samples.size == 0:
        raise NoPlanError(
            "goal_set: the oracle rejects every sampled goal state at s = 1",
            s=1.0,
            reason="goal set infeasible",
        )

    _, _, ou = _import_ompl()
    old_level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)
    try:
        found, s_reached = _run_attempts(checker, settings, starts, goal_pieces, goal_samples, t0)
    finally:
        ou.setLogLevel(old_level)
        gc.collect()
    if checker.error is not None:
        err = checker.error
        checker.error = None
        if err.__traceback__ is not None:
            # The callback frames hold OMPL objects; keep the lines, drop the locals.
            traceback.clear_frames(err.__traceback__)
        raise err
    if found is None:
        raise NoPlanError(
            f"search: no path found by {settings.algorithm} within {settings.time_limit:g} s; "
            f"furthest s reached {s_reached:.4f}",
            s=s_reached,
            reason="no path found",
        )
    s_out, psi_out = found
    if settings.simplify:
        s_out, psi_out = _smooth(checker, s_out, psi_out)
    return PsiPath(s_out, psi_out, settings.algorithm, time.perf_counter() - t0, checker.count)


def _smooth(checker: _Checker, s: FloatArray, psi: FloatArray) -> tuple[FloatArray, FloatArray]:
    s1, p1 = _shortcut(checker, s, psi)
    s2, p2 = _laplacian(checker, s1, p1)
    if checker.path_ok(s2, p2):
        return s2, p2
    logger.debug("smoothed path failed the final check; returning the planner path")
    return s, psi


def _run_attempts(
    checker: _Checker,
    settings: SearchSettings,
    starts: list[float],
    goal_pieces: list[tuple[float, float]],
    goal_samples: FloatArray,
    t0: float,
) -> tuple[tuple[FloatArray, FloatArray] | None, float]:
    """Planner attempts until a verified path or the deadline; returns (path, s reached).

    Each attempt gets half the remaining time (all of it when little is left) and a seed derived
    from settings.seed. PRM keeps one roadmap and is queried after chunks of growth that
    double in size.
    """
    _, _, ou = _import_ompl()
    deadline = t0 + float(settings.time_limit)
    front_s: list[FloatArray] = []
    front_psi: list[FloatArray] = []
    attempt = 0
    while attempt == 0 or time.perf_counter() < deadline:
        ou.RNG.setSeed(_ompl_seed(settings.seed, attempt))
        checker.best_motion = (0.0, starts[0])
        problem = _OmplProblem(checker, settings, starts, goal_pieces, goal_samples)
        try:
            chunk = _PRM_CHUNK
            while True:
                remaining = deadline - time.perf_counter()
                budget = remaining if remaining < 0.2 or problem.roadmap_only else 0.5 * remaining
                exact = problem.solve(budget, chunk)
                chunk *= 2
                if checker.error is not None:
                    return None, 0.0
                path = _extract(problem, checker, settings, starts, goal_pieces, exact)
                if path is not None:
                    logger.debug("%s: path in attempt %d", settings.algorithm, attempt)
                    return path, 1.0
                if not problem.roadmap_only or time.perf_counter() >= deadline:
                    break
            if problem.has_graph:
                g = problem.graph()
                src = g.starts if g.starts.size else g.connect_starts(checker, starts)
                fs, fp = _reached_front(g, src)
            else:
                fs = np.array([checker.best_motion[0]])
                fp = np.array([checker.best_motion[1]])
            front_s.append(fs)
            front_psi.append(fp)
        finally:
            problem.close()
            del problem
        attempt += 1
    seeds_s = np.concatenate(front_s) if front_s else np.zeros(0)
    seeds_p = np.concatenate(front_psi) if front_psi else np.zeros(0)
    if seeds_s.size == 0:
        seeds_s, seeds_p = np.zeros(len(starts)), np.asarray(starts, dtype=np.float64)
    return None, _sweep(checker, seeds_s, seeds_p)


def _extract(
    problem: _OmplProblem,
    checker: _Checker,
    settings: SearchSettings,
    starts: list[float],
    goal_pieces: list[tuple[float, float]],
    exact: bool,
) -> tuple[FloatArray, FloatArray] | None:
    """A verified (s, Ψ unwrapped) path from the planner's answer, or None."""
    raw: tuple[FloatArray, FloatArray] | None = None
    if exact:
        s, p = problem.solution_states()
        if s.size >= 2 and np.all(np.diff(s) > 0.0):
            raw = (s, p)
    if raw is None and (exact or problem.roadmap_only) and problem.has_graph:
        # A roadmap (PRM), or a planner path that is not monotone in s: search the planner's
        # graph with its edges oriented towards increasing s.
        g = problem.graph()
        src = g.starts if g.starts.size else g.connect_starts(checker, starts)
        raw = _query(g, checker, src, goal_pieces)
    if raw is None:
        return None
    s, p = raw
    if s[0] != 0.0 or s[-1] != 1.0 or _distance_to_set(_wrap1(p[-1]), goal_pieces) > 1e-9:
        return None
    psi = _unwrap_path(s, p)
    if not checker.path_ok(s, psi):
        return None
    if settings.simplify:
        try:
            s2, p2 = problem.simplified(s, p)
        except Exception:  # the simplifier is an optional improvement
            logger.debug("PathSimplifier failed", exc_info=True)
        else:
            if (
                s2.size >= 2
                and s2[0] == 0.0
                and s2[-1] == 1.0
                and np.all(np.diff(s2) > 0.0)
                and _distance_to_set(_wrap1(p2[-1]), goal_pieces) <= 1e-9
            ):
                psi2 = _unwrap_path(s2, p2)
                if checker.path_ok(s2, psi2):
                    return s2, psi2
    return s, psi


def straight_line_psi(
    oracle: FeasibilityOracle, psi0: float, settings: SearchSettings | None = None
) -> PsiPath:
    """Baseline: Ψ held at psi0 for all s, checked every settings.s_resolution.

    Args:
        oracle: the feasible set.
        psi0: the constant arm angle [rad].
        settings: only s_resolution is used.

    Returns:
        The constant curve (wrapped psi0) if every checked state is feasible.

    Raises:
        InputError: psi0 not finite.
        NoPlanError: s = the first s where the constant curve is infeasible (refined by
            bisection between the last feasible and the first infeasible sample).
    """
    settings = SearchSettings() if settings is None else settings
    p = _wrap1(_angle("psi0", psi0))
    t0 = time.perf_counter()
    checker = _Checker(oracle, settings)
    n = max(1, math.ceil(1.0 / settings.s_resolution - 1e-9))
    s = np.linspace(0.0, 1.0, n + 1)
    ok = checker.valid_batch(s, np.full(s.size, p))
    if ok.all():
        return PsiPath(
            s, np.full(s.size, p), "straight_line", time.perf_counter() - t0, checker.count
        )
    first = int(np.argmin(ok))
    s_fail = float(s[first])
    if first > 0:
        lo, hi = float(s[first - 1]), s_fail
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            if checker.valid(mid, p):
                lo = mid
            else:
                hi = mid
        s_fail = hi
    raise NoPlanError(
        f"psi0: constant arm angle {p:.6g} rad leaves the feasible set at s = {s_fail:.6f}",
        s=s_fail,
        reason="straight line infeasible",
    )
