"""Witness-point upper bounds of the margin on an (s, Ψ) grid, for the lazy bottleneck programme.

When a state's obstacle clearance d > 0 is evaluated, coal's nearest points of the attaining pair
are two points of the two bodies: p (robot, fixed in its joint frame) and o (obstacle, world). The
distance of two sets is at most the distance of any two of their points, so at any other joint
vector x the obstacle clearance is at most |T_joint(x) p - o|, and the margin (min of the joint
term and (clearance - margin) / clearance_scale, planner.planning.objectives.objective) at most
(|T_joint(x) p - o| - margin) / clearance_scale; below the required clearance the state is
infeasible. `WitnessGrid` applies that to the unevaluated states around each evaluated one (a few
rows and cells), which the lazy programme (planner.planning.strategies.margin.lazy_dp) then need
not ask. The joint frames come from a compiled forward kinematics of the reduced Pinocchio model,
the collision model's (`sets.collision.chain`, the one its clearance queries use).
"""

from __future__ import annotations

import logging
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from planner.core.types import FloatArray
from planner.planning.objectives.objective import Objective, state_margins_witness
from planner.robot.model import Robot

log = logging.getLogger(__name__)

__all__ = ["FINE_REACH", "SLACK", "WitnessGrid", "WitnessSet"]

IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

#: Added to every witness distance [m]: covers rounding of the two forward kinematics and the
#: distance query's own tolerance (GJK 1e-9 m, EPA 1e-6 m are far below it on a positive one).
SLACK = 1e-6
#: The neighbourhood of an evaluated state whose bounds its witness lowers on the 1 deg x 1 %
#: grid of the bottleneck programmes: rows of s and Ψ cells either side.
FINE_REACH = (6, 18)


class WitnessSet(NamedTuple):
    """Witnesses of evaluated states, placed by their (s, Ψ) (`WitnessGrid.witnesses`): each
    bounds the obstacle clearance at any joint vector, so another grid of the same path and
    configuration can use them where its states lie near (`WitnessGrid.seed`).

    Attributes:
        s, psi: (E,) the evaluated states' path parameter and arm angle [rad].
        joint, local, obstacle: (E,), (E, 3), (E, 3) as in `sets.collision.checker.Witness`.
    """

    s: FloatArray
    psi: FloatArray
    joint: IntArray
    local: FloatArray
    obstacle: FloatArray


class WitnessGrid:
    """The exact margins of an (s, Ψ) grid's states and the witness bounds they imply.

    `exact` is the lazy programme's evaluation (`objective.state_margins` of the states, which
    it equals), `tighten` its bound update after each evaluation
    (planner.planning.strategies.margin.lazy_dp).

    Args:
        robot: the arm with the hard limits (URDF limits less its joint_margin).
        collision: the collision model.
        objective: the margin scales.
        q: (K * N, 7) joint angles of the grid states, row-major (NaN: unreachable).
        shape: (K, N).
        reach_rows, reach_cells: the neighbourhood each witness is applied to.

    Attributes:
        n_lowered: bounds lowered so far (counted per witness applied).
    """

    def __init__(
        self,
        robot: Robot,
        collision: Any,
        objective: Objective,
        q: FloatArray,
        shape: tuple[int, int],
        *,
        reach_rows: int = FINE_REACH[0],
        reach_cells: int = FINE_REACH[1],
    ) -> None:
        self.robot, self.collision, self.objective = robot, collision, objective
        self.q = np.ascontiguousarray(q, dtype=np.float64)
        self.shape = (int(shape[0]), int(shape[1]))
        self.reach = (int(reach_rows), int(reach_cells))
        self._chain = getattr(collision, "chain", None)
        n_states = self.q.shape[0]
        self._cache = np.empty((n_states, 8, 3, 4))
        self._cached = np.zeros(n_states, dtype=bool)
        self._joint = np.full(n_states, -1, dtype=np.int64)
        self._local = np.full((n_states, 3), np.nan)
        self._obstacle = np.full((n_states, 3), np.nan)
        self.n_lowered = 0

    def exact(self, r: IntArray, c: IntArray) -> FloatArray:
        """Exact margins of states (r, c) (`objective.state_margins`); keeps their witnesses."""
        flat = r * self.shape[1] + c
        m, idx, wit = state_margins_witness(
            self.robot, self.collision, self.q[flat], self.objective
        )
        at = flat[idx]
        self._joint[at], self._local[at], self._obstacle[at] = wit.joint, wit.local, wit.obstacle
        return m

    def tighten(self, r: IntArray, c: IntArray, vals: FloatArray, done: BoolArray) -> None:
        """Lower the bounds `vals` (K, N) of the states around (r, c) (evaluated by `exact`) not
        yet `done` by their witnesses; -inf and done where infeasible (in place)."""
        flat = r * self.shape[1] + c
        keep = self._joint[flat] >= 0
        f = flat[keep]
        self._apply(r[keep], c[keep], self._joint[f], self._local[f], self._obstacle[f], vals, done)

    def witnesses(self, s: FloatArray, psi: FloatArray) -> WitnessSet:
        """The witnesses found so far, placed at their states' (s, Ψ): s (K,), psi (N,) the
        grid's path parameters and Ψ cell centres [rad]."""
        flat = np.flatnonzero(self._joint >= 0)
        r, c = np.divmod(flat, self.shape[1])
        return WitnessSet(s[r], psi[c], self._joint[flat], self._local[flat], self._obstacle[flat])

    def seed(
        self, ws: WitnessSet, s: FloatArray, psi: FloatArray, vals: FloatArray, done: BoolArray
    ) -> None:
        """Lower `vals` / `done` (K, N) by witnesses of another grid of the same path and
        configuration (`witnesses`), each applied around this grid's state nearest it: s (K,)
        and psi (N,) this grid's path parameters and Ψ cell centres (uniform) [rad]."""
        if ws.s.size == 0:
            return
        k_n, n = self.shape
        r = np.clip(np.rint(ws.s * (k_n - 1)), 0, k_n - 1).astype(np.int64)
        cell = 2.0 * np.pi / n
        c = np.rint((ws.psi - psi[0]) / cell).astype(np.int64) % n
        self._apply(r, c, ws.joint, ws.local, ws.obstacle, vals, done)

    def _apply(
        self,
        r: IntArray,
        c: IntArray,
        joint: IntArray,
        local: FloatArray,
        obstacle: FloatArray,
        vals: FloatArray,
        done: BoolArray,
    ) -> None:
        from planner.planning.strategies.margin.witness_kernels import tighten

        if self._chain is None or r.size == 0:
            return
        base, placements, axes = self._chain
        col = self.collision
        self.n_lowered += tighten(
            self.q, vals, done, r.astype(np.int64), c.astype(np.int64),
            np.ascontiguousarray(joint, dtype=np.int64), np.ascontiguousarray(local),
            np.ascontiguousarray(obstacle), self.reach[0], self.reach[1],
            float(col.margin), float(self.objective.clearance_scale), SLACK, self._cache,
            self._cached, base, placements, axes,
        )  # fmt: skip
