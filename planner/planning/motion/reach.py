"""The goal configuration of a reach task, picked from the exact feasible arm-angle sets."""

from __future__ import annotations

import logging
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from planner.core.types import FloatArray
from planner.errors import InputError, NoPlanError
from planner.robot.ik import GC, check_pose
from planner.sets.feasible import feasible_set

if TYPE_CHECKING:
    from planner.robot.model import Robot

log = logging.getLogger(__name__)

__all__ = ["ReachGoal", "gc_order", "reach_goal"]


@dataclass(frozen=True)
class ReachGoal:
    """A collision-free, in-limit configuration that puts the tip on a goal pose.

    Attributes:
        q: (7,) joint angles [rad].
        gc: its configuration (arm, elbow, wrist).
        psi: its arm angle [rad], in [-pi, pi].
    """

    q: FloatArray
    gc: GC
    psi: float


def gc_order(
    robot: Robot, q_start: ArrayLike | None = None, gcs: Iterable[ArrayLike | GC] | None = None
) -> tuple[GC, ...]:
    """The configurations in the order `reach_goal` tries them.

    Args:
        robot: the arm.
        q_start: (7,) start configuration [rad]; its configuration comes first if allowed.
        gcs: the configurations allowed (default all eight, in `GC.all()` order).

    Raises:
        InputError: q_start is not 7 finite angles, or `gcs` is empty.
    """
    order = [GC.coerce(g) for g in gcs] if gcs is not None else list(GC.all())
    if not order:
        raise InputError("gcs: expected at least one configuration, got none")
    if q_start is not None:
        g_s = robot.arm_angle(_joints(q_start))[1]
        if g_s in order:
            order.remove(g_s)
            order.insert(0, g_s)
    return tuple(order)


def reach_goal(
    robot: Robot,
    collision: Any,
    T: ArrayLike,
    *,
    q_start: ArrayLike | None = None,
    gcs: Iterable[ArrayLike | GC] | None = None,
) -> ReachGoal:
    """The goal configuration of a reach task from the exact feasible set, no rejection loop.

    For each configuration GC in turn (`gc_order`: the start configuration's first when
    `q_start` is given), the exact feasible set of the pose, joint-limit set ∩ certified
    collision-free set (`planner.sets.feasible.feasible_set`), is computed. The first
    non-empty set gives the goal: with a start, the arm angle nearest the start's within the
    middle half of the nearest arc (`IntervalSet.central_point`: a quarter of the arc's width
    from either end, for clearance); without one, the middle of the widest arc
    (`IntervalSet.arc_midpoint`). q = ``robot.ik(T, Ψ, GC)`` is verified once (limits and
    ``collision.free_q``); certified sets make a rejection impossible unless the sets and
    the check disagree, which is logged and the next GC tried.

    Args:
        robot: the arm.
        collision: the scene's `planner.sets.collision.CollisionModel`, or None for joint
            limits only.
        T: (4, 4) goal tip pose in the world frame [m].
        q_start: (7,) start configuration [rad] (its GC is tried first, its Ψ is aimed at).
        gcs: configurations allowed (default all eight).

    Returns:
        ReachGoal.

    Raises:
        InputError: T is not a pose, or q_start / gcs are malformed.
        NoPlanError: every feasible set is empty (the goal is then provably infeasible, up to
            the set tolerance); the message names each configuration's blocker.
    """
    Tw = check_pose(T)
    if Tw.shape != (4, 4):
        raise InputError(f"T: expected one 4x4 pose, got shape {Tw.shape}")
    order = gc_order(robot, q_start, gcs)
    psi0 = None if q_start is None else float(robot.arm_angle(_joints(q_start))[0])
    blockers: list[tuple[GC, str]] = []
    kinds: list[Any] = []  # the Blocker of each empty set
    rejected = 0
    for g in order:
        fs = feasible_set(robot, collision, Tw, g)
        if fs.is_empty:
            blockers.append((g, str(fs.blocker)))
            kinds.append(fs.blocker)
            continue
        feasible = fs.feasible
        psi = feasible.arc_midpoint() if psi0 is None else feasible.central_point(psi0)
        q = np.asarray(robot.ik(Tw, psi, g), dtype=float)
        if _valid(robot, collision, q):
            log.debug("reach_goal: gc %s, psi %.6f", tuple(g), psi)
            return ReachGoal(q=q, gc=g, psi=float(psi))
        rejected += 1
        blockers.append((g, "goal from the feasible set failed the collision check"))
        log.warning("reach_goal: q at psi %.6f, gc %s from a feasible set is not valid", psi, g)
    p = Tw[:3, 3]
    where = f"tool at x={p[0]:.3f} y={p[1]:.3f} z={p[2]:.3f} m"
    causes = _causes(blockers)
    if rejected:
        raise NoPlanError(
            f"no reach goal ({where}): {rejected} goal(s) from non-empty feasible sets failed "
            f"the collision check: {causes}",
            reason="collision check",
            pose=Tw,
        )
    causes_once = {why for _, why in blockers}
    raise NoPlanError(
        f"no reach goal ({where}): no feasible arm angle in any of the {len(order)} "
        f"configurations tried: {causes}",
        reason=causes_once.pop() if len(causes_once) == 1 else "empty feasible set",
        blocker=kinds[0] if len(set(map(str, kinds))) == 1 else None,
        pose=Tw,
    )


def _causes(blockers: list[tuple[GC, str]]) -> str:
    """The causes, each once: ``cause`` when one blocks every configuration, else
    ``cause for gc (1, 1, 1), (1, -1, 1); cause for gc ...``."""
    by: dict[str, list[GC]] = {}
    for g, why in blockers:
        by.setdefault(why, []).append(g)
    if len(by) == 1:
        return next(iter(by))
    return "; ".join(
        f"{why} for gc {', '.join(str(tuple(g)) for g in gcs)}" for why, gcs in by.items()
    )


def _joints(q: ArrayLike) -> FloatArray:
    arr = np.array(q, dtype=float)
    if arr.shape != (7,) or not np.all(np.isfinite(arr)):
        raise InputError(f"q_start: expected 7 finite joint angles, got {np.asarray(q).tolist()}")
    return arr


def _valid(robot: Robot, collision: Any, q: FloatArray) -> bool:
    """Whether q (7,) [rad] is finite, within the joint limits and collision-free."""
    if not (np.all(np.isfinite(q)) and bool(robot.within_limits(q))):
        return False
    return collision is None or bool(collision.free_q(q[None])[0])
