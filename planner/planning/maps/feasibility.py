"""Feasible arm-angle maps F(s) along a Cartesian path: build once, query exactly, plot."""

from __future__ import annotations

import itertools
import logging
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner.core.intervals import IntervalSet
from planner.errors import UnreachableError
from planner.planning.paths.spec import CartesianPath
from planner.robot.ik import GC
from planner.robot.model import Robot
from planner.sets.feasible import Blocker, BlockerKind, feasible_set

log = logging.getLogger(__name__)

Progress = Callable[[str, float], None]


@dataclass(frozen=True, eq=False)
class FeasibilityMap:
    """Feasible Ψ sets F(s) = joint limits ∩ collision-free on a grid of s, for one GC.

    The grid is adaptive: refined where consecutive sets differ by more than a tolerance. The
    sets are for display, start/goal selection and diagnosis; `is_valid` and `is_valid_batch`
    test a state (s, Ψ) exactly, at that s, with the IK, the joint limits and coal.

    Attributes:
        gc: the configuration.
        s: (M,) increasing grid in [0, 1].
        limits: joint-limit sets at each s.
        feasible: F(s) at each s (limits ∩ collision-free).
        blockers: why F(s) is empty at each s (None where it is not).
    """

    robot: Robot
    path: CartesianPath
    collision: Any
    gc: GC
    s: NDArray[np.float64]
    limits: tuple[IntervalSet, ...]
    feasible: tuple[IntervalSet, ...]
    blockers: tuple[Blocker | None, ...]
    build_time_s: float = 0.0

    @property
    def reasons(self) -> tuple[str, ...]:
        """Why F(s) is empty at each s as text ("" where it is not): ``unreachable``,
        ``joint limits`` (``joint limits (joint j)``), ``collision with NAME`` or
        ``self-collision A / B`` (the pair that blocks most of the joint-limit set)."""
        return tuple("" if b is None else str(b) for b in self.blockers)

    # ----------------------------------------------------------------- queries on the grid
    def first_gap(self) -> int | None:
        """Index of the first s whose feasible set is empty, or None."""
        for i, f in enumerate(self.feasible):
            if f.is_empty:
                return i
        return None

    @property
    def complete(self) -> bool:
        """Whether every grid slice has a non-empty feasible set."""
        return self.first_gap() is None

    def min_measure(self) -> float:
        """Smallest feasible-set measure over the grid [rad]."""
        return min(f.measure() for f in self.feasible)

    def start_set(self) -> list[tuple[float, float]]:
        """Feasible pieces at s = 0."""
        return self.feasible[0].intervals

    def goal_set(self) -> list[tuple[float, float]]:
        """Feasible pieces at s = 1."""
        return self.feasible[-1].intervals

    # ----------------------------------------------------------------- exact state tests
    def joints(self, s: ArrayLike, psi: ArrayLike) -> NDArray[np.float64]:
        """Joint angles (N, 7) at states (s_k, Ψ_k); NaN rows where the pose is unreachable."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        psi = np.atleast_1d(np.asarray(psi, dtype=float))
        poses = self.path.pose(np.clip(s, 0.0, 1.0))
        return self.robot.ik_batch(poses, psi, self.gc, on_unreachable="nan")

    def is_valid_batch(self, s: ArrayLike, psi: ArrayLike) -> NDArray[np.bool_]:
        """Exact validity of states (s_k, Ψ_k): reachable, within limits, clearance >= margin."""
        q = self.joints(s, psi)
        ok = np.all(np.isfinite(q), axis=1)
        ok[ok] = self.robot.within_limits(q[ok])
        if self.collision is not None and np.any(ok):
            idx = np.flatnonzero(ok)
            ok[idx] = self.collision.free_q(q[idx])
        return ok

    def is_valid(self, s: float, psi: float) -> bool:
        """Exact validity of one state (s, Ψ)."""
        return bool(self.is_valid_batch([s], [psi])[0])

    # ----------------------------------------------------------------- refinement
    def with_slices(self, s_new: ArrayLike) -> FeasibilityMap:
        """This map with F(s) computed at the extra parameters `s_new` (in [0, 1]) too.

        Values already on the grid are ignored; the result's grid is sorted. The build time
        grows by the time spent here.
        """
        import time

        t0 = time.perf_counter()
        extra = np.unique(np.clip(np.asarray(s_new, dtype=float).reshape(-1), 0.0, 1.0))
        extra = extra[~np.isin(extra, self.s)]
        if extra.size == 0:
            return self
        new = [_slice(self.robot, self.collision, T, self.gc) for T in self.path.pose(extra)]
        s_all = np.concatenate([self.s, extra])
        order = np.argsort(s_all, kind="stable")
        lim = list(self.limits) + [n[0] for n in new]
        fea = list(self.feasible) + [n[1] for n in new]
        blk = list(self.blockers) + [n[2] for n in new]
        return FeasibilityMap(
            robot=self.robot,
            path=self.path,
            collision=self.collision,
            gc=self.gc,
            s=s_all[order],
            limits=tuple(lim[i] for i in order),
            feasible=tuple(fea[i] for i in order),
            blockers=tuple(blk[i] for i in order),
            build_time_s=self.build_time_s + time.perf_counter() - t0,
        )


def _slice(
    robot: Robot, collision: Any, T: NDArray[np.float64], gc: GC
) -> tuple[IntervalSet, IntervalSet, Blocker | None]:
    """(joint-limit set, feasible set, blocker if empty) at one pose."""
    fs = feasible_set(robot, collision, T, gc)
    return fs.limits, fs.feasible, fs.blocker


def _changed(a: IntervalSet, b: IntervalSet, tol: float) -> bool:
    if a.is_empty != b.is_empty or len(a) != len(b):
        return True
    if a.is_empty:
        return False
    return a.hausdorff(b) > tol


def build_feasibility_map(
    robot: Robot,
    path: CartesianPath,
    gc: GC,
    collision: Any = None,
    *,
    n_initial: int = 41,
    change_tol: float = 0.2,
    max_points: int = 321,
    progress: Progress | None = None,
) -> FeasibilityMap:
    """Build F(s) for one configuration on an adaptive grid of s.

    Args:
        robot: the arm.
        path: the tool path, pose(s) in the world frame.
        gc: the configuration.
        collision: a `CollisionModel` (None: joint limits only).
        n_initial: points of the initial uniform grid.
        change_tol: refine between neighbours whose sets differ by more than this [rad]
            (Hausdorff distance), or differ in emptiness or number of pieces.
        max_points: cap on the grid size.
        progress: callback (label, fraction done).
    """
    import time

    t0 = time.perf_counter()
    s_grid = list(np.linspace(0.0, 1.0, n_initial))
    poses = path.pose(np.asarray(s_grid))
    slices = {}
    label = f"map gc {tuple(gc)}"
    for k, (s, T) in enumerate(zip(s_grid, poses, strict=True)):
        slices[s] = _slice(robot, collision, T, gc)
        if progress is not None:
            progress(label, 0.5 * (k + 1) / n_initial)
    # Refine breadth-first where neighbouring sets differ.
    while len(slices) < max_points:
        keys = sorted(slices)
        mids = [
            0.5 * (a + b)
            for a, b in itertools.pairwise(keys)
            if b - a > 1e-4 and _changed(slices[a][1], slices[b][1], change_tol)
        ]
        if not mids:
            break
        mids = mids[: max_points - len(slices)]
        for s, T in zip(mids, path.pose(np.asarray(mids)), strict=True):
            slices[s] = _slice(robot, collision, T, gc)
        if progress is not None:
            progress(label, 0.5 + 0.5 * len(slices) / max_points)
    keys = sorted(slices)
    if progress is not None:
        progress(label, 1.0)
    fmap = FeasibilityMap(
        robot=robot,
        path=path,
        collision=collision,
        gc=gc,
        s=np.asarray(keys),
        limits=tuple(slices[k][0] for k in keys),
        feasible=tuple(slices[k][1] for k in keys),
        blockers=tuple(slices[k][2] for k in keys),
        build_time_s=time.perf_counter() - t0,
    )
    log.info(
        "feasibility map gc %s: %d slices, min measure %.3f rad, %.3f s",
        tuple(gc),
        len(keys),
        fmap.min_measure(),
        fmap.build_time_s,
    )
    return fmap


def limits_only_screen(
    robot: Robot, path: CartesianPath, gcs: tuple[GC, ...], n: int = 101
) -> dict[GC, tuple[float, str]]:
    """Cheap screen of configurations by joint limits alone.

    Returns:
        {gc: (first s where the joint-limit set is empty (inf if none), reason)}, so that the
        configurations that cannot follow the path are skipped before any collision query.
    """
    s = np.linspace(0.0, 1.0, n)
    poses = path.pose(s)
    out: dict[GC, tuple[float, str]] = {}
    alive = list(gcs)
    for sk, T in zip(s, poses, strict=True):  # each pose prepared once for every gc
        if not alive:
            break
        try:
            sm = robot.self_motion(T)
        except UnreachableError:
            for gc in alive:
                out[gc] = (float(sk), BlockerKind.UNREACHABLE.value)
            alive = []
            break
        for gc in list(alive):
            if sm.joint_limit_intervals(gc).is_empty:
                out[gc] = (float(sk), BlockerKind.JOINT_LIMITS.value)
                alive.remove(gc)
    for gc in alive:
        out[gc] = (float("inf"), "")
    return {gc: out[gc] for gc in gcs}
