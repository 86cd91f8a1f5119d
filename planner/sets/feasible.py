"""The feasible arm-angle set of one pose and configuration: joint limits ∩ collision-free."""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Any

from numpy.typing import ArrayLike

from planner.core.intervals import IntervalSet
from planner.errors import UnreachableError
from planner.robot.ik import GC

#: Default boundary tolerance [rad] of the collision-free part (that of the certified scan).
DEFAULT_TOL = 1e-4


class BlockerKind(enum.Enum):
    """What empties a feasible set."""

    UNREACHABLE = "unreachable"
    JOINT_LIMITS = "joint limits"
    OBSTACLE = "obstacle"
    SELF = "self-collision"
    COLLISION = "collision"  # a collision whose pair is not known


@dataclass(frozen=True)
class Blocker:
    """Why a feasible set is empty.

    Attributes:
        kind: the kind of cause.
        joint: for JOINT_LIMITS, the joint (1..7) whose own limit set is empty; None when no
            single joint is empty and only their combination is.
        names: for OBSTACLE, (robot link, obstacle name); for SELF, the two links.
        detail: for UNREACHABLE, the reach error's message.
    """

    kind: BlockerKind
    joint: int | None = None
    names: tuple[str, str] | None = None
    detail: str = ""

    @property
    def obstacle(self) -> str | None:
        """The obstacle's name for an OBSTACLE blocker, else None."""
        return self.names[1] if self.kind is BlockerKind.OBSTACLE and self.names else None

    def __str__(self) -> str:
        """Short cause: ``unreachable (the wrist centre lies 12.3 mm beyond ...)``, ``joint
        limits`` (``joint limits (joint 4)``), ``collision with NAME (LINK)``, ``self-collision
        A / B`` or ``collision``."""
        if self.kind is BlockerKind.UNREACHABLE and self.detail:
            why = self.detail.removeprefix("pose out of reach: ")
            return f"unreachable ({why.split(' (')[0]})"
        if self.kind is BlockerKind.JOINT_LIMITS and self.joint is not None:
            return f"joint limits (joint {self.joint})"
        if self.kind is BlockerKind.OBSTACLE and self.names:
            return f"collision with {self.names[1]} ({self.names[0]})"
        if self.kind is BlockerKind.SELF and self.names:
            return f"self-collision {self.names[0]} / {self.names[1]}"
        return self.kind.value


@dataclass(frozen=True)
class FeasibleSet:
    """Feasible arm angles of one pose and configuration, with what blocks them when empty.

    Attributes:
        limits: the closed-form joint-limit set (empty if the pose is out of reach).
        free: the collision-free set [rad], computed inside `limits` (or on the whole circle
            when asked); the whole circle when no collision model is given.
        feasible: limits ∩ free.
        blocker: None when `feasible` is non-empty, else the cause.
    """

    limits: IntervalSet
    free: IntervalSet
    feasible: IntervalSet
    blocker: Blocker | None

    @property
    def is_empty(self) -> bool:
        """Whether no arm angle is feasible."""
        return self.feasible.is_empty


def feasible_set(
    robot: Any,
    collision: Any,
    T: ArrayLike,
    gc: ArrayLike | GC,
    *,
    margin: float | None = None,
    tol: float = DEFAULT_TOL,
    free_everywhere: bool = False,
) -> FeasibleSet:
    """Joint-limit set ∩ certified collision-free set of a tip pose (paper sections III-IV).

    Out-of-reach poses give empty sets (no exception): the blocker says why.

    Args:
        robot: the arm (`planner.robot.model.Robot`).
        collision: a `planner.sets.collision.CollisionModel`, or None for joint limits only.
        T: (4, 4) tip pose in the world frame [m].
        gc: configuration (arm, elbow, wrist).
        margin: obstacle clearance [m] overriding the model's (None: the model's).
        tol: boundary tolerance [rad] of the collision-free set.
        free_everywhere: scan the whole circle for `free` (as `planner intervals` reports it)
            instead of only the joint-limit set (cheaper; `feasible` is the same).
    """
    g = GC.coerce(gc)
    empty = IntervalSet.empty()
    try:
        per = robot.joint_limit_intervals(T, g, per_joint=True)
    except UnreachableError as exc:
        return FeasibleSet(empty, empty, empty, Blocker(BlockerKind.UNREACHABLE, detail=str(exc)))
    limits = IntervalSet.intersect_all(per.values())
    if collision is None:
        free = IntervalSet.full()
    elif free_everywhere:
        free = collision.collision_free(T, g, margin=margin, tol=tol).free
    elif limits.is_empty:
        free = empty
    else:
        res = collision.collision_free(T, g, margin=margin, tol=tol, within=limits)
        free = res.free
    if limits.is_empty:
        joint = next((j for j, s in per.items() if s.is_empty), None)
        return FeasibleSet(limits, free, empty, Blocker(BlockerKind.JOINT_LIMITS, joint=joint))
    feasible = limits & free
    if not feasible.is_empty:
        return FeasibleSet(limits, free, feasible, None)
    if free_everywhere:  # the blocker is the pair that blocks most of the joint-limit set
        res = collision.collision_free(T, g, margin=margin, tol=tol, within=limits)
    pair = res.blocking_pair
    if pair is None:
        blocker = Blocker(BlockerKind.COLLISION)
    elif pair.kind == "obstacle":
        blocker = Blocker(BlockerKind.OBSTACLE, names=pair.names)
    else:
        blocker = Blocker(BlockerKind.SELF, names=pair.names)
    return FeasibleSet(limits, free, feasible, blocker)
