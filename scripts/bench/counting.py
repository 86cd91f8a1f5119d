"""Work counters as wrappers: a collision-model proxy that counts what the planners ask of it."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from planner.errors import InputError
from planner.planning.motion.joint_motion import MOTION_RESOLUTION, JointSpaceChecker

if TYPE_CHECKING:
    from planner.robot.model import Robot

__all__ = ["CountingCollision", "as_counting", "configs_checked", "counted_checker"]


class CountingCollision:
    """Proxy of a `planner.sets.collision.CollisionModel` that counts the work done through it.

    Counts configurations collision-checked (rows passed to `clearance_q`,
    `obstacle_clearance_q` and `free_q`; for
    `all_free_q` and `first_collision_q`, which stop at the first collision, the rows up to and
    including it), collision-free set
    scans (`collision_free` / `collision_free_intervals` calls) and coal distance queries (read
    from the results: ``Clearance.n_queries`` and ``CollisionFreeResult.stats.n_queries``).
    Every other attribute is the wrapped model's, so the proxy can stand in for it anywhere
    (`planner.app.pipeline.plan_scene(..., collision=proxy)`, `reach_goal`, `JointSpaceChecker`).
    Work the wrapped model does for itself (one of its methods calling another) is counted once,
    through the method called on the proxy.

    Args:
        collision: the model to wrap (a proxy is unwrapped first: counts are never shared).

    Attributes:
        wrapped: the wrapped model.
        configs_checked: configurations collision-checked (see above).
        scans: collision-free set scans.
        coal_queries: coal distance queries of all calls through the proxy.
    """

    def __init__(self, collision: Any) -> None:
        if isinstance(collision, CountingCollision):
            collision = collision.wrapped
        self.wrapped = collision
        self.configs_checked = 0
        self.scans = 0
        self.coal_queries = 0

    def __getattr__(self, name: str) -> Any:
        # only called for names the proxy does not define itself
        return getattr(self.__dict__["wrapped"], name)

    def clearance_q(self, q: ArrayLike) -> Any:
        """`CollisionModel.clearance_q`, counting its rows and coal queries."""
        res = self.wrapped.clearance_q(q)
        self.configs_checked += len(res.distance)
        self.coal_queries += int(res.n_queries)
        return res

    def obstacle_clearance_q(self, q: ArrayLike) -> Any:
        """`CollisionModel.obstacle_clearance_q`, counting its rows and coal queries."""
        res = self.wrapped.obstacle_clearance_q(q)
        self.configs_checked += len(res.obstacle_distance)
        self.coal_queries += int(res.n_queries)
        return res

    def free_q(self, q: ArrayLike, *, margin: float | None = None) -> Any:
        """`CollisionModel.free_q`, counting its rows."""
        res = self.wrapped.free_q(q, margin=margin)
        self.configs_checked += len(res)
        return res

    def first_collision_q(self, q: ArrayLike) -> int:
        """`CollisionModel.first_collision_q`, counting the rows it checked."""
        k = int(self.wrapped.first_collision_q(q))
        self.configs_checked += k + 1 if k >= 0 else int(np.atleast_2d(np.asarray(q)).shape[0])
        return k

    def all_free_q(self, q: ArrayLike) -> bool:
        """`CollisionModel.all_free_q` (through `first_collision_q`, counted)."""
        return self.first_collision_q(q) < 0

    def clearance(self, T: ArrayLike, gc: Any, psi: ArrayLike) -> Any:
        """`CollisionModel.clearance`, counting its coal queries."""
        res = self.wrapped.clearance(T, gc, psi)
        self.coal_queries += int(res.n_queries)
        return res

    def collision_free(self, T: ArrayLike, gc: Any, **kwargs: Any) -> Any:
        """`CollisionModel.collision_free`, counting the scan and its coal queries."""
        res = self.wrapped.collision_free(T, gc, **kwargs)
        self.scans += 1
        self.coal_queries += int(res.stats.n_queries)
        return res

    def collision_free_intervals(self, T: ArrayLike, gc: Any, **kwargs: Any) -> Any:
        """`CollisionModel.collision_free_intervals` (through `collision_free`, counted)."""
        return self.collision_free(T, gc, **kwargs).free

    def counts(self) -> tuple[int, int, int]:
        """(configs_checked, scans, coal_queries) so far, for differences around a call."""
        return self.configs_checked, self.scans, self.coal_queries


def counted_checker(
    robot: Robot, collision: Any, resolution: float = MOTION_RESOLUTION
) -> JointSpaceChecker:
    """A `JointSpaceChecker` whose collision model is a `CountingCollision` (made if needed)."""
    return JointSpaceChecker(robot, as_counting(collision), resolution)


def as_counting(collision: Any) -> CountingCollision:
    """`collision` itself if it is a `CountingCollision`, else a new one around it."""
    if isinstance(collision, CountingCollision):
        return collision
    return CountingCollision(collision)


def configs_checked(checker: JointSpaceChecker) -> int:
    """Configurations the checker has collision-checked so far (through its counting proxy).

    Raises:
        InputError: the checker's collision model is not a `CountingCollision`.
    """
    counter = checker.collision
    if not isinstance(counter, CountingCollision):
        raise InputError(
            "checker.collision: expected a CountingCollision (see counted_checker), got "
            f"{type(counter).__name__}"
        )
    return counter.configs_checked
