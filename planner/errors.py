"""Exception hierarchy: one root `PlannerError`, subclasses carry what explains the failure."""

from __future__ import annotations

import enum
from collections.abc import Sequence
from typing import Any


class PlannerError(Exception):
    """Root of every error the toolkit raises on bad input or an unsolvable request."""

    #: CLI exit code for this kind of error (2 bad input, 3 no solution, 1 a bug).
    exit_code: int = 2


class InputError(PlannerError, ValueError):
    """A value given by the caller is malformed (not a rotation, wrong shape, ...)."""

    exit_code = 2


class NotSRSError(PlannerError):
    """The URDF chain is not a spherical-revolute-spherical 7-DOF arm.

    Attributes:
        joints: names of the joints whose axes fail the SRS test.
        miss_mm: by how much they miss [mm] (distance between axes, or the axis
            misalignment expressed as a distance at 1 m lever).
    """

    exit_code = 2

    def __init__(self, message: str, joints: Sequence[str] = (), miss_mm: float = float("nan")):
        super().__init__(message)
        self.joints = tuple(joints)
        self.miss_mm = miss_mm


class UnreachableError(PlannerError):
    """A tool pose is out of the arm's reach.

    Attributes:
        distance_m: how far the wrist centre lies outside the reachable shell [m].
    """

    exit_code = 3

    def __init__(self, message: str, distance_m: float = float("nan")):
        super().__init__(message)
        self.distance_m = distance_m


class SceneError(PlannerError):
    """A scene file is invalid.

    Attributes:
        field: dotted path of the offending field, e.g. ``obstacles[2].radius``.
    """

    exit_code = 2

    def __init__(self, message: str, field: str = ""):
        super().__init__(f"{field}: {message}" if field else message)
        self.field = field


class NoPlanError(PlannerError):
    """No feasible plan exists or none was found.

    Attributes:
        s: path parameter in [0, 1] where planning first fails (nan if unknown).
        reason: short cause, e.g. ``unreachable``, ``joint limits``, ``collision with post``.
        gc: the configuration (planner.robot.ik.GC) that got furthest, or None.
        psi: an arm angle [rad] at `s` that shows the blocking pose (with `gc`), or None.
        blocker: what blocks at `s` (planner.sets.feasible.Blocker), or None.
        segment: 0-based index of the task segment that fails, or None.
        pose: (4, 4) tool pose [m] in the world frame where planning fails, for failures
            without a path parameter (a reach goal), else None.
    """

    exit_code = 3

    def __init__(
        self,
        message: str,
        s: float = float("nan"),
        reason: str = "",
        *,
        gc: Any = None,
        psi: float | None = None,
        blocker: Any = None,
        segment: int | None = None,
        pose: Any = None,
    ):
        super().__init__(message)
        self.pose = pose
        self.s = s
        self.reason = reason
        self.gc = gc
        self.psi = psi
        self.blocker = blocker
        self.segment = segment


class OutputError(PlannerError):
    """An output folder or file cannot be written (exit code 2: fix ``--out``).

    Attributes:
        path: the folder or file that cannot be written.
    """

    exit_code = 2

    def __init__(self, message: str, path: str = ""):
        super().__init__(message)
        self.path = path


class InternalError(PlannerError):
    """An internal consistency check failed: a bug to report, not bad input (exit code 1)."""

    exit_code = 1


class TrajectoryCheck(enum.Enum):
    """Which check of the final trajectory verification failed."""

    POSITION_LIMIT = "position limit"
    VELOCITY_LIMIT = "velocity limit"
    ACCELERATION_LIMIT = "acceleration limit"
    JERK_LIMIT = "jerk limit"
    PATH = "tool off the path"
    CLEARANCE = "clearance"


class VerificationError(InternalError):
    """The final check of a timed trajectory failed (a plan built from certified sets must pass).

    Attributes:
        check: which check failed.
        t: time [s] of the first failing control step (nan if not per step).
        joint: 1-based joint index for a limit check, else None.
        value: the offending value (joint value [rad], speed [rad/s], acceleration [rad/s^2],
            path error [m], clearance [m]).
        bound: the bound it violates, in the same unit.
        pair: (link, obstacle or link) for a clearance failure, else None.
    """

    def __init__(
        self,
        message: str,
        check: TrajectoryCheck,
        *,
        t: float = float("nan"),
        joint: int | None = None,
        value: float = float("nan"),
        bound: float = float("nan"),
        pair: tuple[str, str] | None = None,
    ):
        super().__init__(message)
        self.check = check
        self.t = t
        self.joint = joint
        self.value = value
        self.bound = bound
        self.pair = pair
