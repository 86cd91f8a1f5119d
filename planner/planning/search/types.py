"""Types of the (s, Ψ) search: the oracle protocol, its settings and the result curve Ψ(s)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, overload, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner.core.angles import wrap_angle
from planner.core.types import FloatArray
from planner.errors import InputError
from planner.planning.maps.arcs import subdivide

__all__ = [
    "OBJECTIVE_TYPES",
    "SUPPORTED_ALGORITHMS",
    "FeasibilityOracle",
    "PsiPath",
    "SearchSettings",
    "available_algorithms",
    "check_angle",
    "check_positive",
]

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

#: What Ψ(s) can be planned by (`planner.planning.objectives.objective.Objective.type`): the worst
#: margin
#: maximised, the shortest Ψ(s), or the first feasible Ψ(s) found by continuation.
OBJECTIVE_TYPES: tuple[str, ...] = ("margin", "length", "feasible")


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
    """Options of the (s, Ψ) planning of one path: the OMPL search
    (`planner.planning.search.psi_search.search_psi`), the exact motion checks, the smoothing,
    the continuation and the strategies (`planner.planning.strategies`).

    Attributes:
        time_limit: wall-clock budget of the OMPL search [s] (restarts included; simplification
            and the final checks come on top); for `strategies.follow.follow_path`, the budget
            of all the path's searches together.
        algorithm: OMPL geometric planner name, one of :data:`SUPPORTED_ALGORITHMS` (checked
            here without importing OMPL; :func:`search_psi` checks that the installed bindings
            have it).
        seed: seed of OMPL's RNG (restarts use derived seeds); same seed, same result as long as
            the search finishes before the time limit.
        max_dpsi_ds: bound on |dΨ/ds| [rad per unit s].
        s_resolution: largest step in s between checked states along a motion (the motion
            checks, the smoothing grid and the continuation's steps; the feasibility maps
            choose their own slices and never read it).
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
        check_positive("time_limit", self.time_limit)
        check_positive("max_dpsi_ds", self.max_dpsi_ds)
        check_positive("s_resolution", self.s_resolution, upper=0.5)
        check_positive("psi_resolution", self.psi_resolution, upper=1.0)
        if isinstance(self.seed, bool) or not isinstance(self.seed, int | np.integer):
            raise InputError(f"seed: expected an int, got {self.seed!r}")
        if not isinstance(self.simplify, bool | np.bool_):
            raise InputError(f"simplify: expected a bool, got {self.simplify!r}")
        if self.algorithm not in SUPPORTED_ALGORITHMS:
            raise InputError(
                f"algorithm: unknown OMPL planner {self.algorithm!r}, expected one of "
                + ", ".join(SUPPORTED_ALGORITHMS)
            )


def check_angle(name: str, value: object) -> float:
    """A finite angle [rad] as float.

    Raises:
        InputError: not a real number or not finite (message names ``name``).
    """
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise InputError(f"{name}: expected a finite angle [rad], got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise InputError(f"{name}: expected a finite angle [rad], got {v!r}")
    return v


def check_positive(name: str, value: object, upper: float = math.inf) -> None:
    """Raise InputError (naming ``name``) unless 0 < value <= upper and finite."""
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
        planner_name: what produced it: the OMPL planner's name (e.g. ``RRTConnect``),
            ``bottleneck`` (the bottleneck grid path, checked exactly), ``corridor`` (the
            sweep's corridor polyline), ``grid candidate`` (the map-free candidate) or
            ``continuation`` (the feasible objective's stepping).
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
        return wrap_angle(self.psi)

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
        check_positive("ds", ds)
        n = np.maximum(1, np.ceil(np.diff(self.s) / float(ds) - 1e-9)).astype(np.int64)
        s, psi = subdivide(self.s, self.psi, n)
        return PsiPath(s, psi, self.planner_name, self.planning_time_s, self.states_checked)
