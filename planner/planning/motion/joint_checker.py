"""Validity of joint vectors and straight joint-space motions in a scene (the 7-D checker).

`MOTION_RESOLUTION` is the motion-checking contract that the checker and the OMPL motion
validator of `planner.planning.motion.joint_motion` share.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner.core.types import FloatArray
from planner.errors import InputError

if TYPE_CHECKING:
    from planner.robot.model import Robot

__all__ = ["MOTION_RESOLUTION", "JointSpaceChecker", "joint_vector", "positive_number"]

#: Largest joint-space step [rad] (Euclidean norm over the seven joints) between configurations
#: checked along a straight joint-space motion: OMPL's validity-checking resolution in
#: `plan_joint_motion` and the step of `JointSpaceChecker.motion_ok`. (MoveIt's default, 0.005
#: of the space's extent, would be 0.07 rad for the iiwa.)
MOTION_RESOLUTION = 0.02


def joint_vector(q: ArrayLike, name: str) -> FloatArray:
    """``q`` as 7 finite joint angles [rad] (a copy); InputError naming ``name`` otherwise."""
    arr = np.array(q, dtype=float)
    if arr.shape != (7,) or not np.all(np.isfinite(arr)):
        raise InputError(f"{name}: expected 7 finite joint angles, got {np.asarray(q).tolist()}")
    return arr


def positive_number(value: Any, name: str, unit: str) -> float:
    """``value`` as a finite number > 0 [unit]; InputError naming ``name`` otherwise."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputError(f"{name}: expected a positive number [{unit}], got {value!r}")
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise InputError(f"{name}: expected a positive number [{unit}], got {value!r}")
    return v


class JointSpaceChecker:
    """Validity of joint vectors and straight joint-space motions in a scene.

    A configuration is valid when it is finite, lies within the URDF joint limits (shrunk by
    `joint_margin`) and the collision model reports it free (``collision.free_q(q)``: obstacle
    clearance >= the model's margin and self clearance >= its self margin, decided in C++; see
    `planner.sets.collision.CollisionModel.free_q`). A straight motion qa -> qb is valid when
    the configurations along it at most `resolution` apart (Euclidean joint distance) are
    valid, qb included; qa is assumed checked already (as OMPL's discrete motion validator
    does). Only configurations within the limits reach the collision model. A motion's states
    go to the collision model in one batch, coarse to fine (every `STRIDE`-th state first), that
    stops at the first collision.

    Args:
        robot: the arm (joint limits).
        collision: the scene's `planner.sets.collision.CollisionModel` (anything with
            ``free_q(q (N, 7)) -> (N,) bool``, ``all_free_q(q (N, 7)) -> bool`` and, for
            `why_invalid`, ``clearance_q``), or None to check the limits only.
        resolution: checking step along motions [rad], > 0.
        joint_margin: keep every joint this far inside its limits [rad], >= 0.

    Raises:
        InputError: a bad resolution or margin.
    """

    #: Stride of the coarse pass of a motion check (those states are checked first).
    STRIDE = 8

    __slots__ = ("collision", "lower", "resolution", "robot", "upper")

    def __init__(
        self,
        robot: Robot,
        collision: Any,
        resolution: float = MOTION_RESOLUTION,
        *,
        joint_margin: float = 0.0,
    ) -> None:
        self.resolution = positive_number(resolution, "resolution", "rad")
        if not (isinstance(joint_margin, (int, float)) and 0.0 <= joint_margin < math.inf):
            raise InputError(f"joint_margin: expected a margin >= 0 [rad], got {joint_margin!r}")
        self.robot = robot
        self.collision = collision
        #: (7,) lower and upper joint limits the checker enforces [rad].
        self.lower = np.asarray(robot.lower, dtype=float) + float(joint_margin)
        self.upper = np.asarray(robot.upper, dtype=float) - float(joint_margin)
        if np.any(self.lower > self.upper):
            raise InputError(f"joint_margin: {joint_margin!r} rad closes a joint's range")

    def valid_batch(self, q: ArrayLike) -> NDArray[np.bool_]:
        """(N,) validity of joint vectors q (N, 7) [rad] (a (7,) vector is one configuration).

        Raises:
            InputError: q is not of shape (N, 7) or (7,).
        """
        qa = np.asarray(q, dtype=float)
        if qa.ndim == 1:
            qa = qa[None]
        if qa.ndim != 2 or qa.shape[1] != 7:
            raise InputError(f"q: expected joint vectors of shape (N, 7), got {qa.shape}")
        ok = np.all(np.isfinite(qa), axis=1)
        ok[ok] = np.all((qa[ok] >= self.lower) & (qa[ok] <= self.upper), axis=1)
        if self.collision is not None and ok.any():
            ok[ok] = np.asarray(self.collision.free_q(qa[ok]), dtype=bool)
        return ok

    def valid(self, q: ArrayLike) -> bool:
        """Validity of one joint vector (7,) [rad]."""
        return bool(self.valid_batch(np.asarray(q, dtype=float).reshape(1, -1))[0])

    def all_valid(self, q: ArrayLike) -> bool:
        """Whether every joint vector of q (N, 7) [rad] is valid; the collision model sees the
        rows in order (put the likeliest collisions first) and stops at the first collision.

        Raises:
            InputError: q is not of shape (N, 7).
        """
        qa = np.asarray(q, dtype=float)
        if qa.ndim != 2 or qa.shape[1] != 7:
            raise InputError(f"q: expected joint vectors of shape (N, 7), got {qa.shape}")
        if not (np.all(np.isfinite(qa)) and np.all((qa >= self.lower) & (qa <= self.upper))):
            return False
        return self.collision is None or qa.shape[0] == 0 or bool(self.collision.all_free_q(qa))

    def motion_states(self, qa: ArrayLike, qb: ArrayLike) -> FloatArray:
        """The states (n, 7) [rad] a motion check of qa -> qb tests, qb included, qa not:
        every `STRIDE`-th state and qb first (coarse), then the rest."""
        a = np.asarray(qa, dtype=float)
        b = np.asarray(qb, dtype=float)
        n = max(1, math.ceil(float(np.linalg.norm(b - a)) / self.resolution - 1e-12))
        k = np.arange(1, n + 1)
        coarse = (k % self.STRIDE == 0) | (k == n)
        order = np.concatenate([k[coarse], k[~coarse]])
        return np.asarray(a + (order[:, None] / n) * (b - a), dtype=float)

    def motion_ok(self, qa: ArrayLike, qb: ArrayLike) -> bool:
        """Whether the straight joint-space motion qa -> qb [rad] is valid (qb included, qa not)."""
        return self.all_valid(self.motion_states(qa, qb))

    def path_ok(self, q: ArrayLike) -> bool:
        """Whether the joint polyline q (M, 7) [rad] is valid: its first point and every segment
        (all states of all segments in one batch).

        Raises:
            InputError: q is not of shape (M >= 1, 7).
        """
        qa = np.asarray(q, dtype=float)
        if qa.ndim != 2 or qa.shape[1] != 7 or qa.shape[0] < 1:
            raise InputError(f"q: expected a joint path of shape (M, 7), got {qa.shape}")
        states = [qa[:1]] + [self.motion_states(qa[i], qa[i + 1]) for i in range(len(qa) - 1)]
        return self.all_valid(np.concatenate(states))

    def why_invalid(self, q: ArrayLike) -> str:
        """Why the configuration q (7,) [rad] is invalid ("" if it is valid)."""
        qa = np.asarray(q, dtype=float)
        if not np.all(np.isfinite(qa)):
            return "not finite"
        out = np.flatnonzero((qa < self.lower) | (qa > self.upper))
        if out.size:
            return f"joint {int(out[0]) + 1} outside its limits"
        if self.collision is not None:
            c = self.collision.clearance_q(qa[None])
            if not bool(c.free[0]):
                a, b = c.pair[0]
                return f"in collision ({a} / {b} at {float(c.distance[0]):.4f} m)"
        return ""
