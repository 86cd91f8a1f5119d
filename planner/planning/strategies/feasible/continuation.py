"""Ψ(s) by continuation: the fast follower of the `feasible` objective (no map, no optimum).

From a start arm angle at s = 0, the path is followed one step of s at a time (the search's
s_resolution / SPLIT), Ψ moving by at most the dΨ/ds bound per step, in steps of
psi_resolution / SUB: at each step the arm angles within reach are solved in one batch on the
pose's self-motion manifold (`Robot.self_motion`), ranked by the joint acceleration they ask
(the joints keep their rates as well as they can) and, while a joint is near its limit, by the
distance they gain from it first, and the best one whose motion from the previous state is
collision-free (with a small clearance buffer) is taken. This is what a seeded IK follower
(MoveIt's computeCartesianPath, TRAC-IK stepping) does, with the exact IK and the exact
joint-limit test; like such a follower it can run into a dead end, and then the caller falls
back to the maps, which decide. Every motion of the polyline it returns has passed the same exact
motion check as every planned Ψ(s) (`MotionChecker`'s resolution under `MarginOracle`'s test),
step by step; a moving-average smoothing of it is kept only if it passes that check too.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass
from enum import Enum
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planner.core.types import FloatArray
from planner.errors import UnreachableError
from planner.planning.objectives.objective import Objective
from planner.planning.paths.spec import CartesianPath
from planner.planning.search.motion_check import MotionChecker
from planner.planning.search.types import PsiPath, SearchSettings
from planner.planning.strategies.margin.candidate import MarginOracle
from planner.robot.ik import GC
from planner.robot.model import Robot

log = logging.getLogger(__name__)

__all__ = ["Continuation", "Stop", "continue_path"]

#: Start arm angles tried per configuration: the middles of the STARTS longest comfortable free
#: arcs at s = 0, found on a grid of START_CELL [rad].
STARTS, START_CELL = 3, 0.04
#: Score (distance to the nearest limit / joint_scale) from which Ψ no longer moves for more.
CALM_SCORE = 0.5
#: Resolution of the ranking of arm angles by their capped joint-limit score (in units of it).
SCORE_TIER = 0.05
#: Steps of the stepping per s_resolution: moves of psi_resolution per step need no inner states,
#: so this sets the dΨ/ds [rad per unit s] the stepping reaches without them (SPLIT x
#: psi_resolution / s_resolution).
SPLIT = 2
#: Clearance [m] the checked states keep beyond the scene's margin by default (see _Follower).
BUFFER = 0.0002
#: Candidate arm angles per psi_resolution (moves up to psi_resolution need no inner states).
SUB = 4
#: Candidates whose motions are checked together in one batch (moves beyond psi_resolution).
CHUNK = 6
#: Half-width (in steps of s) of the moving average tried on the finished polyline.
SMOOTH_HALF = 8


class Stop(str, Enum):
    """Why the stepping stopped short of s = 1 (the value is the message)."""

    NO_START = "no feasible start arm angle at s = 0"
    START = "the start state is infeasible"
    UNREACHABLE = "the pose is out of reach"
    LIMITS = "every arm angle within reach violates a joint limit"
    COLLISION = "every arm angle within reach collides"

    @property
    def collision_bound(self) -> bool:
        """Whether a clearance requirement can have caused it (a smaller buffer may pass)."""
        return self in (Stop.NO_START, Stop.START, Stop.COLLISION)


@dataclass(frozen=True, eq=False)
class Continuation:
    """What `continue_path` found for one configuration.

    Attributes:
        gc: the configuration.
        psi_path: Ψ(s) that passed the exact check, or None.
        furthest_s: the largest s reached by any start (1.0 when psi_path is set).
        reason: why it stopped short (None when psi_path is set).
        states: (s, Ψ) states checked (stepping and the motion check).
    """

    gc: GC
    psi_path: PsiPath | None
    furthest_s: float
    reason: Stop | None
    states: int


def _start_cells(score: FloatArray, free: NDArray[np.bool_], k: int) -> list[int]:
    """Middles of the k longest runs of free cells with the best capped score, on the circle."""
    ok = free & (score >= score[free].max() - 1e-12) if free.any() else free
    n = ok.size
    if not ok.any():
        return []
    if ok.all():
        return [int(np.argmax(score))]
    first = int(np.flatnonzero(~ok)[0])  # rotate so that a run never wraps
    rolled = np.roll(ok, -first)
    edges = np.diff(np.concatenate([[0], rolled.astype(np.int8), [0]]))
    lo, hi = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    runs = sorted(zip(hi - lo, lo, strict=True), key=lambda r: -r[0])[:k]
    return [int((first + lo_ + (ln - 1) // 2) % n) for ln, lo_ in runs]


class _Follower:
    """The stepping of one configuration (module docstring)."""

    def __init__(
        self,
        robot: Robot,
        collision: Any,
        path: CartesianPath,
        gc: GC,
        settings: SearchSettings,
        objective: Objective,
        buffer: float = BUFFER,
    ) -> None:
        self.robot, self.collision, self.path, self.gc = robot, collision, path, gc
        self.objective, self.joint_margin = objective, float(robot.joint_margin)
        k_n = max(2, math.ceil(SPLIT / settings.s_resolution - 1e-9))
        self.s = np.linspace(0.0, 1.0, k_n + 1)
        self.poses = path.pose(self.s)
        self.dpsi = float(settings.psi_resolution)
        self.h = self.dpsi / SUB  # the candidates' spacing in Ψ [rad]
        w = math.floor(settings.max_dpsi_ds * (1.0 / k_n) / self.h + 1e-9)
        offs = np.arange(-w, w + 1)
        self.offs = offs[np.argsort(np.abs(offs), kind="stable")]  # 0, -1, 1, -2, 2, ...
        self.cheap = self.offs[np.abs(self.offs) <= SUB]
        # every checked state keeps `buffer` [m] of clearance beyond the scene's margin and
        # buffer / clearance_scale x joint_scale [rad] to the limits: the motion between two
        # checked states may dip a little below what they have (at most 26 um measured, in
        # every configuration of the shipped path scenes), and the dense joint path is
        # checked with the true margins afterwards
        self.threshold = float(buffer) / objective.clearance_scale
        self.oracle = MarginOracle(robot, collision, path, gc, objective, self.threshold)
        self.need = None if collision is None else collision.margin + float(buffer)
        self.checker = MotionChecker(self.oracle, settings)
        self._sms: dict[int, Any] = {}
        self.n_free = 0  # configurations collision-checked while stepping
        self.inv_vel = 1.0 / np.asarray(robot.velocity_limits, dtype=float)
        self.lower, self.upper = robot.lower, robot.upper
        self.inv_js = 1.0 / objective.joint_scale

    def _joints(self, k: int, psi: FloatArray) -> FloatArray:
        sm = self._sms.get(k)
        if sm is None:
            sm = self._sms[k] = self.robot.self_motion(self.poses[k])
        q: FloatArray = sm.ik(psi, self.gc)
        return q

    def _score(self, q: FloatArray) -> FloatArray:
        """Capped joint-limit score: min(distance to the nearest limit / joint_scale, 1); -inf
        where it is below the oracle's threshold (or outside the limits)."""
        # `objective.joint_margins` in fewer array operations (a few candidates per call)
        d = np.minimum(q - self.lower, self.upper - q).min(axis=1)
        sc = (d + self.joint_margin) * self.inv_js
        ok = (d >= 0.0) & (sc >= self.threshold)  # NaN rows: False
        return np.where(ok, np.minimum(sc, 1.0), -np.inf)

    def _free(self, q: FloatArray, margin: float | None = None) -> NDArray[np.bool_]:
        """Collision-free with `margin` [m] of obstacle clearance (default: margin + BUFFER)."""
        if self.collision is None:
            return np.ones(q.shape[0], dtype=bool)
        self.n_free += q.shape[0]
        m = self.need if margin is None else margin
        return np.asarray(self.collision.free_q(q, margin=m), dtype=bool)

    def starts(self, start_psi: float | None) -> list[float]:
        """Start arm angles [rad] at s = 0: start_psi, or the best comfortable free cells."""
        if start_psi is not None:
            return [float(start_psi)]
        n = round(2 * math.pi / START_CELL)
        grid = np.asarray(-math.pi + (np.arange(n) + 0.5) * (2 * math.pi / n), dtype=np.float64)
        try:
            q = self._joints(0, grid)
        except UnreachableError:
            return []
        score = self._score(q)
        free = np.isfinite(score)
        idx = np.flatnonzero(free)
        if idx.size:
            free[idx] = self._free(q[idx])
        return [float(grid[i]) for i in _start_cells(score, free, STARTS)]

    def run(self, psi0: float) -> tuple[FloatArray, int, Stop | None]:
        """Ψ per step from psi0 (unwrapped), the steps made and why it stopped (None at s = 1)."""
        k_n = self.s.size
        psi = np.empty(k_n)
        psi[0] = psi0
        q0 = self._joints(0, np.array([psi0]))
        score0 = float(self._score(q0)[0])
        if not (math.isfinite(score0) and self._free(q0)[0]):
            return psi[:1], 0, Stop.START
        q_prev, prev_tier = q0[0], float(math.floor(score0 / SCORE_TIER + 1e-9))
        q_pred = q_prev
        for k in range(1, k_n):
            try:
                # the moves that need no inner states first; the whole window when each of
                # them loses distance to the limits or collides
                got = self._step(k, psi[k - 1], q_pred, prev_tier, self.cheap)
                if got is None:
                    got = self._step(k, psi[k - 1], q_pred, prev_tier, self.offs)
            except UnreachableError:
                return psi[:k], k - 1, Stop.UNREACHABLE
            if got is None or isinstance(got, Stop):  # (None only for the cheap moves)
                return psi[:k], k - 1, got or Stop.COLLISION
            psi[k], q_k, tier_k = got
            q_pred = 2.0 * q_k - q_prev
            q_prev, prev_tier = q_k, tier_k
        return psi, k_n - 1, None

    def _step(
        self,
        k: int,
        p0: float,
        q_pred: FloatArray,
        prev_tier: float,
        offs: NDArray[np.int64],
    ) -> tuple[float, FloatArray, float] | Stop | None:
        """The next state (Ψ, q, tier) among the moves offs (in steps of h) from Ψ = p0 at
        row k - 1; None if, for the cheap moves, each one loses tier or collides; the `Stop`
        if the whole window fails.

        The joints keep their rates as well as they can (the largest deviation from the
        previous step's joint motion q_pred, in units of each joint's velocity limit: the least
        joint acceleration); while a joint is within CALM_SCORE x joint_scale of its limit, the
        moves that gain distance to it come first: the capped score in tiers of SCORE_TIER,
        those one tier better than the previous state's (or the best tier, if lower) first.
        """
        whole = offs is self.offs
        cand = np.asarray(p0 + self.h * offs, dtype=np.float64)
        q = self._joints(k, cand)
        score = self._score(q)
        ok = np.isfinite(score)
        if not ok.any():
            return Stop.LIMITS if whole else None
        tier = np.where(ok, np.floor(score / SCORE_TIER + 1e-9), -np.inf)
        best = float(tier[ok].max())
        if not whole and best < prev_tier:
            return None
        # far enough from the limits (CALM_SCORE), only the joint motion counts
        calm = prev_tier * SCORE_TIER >= CALM_SCORE - 1e-9
        target = -np.inf if calm else min(best, prev_tier + 1.0)
        order = np.flatnonzero(ok)
        step = np.max(np.abs(q[order] - q_pred) * self.inv_vel, axis=1)
        order = order[np.lexsort((step, tier[order] < target))]
        got = self._first_free(k, p0, cand, q, order, offs)
        if got is None:
            return Stop.COLLISION if whole else None
        return float(cand[got]), q[got], float(tier[got])

    def _first_free(
        self,
        k: int,
        p0: float,
        cand: FloatArray,
        q: FloatArray,
        order: NDArray[np.int64],
        offs: NDArray[np.int64],
    ) -> int | None:
        """The first candidate in `order` whose motion from (s_{k-1}, p0) is free, or None.

        A move of at most psi_resolution has its two ends as the only checked states (the end
        alone is new): those moves come first (the preferred one alone, which away from
        obstacles is the only check, then the others in one batch); longer moves only if none
        is free, CHUNK at a time in one batch."""
        short = np.abs(offs[order]) <= SUB
        cheap = order[short]
        for idx in (cheap[:1], cheap[1:]):
            if idx.size:
                ok = self._free(q[idx])
                if ok.any():
                    return int(idx[int(np.argmax(ok))])
        far = order[~short]
        for pos in range(0, far.size, CHUNK):
            chunk = far[pos : pos + CHUNK]
            m = chunk.size
            ok = self.checker.pairs_ok(
                np.full(m, self.s[k - 1]), np.full(m, p0), np.full(m, self.s[k]), cand[chunk]
            )
            if ok.any():
                return int(chunk[int(np.argmax(ok))])
        return None

    def finish(self, psi: FloatArray, start_fixed: bool, smooth: bool) -> PsiPath:
        """The polyline, smoothed if the smoothed one passes the exact motion check, else as
        stepped (each of its motions passed that check while stepping: same oracle, same
        resolution)."""
        t0 = time.perf_counter()
        s = self.s
        if smooth and psi.size > 2 * SMOOTH_HALF + 1:
            m = SMOOTH_HALF
            pad = np.concatenate([np.full(m, psi[0]), psi, np.full(m, psi[-1])])
            sm = np.convolve(pad, np.full(2 * m + 1, 1.0 / (2 * m + 1)), mode="valid")
            if start_fixed:
                sm[0] = psi[0]
            if self.checker.path_ok(s, sm):
                return PsiPath(s, sm, "continuation", time.perf_counter() - t0, self.checker.count)
        return PsiPath(s, psi, "continuation", time.perf_counter() - t0, self.checker.count)


def continue_path(
    robot: Robot,
    collision: Any,
    path: CartesianPath,
    gc: GC,
    settings: SearchSettings,
    objective: Objective,
    *,
    start_psi: float | None = None,
    buffer: float = BUFFER,
) -> Continuation:
    """Follow the path by continuation in configuration gc (module docstring).

    Args:
        robot: the arm with the hard limits (URDF limits less its joint_margin).
        collision: the collision model, or None (joint limits only).
        path: the tool path.
        gc: the configuration.
        settings: the step in s (s_resolution), the step in Ψ (psi_resolution), the dΨ/ds
            bound, and whether to smooth (simplify).
        objective: joint_scale, the distance to the limits [rad] at which Ψ stops moving away.
        start_psi: Ψ at s = 0 [rad], or None to start from the middle of the longest free
            arc of arm angles that keep the joints joint_scale from their limits (up to STARTS
            such arcs are tried).
        buffer: clearance [m] every checked state keeps beyond the scene's margin (and the
            joint distance buffer / clearance_scale x joint_scale [rad] beyond the limits); 0
            for passages narrower than that (the caller checks the dense joint path then).
    """
    f = _Follower(robot, collision, path, gc, settings, objective, buffer)
    furthest, why = 0.0, Stop.NO_START
    for psi0 in f.starts(start_psi):
        psi, k, reason = f.run(psi0)
        if reason is None:
            got = f.finish(psi, start_psi is not None, settings.simplify)
            return Continuation(gc, got, 1.0, None, f.checker.count + f.n_free)
        if f.s[k] >= furthest:
            furthest, why = float(f.s[k]), reason
    log.info("continuation of gc %s stops at s = %.3f: %s", tuple(gc), furthest, why.value)
    return Continuation(gc, None, furthest, why, f.checker.count + f.n_free)
