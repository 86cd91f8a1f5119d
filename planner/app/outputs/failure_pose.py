"""The robot pose a failed plan's 3-D view shows: the blocking configuration or the nearest miss."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from planner.errors import PlannerError

__all__ = ["ShownPose", "shown_pose"]

#: Arm angles sampled per configuration when the failure names no arm angle.
_SAMPLES = 181


@dataclass(frozen=True)
class ShownPose:
    """A configuration to draw on a failure's view, and what it is.

    Attributes:
        q: (7,) joint angles [rad].
        label: one line for the page, e.g. ``blocking pose at s = 0.5, gc (1, 1, 1), psi = ...``.
        pair: the names (robot link, obstacle or link) of the pair nearest to contact at q,
            drawn red; empty when nothing collides there.
    """

    q: np.ndarray
    label: str
    pair: tuple[str, ...] = ()


def shown_pose(
    scene: Any, robot: Any, T: np.ndarray | None, gc: Any, psi: float | None, where: str
) -> ShownPose | None:
    """The configuration the failure view draws at the failing tool pose ``T``.

    With the failure's own (gc, Ψ): that pose. Without one (an empty feasible set), the arm
    angle and configuration that come nearest to feasible: the largest clearance inside the
    joint-limit set, or, where joint limits close every configuration, the arm angle with the
    smallest joint-limit violation. Unreachable everywhere (or no pose): the robot at the
    task's start configuration if it has one, else None.

    Args:
        scene: the `planner.app.scene.Scene` that failed.
        robot: its robot.
        T: (4, 4) failing tool pose [m] in the world frame, or None.
        gc, psi: the failure's configuration and arm angle [rad], or None.
        where: how the failing place reads (``segment 0, s = 0.5000``) for the label.
    """
    from planner.robot.ik import GC

    if T is not None and gc is not None and psi is not None:
        try:
            q = np.asarray(robot.ik(T, float(psi), gc), dtype=float)
            g = tuple(int(v) for v in gc)
            return ShownPose(q, f"blocking pose at {where}gc {g}, psi = {float(psi):.4f} rad")
        except PlannerError:
            pass
    if T is not None:
        best = _nearest_miss(scene, robot, T, GC.all() if gc is None else (GC.coerce(gc),))
        if best is not None:
            return ShownPose(best[0], f"nearest miss at {where}{best[1]}", best[2])
    start = getattr(getattr(scene, "task", None), "start", None)  # (7,) joints or None
    if start is not None:
        return ShownPose(np.asarray(start, dtype=float), "robot at its start configuration")
    return None


def _nearest_miss(
    scene: Any, robot: Any, T: np.ndarray, gcs: Any
) -> tuple[np.ndarray, str, tuple[str, ...]] | None:
    """(q, label, pair) of the sampled arm angle nearest to feasible at T, or None."""
    from planner.errors import UnreachableError
    from planner.sets.collision import CollisionModel

    psi = np.linspace(-np.pi, np.pi, _SAMPLES)
    collision = CollisionModel.from_scene(scene, robot)
    best: tuple[float, float, np.ndarray, str, tuple[str, ...]] | None = None
    for g in gcs:
        try:
            q = np.asarray(robot.ik(T, psi, g), dtype=float)
        except UnreachableError:
            continue
        lo, hi = np.asarray(robot.lower, dtype=float), np.asarray(robot.upper, dtype=float)
        over = np.max(np.maximum(lo - q, q - hi), axis=1)  # > 0: the worst joint's violation
        inside = over <= 0.0
        if inside.any():
            cl = collision.clearance_q(q[inside])
            k = int(np.argmax(cl.distance))
            rank = (1.0, float(cl.distance[k]))  # within the limits beats any violation
            i = int(np.flatnonzero(inside)[k])
            what = f"clearance {1000 * float(cl.distance[k]):.1f} mm"
            pair: tuple[str, ...] = tuple(cl.pair[k]) if not cl.free[k] else ()
        else:
            i = int(np.argmin(over))
            rank, what, pair = (0.0, -float(over[i])), f"{over[i]:.3f} rad beyond a joint limit", ()
        if best is None or rank > best[:2]:
            label = f"gc {tuple(int(v) for v in g)}, psi = {psi[i]:.4f} rad ({what})"
            best = (*rank, q[i], label, pair)
    return None if best is None else (best[2], best[3], best[4])
