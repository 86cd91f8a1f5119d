"""One path to follow as one object: `PathProblem`, the typed outcomes and the stage timer."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from enum import Enum
from typing import TYPE_CHECKING, Any

import numpy as np

from planner.core.types import FloatArray
from planner.errors import NoPlanError
from planner.planning.maps.feasibility import FeasibilityMap, Progress, build_feasibility_map
from planner.planning.objectives.objective import Objective, state_margins, with_joint_margin
from planner.planning.paths.spec import CartesianPath
from planner.planning.search.types import SearchSettings
from planner.robot.ik import GC
from planner.robot.model import Robot

if TYPE_CHECKING:
    from planner.planning.strategies.result import PathFollow

__all__ = [
    "Outcome",
    "OutcomeKind",
    "PathProblem",
    "Refusal",
    "StageTimer",
    "Strategy",
]


@dataclass(frozen=True, eq=False)
class PathProblem:
    """Everything a strategy needs to follow one Cartesian path.

    Attributes:
        robot: the arm with its URDF limits (the joint path's IK and the final check).
        collision: the collision model (planner.sets.collision.CollisionModel) or None.
        path: the tool path T(s), s in [0, 1] (world frame).
        settings: search options; `settings.max_dpsi_ds` is the dΨ/ds bound [rad per unit s]
            and `settings.time_limit` the budget of all searches together [s].
        gcs: the configurations to try, in this order where the strategy has no better one.
        objective: what Ψ(s) optimises.
        start_psi: Ψ at s = 0 [rad], or None to let the strategy choose.
        joint_margin: keep every joint this far inside its limits [rad] (a hard constraint).
        progress: callback (stage label, fraction) for long stages, or None.
        map_robot: the arm whose limits are the URDF limits less joint_margin, carrying it
            (`Robot.joint_margin`): the one place where the margin is applied and held (maps,
            screens, objectives, programmes and checks use it).

    Raises:
        InputError: a joint_margin that is negative or closes a joint's range.
    """

    robot: Robot
    collision: Any
    path: CartesianPath
    settings: SearchSettings
    gcs: tuple[GC, ...] = field(default_factory=GC.all)
    objective: Objective = field(default_factory=Objective)
    start_psi: float | None = None
    joint_margin: float = 0.0
    progress: Progress | None = None
    map_robot: Robot = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "gcs", tuple(self.gcs))
        object.__setattr__(self, "map_robot", with_joint_margin(self.robot, self.joint_margin))

    @property
    def max_dpsi_ds(self) -> float:
        """The dΨ/ds bound [rad per unit s]."""
        return float(self.settings.max_dpsi_ds)

    def value(self, q: FloatArray) -> float:
        """The margin of a joint path (N, 7) [rad]: the worst over its samples (hard limits)."""
        return float(np.min(state_margins(self.map_robot, self.collision, q, self.objective)))

    def background_map(self, gc: GC) -> FeasibilityMap:
        """The joint-limit map of configuration gc (no collision model): the map plot's
        background for a plan that needed no map."""
        return build_feasibility_map(self.map_robot, self.path, gc, None)

    def report(self, label: str, fraction: float) -> None:
        """Pass a stage's progress to the callback, if any."""
        if self.progress is not None:
            self.progress(label, fraction)


class OutcomeKind(Enum):
    """What became of one configuration on a path."""

    PLANNED = "planned"
    JOINS = "joins"
    BLOCKED = "blocked"
    LIMITS_SCREEN = "limits screen"
    NOT_MAPPED = "not mapped"
    NOT_TRIED = "not tried"
    SEARCH_FAILED = "search failed"
    JOINT_PATH_FAILED = "joint path failed"
    CONTINUATION_STOPPED = "continuation stopped"
    CONTINUATION_FAILED = "continuation failed"

    @property
    def by_continuation(self) -> bool:
        """Whether the feasible objective's continuation gave this outcome."""
        return self in (OutcomeKind.CONTINUATION_STOPPED, OutcomeKind.CONTINUATION_FAILED)


class Outcome(str):
    """One configuration's outcome: the message (a str, as summary.json shows it) and its kind.

    Attributes:
        kind: the `OutcomeKind`; code tests this, never the message.
    """

    kind: OutcomeKind

    def __new__(cls, kind: OutcomeKind, message: str) -> Outcome:
        self = super().__new__(cls, message)
        object.__setattr__(self, "kind", kind)
        return self

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError(f"Outcome is immutable (cannot set {name!r})")

    def __getnewargs__(self) -> tuple[Any, ...]:  # type: ignore[override]
        return (self.kind, str(self))

    def then(self, later: Outcome) -> Outcome:
        """This outcome followed by a later one (of the later one's kind)."""
        return Outcome(later.kind, f"{self}; then {later}")


@dataclass(frozen=True, eq=False)
class Refusal:
    """A strategy's answer when it found no plan.

    Attributes:
        error: the refusal to raise when no fallback plans (a NoPlanError, e.g. the
            BlockedPathError of the maps).
        tried: {gc: outcome} of the configurations considered.
        stage_times: seconds spent per stage (as `PathFollow.stage_times`).
    """

    error: NoPlanError
    tried: dict[GC, Outcome]
    stage_times: dict[str, float] = field(default_factory=dict)


#: A strategy: one entry point per objective type.
Strategy = Callable[[PathProblem], "PathFollow | Refusal"]


class StageTimer:
    """Seconds per stage, added up where they are spent (``with timer("search"): ...``)."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}

    @contextmanager
    def __call__(self, stage: str) -> Iterator[None]:
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.add(stage, time.perf_counter() - t0)

    def add(self, stage: str, seconds: float) -> None:
        """Count ``seconds`` to ``stage``."""
        self.seconds[stage] = self.seconds.get(stage, 0.0) + float(seconds)

    def __getitem__(self, stage: str) -> float:
        return self.seconds.get(stage, 0.0)

    def add_all(self, times: dict[str, float]) -> None:
        """Count every stage of ``times``."""
        for stage, seconds in times.items():
            self.add(stage, seconds)
