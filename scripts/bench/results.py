"""Result types of the benchmark baselines, with the work counts the benchmark reports."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planner.robot.ik import GC

FloatArray = NDArray[np.float64]

__all__ = ["GoalResult", "JointPath"]


@dataclass(frozen=True)
class GoalResult:
    """A goal configuration for a tool pose, and the work it took.

    Attributes:
        q: (7,) joint angles [rad], or None if none was found.
        success: q is within the limits, reaches the pose and is collision-free.
        method: ``numerical-ik`` (rejection loop) or ``arm-angle`` (exact feasible set).
        ik_solves: numerical-IK attempts (the first one and every restart).
        set_computations: exact feasible-set computations (one per pose and configuration).
        collision_checks: configurations collision-checked.
        time_s: wall-clock time [s].
        reason: why it failed ("" on success).
        gc: configuration of q (arm-angle side; None otherwise).
        psi: arm angle of q [rad] (arm-angle side; NaN otherwise).
    """

    q: FloatArray | None
    success: bool
    method: str
    ik_solves: int
    set_computations: int
    collision_checks: int
    time_s: float
    reason: str = ""
    gc: GC | None = None
    psi: float = math.nan

    @property
    def adjustments(self) -> int:
        """Solve-and-judge operations: IK attempts + set computations + collision checks.

        This is the count of the paper's section VI ("solve the joint angles, then repeatedly
        adjust"): each IK attempt and each collision judgement is one adjustment; an exact
        feasible-set computation is one solve that needs no judging.
        """
        return self.ik_solves + self.set_computations + self.collision_checks


@dataclass(frozen=True)
class JointPath:
    """A joint path produced by a baseline, and the work it took.

    Attributes:
        success: the path is complete and valid (see the producing function).
        s: (M,) parameter of the waypoints, increasing from 0 to 1: the Cartesian path
            parameter for path following, the normalised joint-space arc length for motions.
        q: (M, 7) joint waypoints [rad] (on failure: the part found, possibly empty).
        method: what produced it (OMPL planner name, ``ladder`` or ``greedy``).
        time_s: wall-clock time [s].
        ik_solves: numerical-IK attempts.
        collision_checks: configurations collision-checked (motion checks included).
        reason: why it failed ("" on success).
        fraction: share of the Cartesian path covered (1.0 for a complete path).
        stats: method-specific counters (e.g. rung sizes, repairs, raw waypoint count).
    """

    success: bool
    s: FloatArray
    q: FloatArray
    method: str
    time_s: float
    ik_solves: int = 0
    collision_checks: int = 0
    reason: str = ""
    fraction: float = 1.0
    stats: dict[str, float] = field(default_factory=dict)

    @property
    def adjustments(self) -> int:
        """IK attempts + collision checks (see `GoalResult.adjustments`)."""
        return self.ik_solves + self.collision_checks


def _empty_path(method: str, t0: float, reason: str, **kw: Any) -> JointPath:
    kw.setdefault("fraction", 0.0)
    return JointPath(
        success=False,
        s=np.zeros(0),
        q=np.zeros((0, 7)),
        method=method,
        time_s=time.perf_counter() - t0,
        reason=reason,
        **kw,
    )
