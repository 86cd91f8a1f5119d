"""Follow one Cartesian path: per-GC feasibility maps, the (s, Ψ) search, the joint path q(s)."""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planner.errors import NoPlanError
from planner.planning.feasibility import (
    FeasibilityMap,
    Progress,
    build_feasibility_map,
    limits_only_screen,
)
from planner.planning.paths import CartesianPath
from planner.planning.search_types import SearchSettings
from planner.robot.ik import GC
from planner.robot.model import Robot

log = logging.getLogger(__name__)

__all__ = ["JOINT_PATH_DS", "MAX_JOINT_STEP", "PathFollow", "fail_message", "follow_path"]

#: Joint-path sampling step in s before timing (the spline through these points is timed).
JOINT_PATH_DS = 0.002
#: Largest joint step [rad] allowed between consecutive joint-path samples (IK branch flips).
MAX_JOINT_STEP = 0.15


@dataclass(frozen=True, eq=False)
class PathFollow:
    """How the path is followed: the configuration, Ψ(s) and the joint path q(s).

    Attributes:
        gc: the configuration that worked.
        psi_path: Ψ(s) found by the search (planner.planning.search_types.PsiPath).
        fmap: the feasibility map of that configuration.
        maps: maps built for every configuration tried.
        tried: {gc: outcome} for each configuration considered.
        s: (N,) path parameters of the joint path, 0 to 1.
        q: (N, 7) joint path [rad] from the exact IK along Ψ(s).
        stage_times: seconds spent building maps ("map") and searching ("search").
    """

    gc: GC
    psi_path: Any
    fmap: FeasibilityMap
    maps: dict[GC, FeasibilityMap]
    tried: dict[GC, str]
    s: NDArray[np.float64]
    q: NDArray[np.float64]
    stage_times: dict[str, float]


def fail_message(s: float, T: NDArray[np.float64], reason: str) -> str:
    """The one-line "cannot be followed at s" message, with the tool position at s."""
    p = T[:3, 3]
    return (
        f"no plan: the path cannot be followed at s = {s:.3f} (tool at x={p[0]:.3f} "
        f"y={p[1]:.3f} z={p[2]:.3f} m): {reason}"
    )


def follow_path(
    robot: Robot,
    collision: Any,
    path: CartesianPath,
    settings: SearchSettings,
    *,
    gcs: Sequence[GC] | None = None,
    start_psi: float | None = None,
    progress: Progress | None = None,
) -> PathFollow:
    """Find a configuration and Ψ(s) that follow the path, and the joint path q(s).

    Configurations are screened on the joint limits alone first, then tried in order of how
    far along the path their limits allow; the first one whose feasibility map has no gap and
    whose search succeeds is taken.

    Args:
        robot: the arm.
        collision: a collision model (planner.sets.collision.CollisionModel) or None.
        path: the tool path T(s), s in [0, 1].
        settings: search options.
        gcs: configurations to try (default: all eight).
        start_psi: Ψ at s = 0 [rad], or None to let the search choose.
        progress: callback (stage label, fraction) for long stages.

    Raises:
        NoPlanError: no configuration can follow the path (names s, pose and reason), or the
            search found nothing in the time limit.
    """
    from planner.planning.search import search_psi
    from planner.planning.timing import check_continuity

    gcs = tuple(gcs) if gcs is not None else GC.all()
    t_map = time.perf_counter()
    screen = limits_only_screen(robot, path, gcs)
    tried: dict[GC, str] = {}
    order = sorted(gcs, key=lambda g: -screen[g][0])
    furthest: tuple[float, str] = (-1.0, "")
    for g in order:
        first, why = screen[g]
        if np.isfinite(first):
            tried[g] = f"fails at s = {first:.3f}: {why}"
            if first > furthest[0]:
                furthest = (first, why)
    candidates = [g for g in order if not np.isfinite(screen[g][0])]
    map_time = time.perf_counter() - t_map
    maps: dict[GC, FeasibilityMap] = {}
    search_time = 0.0
    chosen = None
    for g in candidates:
        t0 = time.perf_counter()
        fmap = build_feasibility_map(robot, path, g, collision, progress=progress)
        map_time += time.perf_counter() - t0
        maps[g] = fmap
        gap = fmap.first_gap()
        if gap is not None:
            s_gap = float(fmap.s[gap])
            tried[g] = f"fails at s = {s_gap:.3f}: {fmap.reasons[gap]}"
            if s_gap > furthest[0]:
                furthest = (s_gap, fmap.reasons[gap])
            continue
        t0 = time.perf_counter()
        try:
            if progress is not None:
                progress(f"search gc {tuple(g)}", 0.0)
            psi_path = search_psi(fmap, settings, start_psi=start_psi)
        except NoPlanError as exc:
            search_time += time.perf_counter() - t0
            tried[g] = f"search failed: {exc}"
            if np.isfinite(exc.s) and exc.s > furthest[0]:
                furthest = (float(exc.s), exc.reason or "no path found")
            continue
        search_time += time.perf_counter() - t0
        if progress is not None:
            progress(f"search gc {tuple(g)}", 1.0)
        tried[g] = "planned"
        chosen = (g, fmap, psi_path)
        break
    if chosen is None:
        s_fail, why = furthest if furthest[0] >= 0 else (0.0, "no configuration works")
        raise NoPlanError(
            fail_message(s_fail, path.pose(min(max(s_fail, 0.0), 1.0)), why),
            s=s_fail,
            reason=why,
        )
    g, fmap, psi_path = chosen

    # Joint path from the exact IK along the chosen Ψ(s).
    n = max(int(np.ceil(1.0 / JOINT_PATH_DS)) + 1, 51)
    s_dense = np.linspace(0.0, 1.0, n)
    psi_dense = psi_path.psi_at(s_dense)
    q_dense = robot.ik_batch(path.pose(s_dense), psi_dense, g, on_unreachable="nan")
    if not np.all(np.isfinite(q_dense)):
        bad = float(s_dense[np.flatnonzero(~np.isfinite(q_dense).all(axis=1))[0]])
        raise NoPlanError(fail_message(bad, path.pose(bad), "unreachable"), s=bad)
    check_continuity(s_dense, q_dense, MAX_JOINT_STEP)
    return PathFollow(
        gc=g,
        psi_path=psi_path,
        fmap=fmap,
        maps=maps,
        tried=tried,
        s=s_dense,
        q=q_dense,
        stage_times={"map": map_time, "search": search_time},
    )
