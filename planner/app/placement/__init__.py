"""Base placement: the base pose in a region whose exact margin optimum is the largest."""

from __future__ import annotations

import dataclasses
import re
import time
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from planner.app.placement.files import PLACEMENT_NAMES, prepare_folder, write_json, write_placement
from planner.app.placement.rank import base_pose, rank_base, with_base
from planner.app.placement.result import Candidate, PlacementResult, placement_summary
from planner.app.placement.search import PlacementSearch, Progress
from planner.app.placement.workers import dump_scene, evaluate_base, init_placement_worker
from planner.errors import NoPlanError, SceneError

if TYPE_CHECKING:
    from planner.app.scene import Scene


__all__ = [
    "PLACEMENT_NAMES",
    "Candidate",
    "PlacementResult",
    "base_pose",
    "dump_scene",
    "evaluate_base",
    "init_placement_worker",
    "place_base",
    "rank_base",
]


def place_base(
    scene: Scene,
    *,
    workers: int | None = None,
    ray_address: str | None = None,
    progress: Progress | None = None,
    out_dir: Path | str | None = None,
    plots: bool = True,
    view: bool = True,
    bag: bool = True,
    plan: bool = True,
) -> PlacementResult:
    """Search the scene's ``placement`` region for the base that maximises the exact margin
    optimum of its path, coarse to fine (docs/placement.md).

    Every value reported is the ``objective.optimum`` of `plan_scene` from that base, with the
    scene's objective type replaced by ``margin`` (the scene's own type is kept for the final
    plan). The coarse grid is ranked cheaply (reachability and joint-limit sets at a few s);
    the best ``placement.evaluate`` cells are planned exactly, then ``placement.refine``
    rounds plan the neighbours (steps halved each round) of the best exact bases.

    Args:
        scene: a scene with ``placement`` and a task with a path.
        workers: local worker processes (default: the CPU count).
        ray_address: evaluate on this Ray cluster instead.
        progress: callback (stage label, fraction).
        out_dir: if given, write placement.json, placement.png, scene.yaml and the plan's
            outputs there.
        plots, view, bag: the plan's PNG plots (and placement.png), 3-D view and ROS 2 bag.
        plan: plan from the chosen base (always, with out_dir).

    Raises:
        SceneError: no ``placement`` or no path in the task.
        NoPlanError: no base in the region gives a plan (the reasons counted; placement.json
            written with out_dir).
        PlannerError: a bad worker count or Ray address, an unwritable out_dir.
    """
    from planner.app.batch.runner import default_workers

    if scene.placement is None:
        raise SceneError("`place` needs a placement region: placement: {x: [lo, hi], y: "
                         "[lo, hi], yaw: [lo, hi]}", "placement")  # fmt: skip
    out = prepare_folder(Path(out_dir)) if out_dir is not None else None
    t_start = time.perf_counter()
    executor = (
        f"ray {ray_address}" if ray_address else f"local {workers or default_workers()} workers"
    )
    search = PlacementSearch(scene, workers, ray_address, progress)
    search.rank_coarse()
    t_rank = time.perf_counter() - t_start
    search.plan_coarse()
    search.refine()

    objective = {"maximised": "margin", "scene": scene.planner.objective[0],
                 "joint_scale": scene.planner.objective[1],
                 "clearance_scale": scene.planner.objective[2]}  # fmt: skip
    times = {"rank": t_rank, "evaluate": search.t_eval}
    cells, candidates = len(search.grid), search.candidates
    valued = [c for c in candidates if c.value is not None]
    if not valued:
        times["total"] = time.perf_counter() - t_start
        message = _no_base_message(candidates, cells)
        if out is not None:
            payload = placement_summary(scene, candidates, cells, times, executor, objective,
                                        None, None)  # fmt: skip
            payload["reason"] = message
            write_placement(out, payload, scene, None, candidates, plots)
        raise NoPlanError(message, reason="no base in the placement region")
    best = max(valued, key=lambda c: c.value)  # type: ignore[arg-type,return-value]
    base = base_pose(scene, best.x, best.y, best.yaw)
    chosen = with_base(scene, base)
    times["total"] = time.perf_counter() - t_start
    result = PlacementResult(chosen, base, best, tuple(candidates), cells, times, executor,
                             None, objective)  # fmt: skip
    if out is not None:
        write_placement(out, result.summary(), scene, result, candidates, plots)
    if plan or out is not None:
        from planner.app.plan_folder import FolderOptions, plan_into_folder

        t0 = time.perf_counter()
        planned = plan_into_folder(chosen, out, FolderOptions(plots, view, None, None, bag))
        times["plan"] = time.perf_counter() - t0
        times["total"] = time.perf_counter() - t_start
        result = dataclasses.replace(result, plan=planned, times_s=times)
        if out is not None:  # with the final times
            write_json(out / "placement.json", result.summary())
    return result


def _no_base_message(candidates: Sequence[Candidate], cells: int) -> str:
    reasons = Counter(_short(c.reason) for c in candidates)
    top = "; ".join(f"{n} x {why}" for why, n in reasons.most_common(3))
    planned = sum(c.status != "pruned" for c in candidates)
    return (f"placement: no base in the region gives a plan ({cells} coarse cells, the "
            f"{planned} not pruned planned exactly): {top or 'no candidate'}")  # fmt: skip


def _short(reason: str) -> str:
    """A reason without its detail (parentheses, where on the path), for counting: its first
    clause, e.g. ``no plan: no arm angle is feasible, closed by collision with wall``."""
    text = re.sub(r"\s*\([^()]*\)", "", reason)
    text = re.sub(r" at s = [-+0-9.e]+", "", text)
    return text.split(";")[0].strip()[:160]
