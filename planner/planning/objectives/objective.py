"""The margin objective of Ψ(s): distance to the joint limits and obstacle clearance, per state.

The margin of a state (s, Ψ) is min(d_joint / joint_scale, (clearance - margin) / clearance_scale),
d_joint the distance [rad] of the nearest joint to its URDF limit, clearance the smallest
robot-obstacle distance [m] and margin the scene's required clearance. A path's value is the
worst margin along it; the planner maximises it (docs/scenes.md, ``planner.objective``).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner.core.types import FloatArray
from planner.errors import InputError
from planner.planning.maps.connectivity import Connectivity
from planner.planning.maps.feasibility import FeasibilityMap
from planner.planning.search.types import OBJECTIVE_TYPES
from planner.robot.model import Robot

if TYPE_CHECKING:
    from planner.sets.collision.checker import Witness

__all__ = [
    "CorridorOracle",
    "OBJECTIVE_TYPES",
    "Objective",
    "joint_margins",
    "margin_at_least",
    "margin_values",
    "state_margins",
    "state_margins_witness",
    "with_joint_margin",
]


@dataclass(frozen=True)
class Objective:
    """What the Ψ(s) search optimises.

    Attributes:
        type: ``margin`` (maximise the worst margin along the path), ``length`` (the
            shortest Ψ(s), the search's own behaviour) or ``feasible`` (the first feasible
            Ψ(s), found by continuation from s = 0,
            planner.planning.strategies.feasible.continuation; the maps
            only where that runs into a dead end).
        joint_scale: joint distance [rad] worth one unit of margin.
        clearance_scale: clearance [m] worth one unit of margin.
    """

    type: str = "margin"
    joint_scale: float = 0.1
    clearance_scale: float = 0.02

    def __post_init__(self) -> None:
        if self.type not in OBJECTIVE_TYPES:
            raise InputError(
                f"objective.type: expected one of {', '.join(OBJECTIVE_TYPES)}, got {self.type!r}"
            )
        for name in ("joint_scale", "clearance_scale"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not (0 < v < math.inf):
                raise InputError(f"objective.{name}: expected a finite value > 0, got {v!r}")


def with_joint_margin(robot: Any, joint_margin: float) -> Any:
    """The robot with every joint limit moved `joint_margin` [rad] inwards (same model); it
    carries the margin (`Robot.joint_margin`, added to any it had).

    Raises:
        InputError: a negative or non-finite margin, or one that closes a joint's range.
    """
    m = float(joint_margin)
    if not (math.isfinite(m) and m >= 0.0):
        raise InputError(f"joint_margin: expected a margin >= 0 [rad], got {joint_margin!r}")
    if m == 0.0:
        return robot
    lower, upper = robot.lower + m, robot.upper - m
    if np.any(lower >= upper):
        j = int(np.flatnonzero(lower >= upper)[0]) + 1
        raise InputError(f"joint_margin: {m:g} rad closes the range of joint {j}")
    return dataclasses.replace(
        robot, lower=lower, upper=upper, joint_margin=float(robot.joint_margin) + m
    )


def margin_values(
    fmap: FeasibilityMap,
    s: ArrayLike,
    psi: ArrayLike,
    objective: Objective,
) -> FloatArray:
    """Margin of states (s_i, Ψ_i) (module docstring); -inf where the state is infeasible.

    One batch IK and one batch clearance query (`state_margins`).

    Args:
        fmap: the map (its robot's limits are the hard ones: URDF limits less the robot's
            `joint_margin`, which the joint distance adds back: it is measured to the URDF
            limits).
        s, psi: (N,) states.
        objective: the scales.
    """
    return state_margins(fmap.robot, fmap.collision, fmap.joints(s, psi), objective)


def joint_margins(robot: Robot, q: FloatArray, objective: Objective) -> FloatArray:
    """The joint term of the margin of joint vectors q (N, 7): an upper bound of the margin.

    (d_joint + robot.joint_margin) / joint_scale, d_joint the distance [rad] of the nearest
    joint to the robot's (hard) limit; -inf where a joint is outside its limit or the row is NaN
    (unreachable). `state_margins` is the minimum of this and the clearance term.
    """
    from planner.planning.objectives.kernels import joint_term

    qa = np.ascontiguousarray(q, dtype=np.float64).reshape(-1, 7)
    lo = np.ascontiguousarray(robot.lower, dtype=np.float64)
    hi = np.ascontiguousarray(robot.upper, dtype=np.float64)
    out: FloatArray = joint_term(
        qa, lo, hi, float(robot.joint_margin), float(objective.joint_scale)
    )
    return out


def state_margins(
    robot: Robot,
    collision: Any,
    q: FloatArray,
    objective: Objective,
) -> FloatArray:
    """Margin of joint vectors q (N, 7) (NaN rows: unreachable); -inf where infeasible.

    The clearance is asked only for the rows within the joint limits (one batch query,
    `CollisionModel.obstacle_clearance_q`: the self pairs only decide whether the state is
    free, their distances are not needed).

    Args:
        robot: the arm whose limits are the hard ones (URDF limits less its joint_margin).
        collision: the collision model, or None (joint term only).
        q: (N, 7) joint vectors [rad].
        objective: the scales.
    """
    return _margins(robot, collision, q, objective, witness=False)[0]


def state_margins_witness(
    robot: Robot,
    collision: Any,
    q: FloatArray,
    objective: Objective,
) -> tuple[FloatArray, NDArray[np.int64], Witness]:
    """`state_margins` and the witness points of the clearances it asked.

    Returns:
        (margins (N,), the rows whose clearance was asked (M,), their
        `planner.sets.collision.checker.Witness` (M rows)).

    Raises:
        InputError: collision is None (no clearance, no witness).
    """
    if collision is None:
        raise InputError("state_margins_witness: no collision model")
    out, idx, wit = _margins(robot, collision, q, objective, witness=True)
    return out, idx, wit


def _margins(
    robot: Robot,
    collision: Any,
    q: FloatArray,
    objective: Objective,
    *,
    witness: bool,
) -> tuple[FloatArray, NDArray[np.int64], Any]:
    out = joint_margins(robot, q, objective)
    if collision is None:
        return out, np.zeros(0, dtype=np.int64), None
    idx = np.flatnonzero(np.isfinite(out))
    if idx.size == 0:
        from planner.sets.collision.checker import Witness

        none = Witness(np.zeros(0, dtype=np.int64), np.zeros((0, 3)), np.zeros((0, 3)))
        return out, idx, none if witness else None
    # the exact obstacle clearance and the free flag; the self pairs decided yes/no only
    cl = collision.obstacle_clearance_q(q[idx])
    wit = cl.witness if witness else None
    excess = np.asarray(cl.obstacle_distance, dtype=float) - collision.margin
    val = np.minimum(out[idx], excess / objective.clearance_scale)
    out[idx] = np.where(np.asarray(cl.free, dtype=bool), val, -np.inf)
    return out, idx, wit


def margin_at_least(
    robot: Robot,
    collision: Any,
    q: FloatArray,
    objective: Objective,
    threshold: float,
) -> NDArray[np.bool_]:
    """Whether the margin of joint vectors q (N, 7) is at least ``threshold`` (NaN rows: no).

    The yes/no form of `state_margins` >= threshold, without distances: the joint term in numpy,
    then one C++ collision check with the obstacle clearance raised to margin + threshold x
    clearance_scale (`CollisionModel.free_q`; self pairs at the self margin). ``free_q`` is
    conservative by ~1e-5 m, so a state within that band of the threshold may be refused, never
    accepted wrongly.
    """
    ok = joint_margins(robot, q, objective) >= threshold
    if collision is None or not ok.any():
        return ok
    idx = np.flatnonzero(ok)
    need = collision.margin + max(0.0, float(threshold)) * objective.clearance_scale
    ok[idx] = collision.free_q(q[idx], margin=need)
    return ok


class CorridorOracle:
    """A feasibility oracle for the search: the map, restricted to a joining corridor and,
    optionally, to states whose margin is at least a threshold.

    Args:
        fmap: the map (exact state tests).
        con: its connectivity (the corridor; must be joined).
        objective: the margin scales (with `threshold`).
        threshold: smallest accepted margin, or None for feasibility only.
    """

    def __init__(
        self,
        fmap: FeasibilityMap,
        con: Connectivity,
        objective: Objective | None = None,
        threshold: float | None = None,
    ) -> None:
        if not con.joined:
            raise InputError("CorridorOracle: the map's corridor does not join s = 0 to s = 1")
        self.fmap, self.con = fmap, con
        self.objective = objective or Objective()
        self.threshold = threshold

    def is_valid_batch(self, s: FloatArray, psi: FloatArray) -> NDArray[np.bool_]:
        """Exact test of (N,) states: in the corridor, feasible, margin >= threshold."""
        s = np.asarray(s, dtype=float)
        psi = np.asarray(psi, dtype=float)
        ok = self.con.in_corridor(s, psi)
        idx = np.flatnonzero(ok)
        if idx.size:
            if self.threshold is None:
                ok[idx] = self.fmap.is_valid_batch(s[idx], psi[idx])
            else:
                fm = self.fmap
                q = fm.joints(s[idx], psi[idx])
                ok[idx] = margin_at_least(fm.robot, fm.collision, q, self.objective, self.threshold)
        return ok

    def is_valid(self, s: float, psi: float) -> bool:
        """Exact test of one state."""
        return bool(self.is_valid_batch(np.array([s]), np.array([psi]))[0])

    def start_set(self) -> list[tuple[float, float]]:
        """Corridor pieces at s = 0."""
        return self.con.start_set()

    def goal_set(self) -> list[tuple[float, float]]:
        """Corridor pieces at s = 1."""
        return self.con.goal_set()
