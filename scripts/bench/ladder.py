"""Descartes-style path following: sampled numerical-IK solutions per waypoint joined by a DP."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from bench.counting import configs_checked
from bench.numik import NumIKParams, numerical_ik
from bench.results import JointPath, _empty_path
from bench.validate import _positive_float, _positive_int
from bench.waypoints import waypoint_grid
from planner.planning.motion.joint_motion import JointSpaceChecker

if TYPE_CHECKING:
    from planner.planning.paths.spec import CartesianPath
    from planner.robot.model import Robot

FloatArray = NDArray[np.float64]

__all__ = ["LadderParams", "ladder_graph_path"]

#: Distance [rad] (largest joint difference) below which two IK solutions count as the same.
SAME_SOLUTION_RAD = 1e-3


@dataclass(frozen=True)
class LadderParams:
    """Tuning of `ladder_graph_path` (defaults used by the benchmarks).

    Attributes:
        step_m, step_rad, n_min, n_max: rung spacing (see `waypoint_grid`): a rung every 1 cm
            of tool travel or 0.05 rad of tool turn, 11 to 151 rungs.
        random_samples: IK solutions from random starts per rung (the first rung gets
            `rung_size` of them).
        rung_size: largest number of solutions kept per rung.
        fill_attempts: further random IK attempts for a rung that has no valid solution after
            its regular samples (a rejection loop until the first valid one).
        max_joint_step: edges whose largest joint change exceeds this are dropped [rad].
        max_repairs: edges found in collision (lazily, on the shortest path) before giving up.
    """

    step_m: float = 0.01
    step_rad: float = 0.05
    n_min: int = 11
    n_max: int = 151
    random_samples: int = 16
    rung_size: int = 32
    fill_attempts: int = 500
    max_joint_step: float = 0.3
    max_repairs: int = 200

    def __post_init__(self) -> None:
        _positive_int(self.random_samples, "random_samples", 0)
        _positive_int(self.rung_size, "rung_size")
        _positive_int(self.fill_attempts, "fill_attempts", 0)
        _positive_float(self.max_joint_step, "max_joint_step")
        _positive_int(self.max_repairs, "max_repairs", 0)


def _dedupe(cands: list[FloatArray]) -> FloatArray:
    """Drop solutions within SAME_SOLUTION_RAD (largest joint difference) of an earlier one."""
    out: list[FloatArray] = []
    for q in cands:
        if all(float(np.max(np.abs(q - o))) > SAME_SOLUTION_RAD for o in out):
            out.append(q)
    return np.array(out, dtype=float).reshape(-1, 7)


def _rung_edges(a: FloatArray, b: FloatArray, max_step: float) -> FloatArray:
    """(Ka, Kb) Euclidean joint distances, inf where a joint changes by more than max_step."""
    d = b[None, :, :] - a[:, None, :]
    w = np.linalg.norm(d, axis=2)
    w[np.max(np.abs(d), axis=2) > max_step] = np.inf
    return w


def _shortest_through(weights: list[FloatArray]) -> tuple[float, list[int]]:
    """Dynamic programme over the layered graph: (cost, node per rung) of the cheapest chain."""
    cost = np.zeros(weights[0].shape[0])
    back: list[NDArray[np.int64]] = []
    for w in weights:
        total = cost[:, None] + w
        arg = np.argmin(total, axis=0)
        cost = total[arg, np.arange(w.shape[1])]
        back.append(arg)
    end = int(np.argmin(cost))
    best = float(cost[end])
    chain = [end]
    for arg in reversed(back):
        chain.append(int(arg[chain[-1]]))
    chain.reverse()
    return best, chain


def ladder_graph_path(
    robot: Robot,
    checker: JointSpaceChecker,
    path: CartesianPath,
    *,
    rng: np.random.Generator | int,
    params: LadderParams | None = None,
    ik_params: NumIKParams | None = None,
) -> JointPath:
    """Descartes-style path following: sampled IK solutions per waypoint, joined by a DP.

    The path is cut into rungs (`waypoint_grid`). Each rung holds numerical-IK solutions of
    its pose that are within the limits and collision-free (`checker`): `random_samples` from
    random starts, plus one seeded from each solution of the previous rung (cheapest first by
    cost-to-come, up to `rung_size` in all); a rung left empty keeps drawing random starts, up
    to `fill_attempts`, until one solution is valid. For a redundant arm the seeding is what makes
    consecutive rungs connect at all: random samples of the 1-D self-motion manifold of a pose
    lie radians apart. Edges join consecutive rungs with their Euclidean joint distance as cost,
    dropped when a joint changes by more than `max_joint_step`. The cheapest chain from the
    first rung to the last is found by dynamic programming; its edges are then collision-checked
    as straight joint motions (lazily: an edge in collision is removed and the DP re-run). The
    tool is constrained only at the rungs: between them it moves as the joints interpolate.

    Args:
        robot: the arm.
        checker: validity of configurations and motions (collision model wrapped by a
            `bench.counting.CountingCollision`, which counts the collision checks).
        path: the tool path (world frame).
        rng: random generator (or seed) of the IK starts.
        params: `LadderParams`.
        ik_params: CLIK tuning for `numerical_ik`.

    Returns:
        JointPath (method ``ladder``): s = the rungs' path parameters, q (M, 7). On failure
        (a rung without solutions, rungs that cannot be joined, too many repairs) success is
        False, the reason names the s where it failed and `fraction` is the share of rungs
        built. ``stats``: rungs, mean rung size, repairs.
    """
    t0 = time.perf_counter()
    p = params or LadderParams()
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    s = waypoint_grid(path, p.step_m, p.step_rad, p.n_min, p.n_max)
    poses = path.pose(s)
    n0 = configs_checked(checker)
    solves = 0
    rungs: list[FloatArray] = []
    weights: list[FloatArray] = []
    cost = np.zeros(0)

    def fail(reason: str, fraction: float) -> JointPath:
        return _empty_path(
            "ladder",
            t0,
            reason,
            ik_solves=solves,
            collision_checks=configs_checked(checker) - n0,
            fraction=fraction,
        )

    for i, T in enumerate(poses):
        cands: list[FloatArray] = []
        if i > 0:
            n_seed = max(0, p.rung_size - p.random_samples)
            for k in np.argsort(cost, kind="stable")[:n_seed]:
                if not np.isfinite(cost[k]):
                    break
                res = numerical_ik(
                    robot, T, rng=gen, q0=rungs[-1][k], max_restarts=0, params=ik_params
                )
                solves += 1
                if res.success and res.q is not None:
                    cands.append(res.q)
        n_rand = p.random_samples if i > 0 else max(p.random_samples, p.rung_size)
        for _ in range(n_rand):
            res = numerical_ik(robot, T, rng=gen, max_restarts=0, params=ik_params)
            solves += 1
            if res.success and res.q is not None:
                cands.append(res.q)
        rung = _dedupe(cands)
        if rung.shape[0]:
            rung = rung[checker.valid_batch(rung)][: p.rung_size]
        for _ in range(p.fill_attempts if rung.shape[0] == 0 else 0):
            res = numerical_ik(robot, T, rng=gen, max_restarts=0, params=ik_params)
            solves += 1
            if res.success and res.q is not None and checker.valid(res.q):
                rung = res.q[None].copy()
                break
        if rung.shape[0] == 0:
            return fail(f"no collision-free IK solution found at s = {s[i]:.3f}", i / (len(s) - 1))
        if i > 0:
            w = _rung_edges(rungs[-1], rung, p.max_joint_step)
            nxt = np.min(cost[:, None] + w, axis=0)
            if not np.any(np.isfinite(nxt)):
                return fail(
                    f"no IK solutions at s = {s[i - 1]:.3f} and s = {s[i]:.3f} within "
                    f"{p.max_joint_step:g} rad of each other",
                    (i - 1) / (len(s) - 1),
                )
            weights.append(w)
            cost = nxt
        else:
            cost = np.zeros(rung.shape[0])
        rungs.append(rung)

    verified: set[tuple[int, int, int]] = set()
    repairs = 0
    while True:
        total, chain = _shortest_through(weights)
        if not math.isfinite(total):
            return fail("every chain of IK solutions through the rungs collides between rungs", 1.0)
        bad = None
        for i in range(len(weights)):
            key = (i, chain[i], chain[i + 1])
            if key in verified:
                continue
            if checker.motion_ok(rungs[i][chain[i]], rungs[i + 1][chain[i + 1]]):
                verified.add(key)
            else:
                bad = key
                break
        if bad is None:
            break
        repairs += 1
        if repairs > p.max_repairs:
            return fail(f"more than {p.max_repairs} joint motions between rungs collide", 1.0)
        weights[bad[0]][bad[1], bad[2]] = np.inf
    q = np.array([rungs[i][k] for i, k in enumerate(chain)])
    return JointPath(
        success=True,
        s=s,
        q=q,
        method="ladder",
        time_s=time.perf_counter() - t0,
        ik_solves=solves,
        collision_checks=configs_checked(checker) - n0,
        stats={
            "rungs": float(len(rungs)),
            "mean_rung_size": float(np.mean([r.shape[0] for r in rungs])),
            "repairs": float(repairs),
        },
    )
