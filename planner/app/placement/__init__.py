"""Base placement: the base pose in a region whose exact margin optimum is the largest."""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from planner.app.scene.placement import PlacementSpec
from planner.core.types import FloatArray
from planner.errors import InternalError, NoPlanError, PlannerError, SceneError, UnreachableError

if TYPE_CHECKING:
    from planner.app.pipeline import PlanResult
    from planner.app.scene import Scene

log = logging.getLogger(__name__)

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

Progress = Callable[[str, float], None]

#: Files `place` writes beside the plan's own outputs.
PLACEMENT_NAMES = ("placement.json", "placement.png", "scene.yaml")
#: Path parameters at which the cheap rank checks reachability and the joint-limit sets.
RANK_S = np.linspace(0.0, 1.0, 9)
#: Exact candidates refined around in each refinement round.
REFINE_CENTRES = 2
_GCS = tuple((a, e, w) for a in (1, -1) for e in (1, -1) for w in (1, -1))


@dataclass(frozen=True)
class Candidate:
    """One base pose considered.

    Attributes:
        x, y: base position in the world frame [m].
        yaw: base yaw about the world z axis [rad].
        stage: ``coarse`` or ``refine N`` (N from 1).
        status: ``value`` (planned: `value` is its exact optimum), ``no plan`` (planned, no plan:
            `reason`), ``pruned`` (an exact cheap test shows no plan exists: `reason`),
            ``failed`` (the evaluation itself failed: `reason`).
        value: the margin objective's exact grid optimum from this base, or None.
        reason: why there is no value ("" with a value).
        rank: the cheap rank [rad]: over the path's configurations, the best of the smallest
            joint-limit arm-angle measure at a few s (None when pruned).
        time_s: seconds the exact evaluation took (None if not planned).
    """

    x: float
    y: float
    yaw: float
    stage: str
    status: str
    value: float | None = None
    reason: str = ""
    rank: float | None = None
    time_s: float | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready mapping (numbers rounded to 1e-6)."""
        d = dataclasses.asdict(self)
        for k in ("x", "y", "yaw", "value", "rank", "time_s"):
            if d[k] is not None:
                d[k] = round(float(d[k]), 6)
        return d


@dataclass(frozen=True, eq=False)
class PlacementResult:
    """What `place_base` found.

    Attributes:
        scene: the input scene with ``robot.base`` set to the chosen base and no placement.
        base: (4, 4) the chosen base pose in the world frame [m].
        candidate: the chosen candidate (its exact value).
        candidates: every candidate evaluated exactly or pruned, in evaluation order.
        coarse_cells: number of cells of the coarse grid.
        times_s: seconds per stage: rank, evaluate, plan, total.
        executor: ``local N workers`` or ``ray ADDRESS``.
        plan: the plan from the chosen base (with the scene's own objective), or None.
        objective: the objective type maximised (always ``margin``) and the scene's own.
    """

    scene: Scene
    base: FloatArray
    candidate: Candidate
    candidates: tuple[Candidate, ...]
    coarse_cells: int
    times_s: dict[str, float]
    executor: str
    plan: PlanResult | None = None
    objective: dict[str, Any] = field(default_factory=dict)

    @property
    def value(self) -> float:
        """The chosen base's exact margin optimum."""
        return float(self.candidate.value)  # type: ignore[arg-type]

    @property
    def evaluated(self) -> int:
        """Number of candidates planned exactly."""
        return sum(c.status in ("value", "no plan", "failed") for c in self.candidates)

    def summary(self) -> dict[str, Any]:
        """The content of placement.json."""
        return _summary(self.scene, self.candidates, self.coarse_cells, self.times_s,
                        self.executor, self.objective, self.candidate, self.base)  # fmt: skip

    def report(self) -> str:
        """A few lines for a person."""
        c = self.candidate
        ev = self.times_s.get("evaluate", 0.0)
        return "\n".join([
            f"base at x {c.x:.4f} m, y {c.y:.4f} m, yaw {c.yaw:.4f} rad: margin optimum "
            f"{self.value:.6f}",
            f"  {self.evaluated} candidates planned exactly ({self.coarse_cells} coarse cells "
            f"ranked) in {self.times_s.get('total', 0.0):.1f} s, "
            f"{self.evaluated / ev if ev > 0 else 0.0:.2f} candidates/s on {self.executor}",
        ])  # fmt: skip


# ------------------------------------------------------------------------------ base poses
def base_pose(scene: Scene, x: float, y: float, yaw: float) -> FloatArray:
    """The base at (x, y) [m] turned by yaw [rad] in the world frame; z, roll and pitch those
    of the scene's ``robot.base`` (R = Rz(yaw) Ry(pitch) Rx(roll))."""
    from planner.core.poses import make_pose, matrix_to_rpy, rpy_to_matrix

    b = scene.robot.base
    roll, pitch, _ = matrix_to_rpy(b[:3, :3])
    return make_pose([x, y, float(b[2, 3])], rpy_to_matrix([roll, pitch, yaw]))


def _with_base(scene: Scene, base: FloatArray) -> Scene:
    return dataclasses.replace(
        scene, robot=dataclasses.replace(scene.robot, base=base), placement=None
    )


# ------------------------------------------------------------------------------ cheap rank
@dataclass(frozen=True, eq=False)
class _RankModel:
    """A robot at the identity base and the task's poses, for the cheap rank."""

    robot: Any
    paths: tuple[tuple[FloatArray, tuple[tuple[int, int, int], ...]], ...]  # poses (K,4,4), gcs
    goals: tuple[FloatArray, ...]


def _rank_model(scene: Scene) -> _RankModel:
    from planner.app.scene import robot_for_scene
    from planner.planning.task.spec import SegmentKind

    robot = robot_for_scene(_with_base(scene, np.eye(4)))
    task = scene.task
    if task is None:
        raise SceneError("a task is required for `place` (task.path or task.segments)", "task")
    gcs: tuple[tuple[int, int, int], ...] = _GCS
    if task.gc is not None:
        gcs = ((int(task.gc[0]), int(task.gc[1]), int(task.gc[2])),)
    paths: list[tuple[FloatArray, tuple[tuple[int, int, int], ...]]] = []
    goals: list[FloatArray] = []
    for seg in task.segment_list():
        if seg.kind is SegmentKind.PATH:
            paths.append((np.asarray(seg.path.build().pose(RANK_S)), gcs))  # type: ignore[union-attr]
        elif seg.kind is SegmentKind.GOAL:
            goals.append(np.asarray(seg.goal))  # type: ignore[union-attr]
    if not paths:
        raise SceneError(
            "placement maximises the margin objective of a path: the task needs a path "
            "(task.path or a path segment)",
            "task",
        )
    return _RankModel(robot, tuple(paths), tuple(goals))


def rank_base(model: _RankModel, base: FloatArray) -> tuple[float | None, str]:
    """The cheap rank of a base [rad], or (None, why no plan can exist from it).

    The rank is, for each path of the task, the best over its configurations of the smallest
    measure of the joint-limit arm-angle set at `RANK_S`; the smallest over the paths. A pose
    out of reach, or a path every configuration of which leaves the joint limits at one of
    `RANK_S`, proves that no plan exists (a path is followed in one configuration): (None,
    reason).
    """
    from planner.core.poses import invert_pose

    inv = invert_pose(base)
    rank = math.inf
    for k, goal in enumerate(model.goals):
        try:
            model.robot.joint_limit_intervals(inv @ goal, _GCS[0])
        except UnreachableError as exc:
            return None, f"unreachable: goal {k + 1} is {exc.distance_m:.3f} m out of reach"
    for poses, gcs in model.paths:
        rel = inv @ poses
        for s, T in zip(RANK_S, rel, strict=True):
            try:
                model.robot.joint_limit_intervals(T, gcs[0])
            except UnreachableError as exc:
                return None, f"unreachable at s = {s:.3f} ({exc.distance_m:.3f} m out of reach)"
        best = 0.0
        for gc in gcs:
            worst = math.inf
            for T in rel:
                worst = min(worst, float(model.robot.joint_limit_intervals(T, gc).measure()))
                if worst <= best:
                    break
            best = max(best, worst)
        if best <= 0.0:
            return None, "joint limits: every configuration leaves a joint limit on the path"
        rank = min(rank, best)
    return rank, ""


# ------------------------------------------------------------------------------ workers
_SCENE: list[Any] = []


def dump_scene(scene: Scene) -> bytes:
    """The scene pickled for the workers (a path is sent as its type and parameters: a
    `PathSpec` holds a read-only mapping, which pickle refuses)."""
    import copyreg
    import io
    import pickle

    from planner.planning.paths.spec import PathSpec

    def reduce_path(spec: PathSpec) -> tuple[Any, ...]:
        return PathSpec, (spec.type, dict(spec.params))

    buf = io.BytesIO()
    pickler = pickle.Pickler(buf, protocol=pickle.HIGHEST_PROTOCOL)
    pickler.dispatch_table = {**copyreg.dispatch_table, PathSpec: reduce_path}
    pickler.dump(scene)
    return buf.getvalue()


def init_placement_worker(scene: bytes) -> None:
    """Worker initialiser: the heavy imports once (`batch_jobs.init_worker`), the scene kept.

    Args:
        scene: the scene as `dump_scene` gives it.
    """
    import pickle

    from planner.app.batch.jobs import init_worker

    init_worker()
    _SCENE[:] = [pickle.loads(scene)]


def evaluate_base(item: tuple[int, tuple[float, ...]]) -> dict[str, Any]:
    """Plan the worker's scene from one base; its exact margin optimum, or why there is none.

    Args:
        item: (index, the 16 entries of the (4, 4) base pose in the world frame, row-major).

    Returns:
        ``{"index", "value" (float or None), "reason" (str), "time_s"}``.
    """
    from planner.app.pipeline import plan_scene

    index, flat = item
    if not _SCENE:
        raise PlannerError("evaluate_base: the worker was not initialised with a scene")
    scene = _with_base(_SCENE[0], np.asarray(flat, dtype=float).reshape(4, 4))
    t0 = time.perf_counter()
    value: float | None = None
    reason = ""
    try:
        result = plan_scene(scene, plots=False, view=False, bag=False)
        opt = result.objective.get("optimum")
        if opt is None:
            reason = "the margin optimum is not finite"
        else:
            value = float(opt)
    except NoPlanError as exc:
        reason = _first(exc)
    except InternalError:  # a bug (a failed final check): the candidate is "failed", not "no plan"
        raise
    except PlannerError as exc:  # the base inside an obstacle, a start in collision, ...
        reason = _first(exc)
    return {"index": index, "value": value, "reason": reason,
            "time_s": time.perf_counter() - t0}  # fmt: skip


def _first(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


# ------------------------------------------------------------------------------ the search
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
    from planner.app.batch.runner import default_workers, run_items
    from planner.app.pipeline import with_objective_type

    spec = scene.placement
    if spec is None:
        raise SceneError("`place` needs a placement region: placement: {x: [lo, hi], y: "
                         "[lo, hi], yaw: [lo, hi]}", "placement")  # fmt: skip
    out = _prepare(Path(out_dir)) if out_dir is not None else None
    t_start = time.perf_counter()
    model = _rank_model(scene)
    eval_scene = with_objective_type(scene, "margin")
    executor = (
        f"ray {ray_address}" if ray_address else f"local {workers or default_workers()} workers"
    )

    # 1. the coarse grid, ranked cheaply
    xs, ys, yaws = spec.axes()
    grid = [(float(x), float(y), float(w)) for x in xs for y in ys for w in yaws]
    candidates: list[Candidate] = []
    ranked: list[tuple[float, int, tuple[float, float, float]]] = []
    for i, (x, y, w) in enumerate(grid):
        rank, why = rank_base(model, base_pose(scene, x, y, w))
        if rank is None:
            candidates.append(Candidate(x, y, w, "coarse", "pruned", reason=why))
        else:
            ranked.append((rank, i, (x, y, w)))
        if progress is not None and (i % 64 == 0 or i == len(grid) - 1):
            progress(f"rank {i + 1}/{len(grid)}", (i + 1) / len(grid))
    ranked.sort(key=lambda r: (-r[0], r[1]))
    t_rank = time.perf_counter() - t_start
    log.info("placement: %d coarse cells, %d pruned", len(grid), len(grid) - len(ranked))

    # 2. the best cells planned exactly, then refined around the best exact bases
    seen = {_key(c.x, c.y, c.yaw, spec) for c in candidates}
    t_eval = 0.0

    def evaluate(batch: Sequence[tuple[tuple[float, float, float], float]], stage: str) -> None:
        nonlocal t_eval
        items = [(k, tuple(base_pose(scene, *p).ravel())) for k, (p, _) in enumerate(batch)]
        done = [0]

        def on_done(_: Any) -> None:
            done[0] += 1
            if progress is not None:
                progress(f"{stage} {done[0]}/{len(items)}", done[0] / len(items))

        t0 = time.perf_counter()
        outcomes = run_items(evaluate_base, items, workers=workers, ray_address=ray_address,
                             initializer=init_placement_worker, initargs=(dump_scene(eval_scene),),
                             on_done=on_done)  # fmt: skip
        t_eval += time.perf_counter() - t0
        for (p, rank), o in zip(batch, outcomes, strict=True):
            if o.error is not None:
                candidates.append(Candidate(*p, stage, "failed", reason=o.error, rank=rank))
            elif o.value["value"] is None:
                candidates.append(Candidate(*p, stage, "no plan", reason=o.value["reason"],
                                            rank=rank, time_s=o.value["time_s"]))  # fmt: skip
            else:
                candidates.append(Candidate(*p, stage, "value", value=o.value["value"],
                                            rank=rank, time_s=o.value["time_s"]))  # fmt: skip

    # batches of `evaluate` cells (then twice as many, ...), distinct (x, y) first, until one
    # has a value: every cell not pruned is planned before "no base" is said
    todo = [(p, r) for r, _, p in ranked]
    size = spec.evaluate
    while todo and not any(c.value is not None for c in candidates):
        batch, todo = _diverse(todo, size)
        seen.update(_key(*p, spec) for p, _ in batch)
        evaluate(batch, "coarse")
        size *= 2  # each further batch twice as large: few pool starts for a region that fails
    for r in range(1, spec.refine + 1):
        centres = _centres(candidates)
        batch = []
        for c in centres:
            for p in _neighbours(c, spec.xy_step / 2**r, spec.yaw_step / 2**r, spec):
                k = _key(*p, spec)
                if k in seen:
                    continue
                seen.add(k)
                rank, why = rank_base(model, base_pose(scene, *p))
                if rank is None:
                    candidates.append(Candidate(*p, f"refine {r}", "pruned", reason=why))
                else:
                    batch.append((p, rank))
        if batch:
            evaluate(batch, f"refine {r}")

    valued = [c for c in candidates if c.value is not None]
    objective = {"maximised": "margin", "scene": scene.planner.objective[0],
                 "joint_scale": scene.planner.objective[1],
                 "clearance_scale": scene.planner.objective[2]}  # fmt: skip
    times = {"rank": t_rank, "evaluate": t_eval}
    if not valued:
        times["total"] = time.perf_counter() - t_start
        message = _no_base_message(candidates, len(grid))
        if out is not None:
            payload = _summary(scene, candidates, len(grid), times, executor, objective, None, None)
            payload["reason"] = message
            _write_placement(out, payload, scene, None, candidates, plots)
        raise NoPlanError(message, reason="no base in the placement region")
    best = max(valued, key=lambda c: c.value)  # type: ignore[arg-type,return-value]
    base = base_pose(scene, best.x, best.y, best.yaw)
    chosen = _with_base(scene, base)
    times["total"] = time.perf_counter() - t_start
    result = PlacementResult(chosen, base, best, tuple(candidates), len(grid), times, executor,
                             None, objective)  # fmt: skip
    if out is not None:
        _write_placement(out, result.summary(), scene, result, candidates, plots)
    if plan or out is not None:
        from planner.app.plan_folder import FolderOptions, plan_into_folder

        t0 = time.perf_counter()
        planned = plan_into_folder(chosen, out, FolderOptions(plots, view, None, None, bag))
        times["plan"] = time.perf_counter() - t0
        times["total"] = time.perf_counter() - t_start
        result = dataclasses.replace(result, plan=planned, times_s=times)
        if out is not None:  # with the final times
            _write_json(out / "placement.json", result.summary())
    return result


def _centres(candidates: Sequence[Candidate]) -> list[Candidate]:
    """The `REFINE_CENTRES` best exact candidates of distinct (x, y) (best first)."""
    out: list[Candidate] = []
    for c in sorted((c for c in candidates if c.value is not None), key=lambda c: -c.value):  # type: ignore[arg-type,operator]
        if all((round(c.x, 9), round(c.y, 9)) != (round(o.x, 9), round(o.y, 9)) for o in out):
            out.append(c)
        if len(out) == REFINE_CENTRES:
            break
    return out


def _diverse(
    ranked: list[tuple[tuple[float, float, float], float]], n: int
) -> tuple[
    list[tuple[tuple[float, float, float], float]], list[tuple[tuple[float, float, float], float]]
]:
    """The first `n` of the ranked cells, the best of each distinct (x, y) first (turning an
    iiwa about its first joint's axis changes only q1, so cells differing in yaw alone mostly
    rank alike), and the rest in rank order."""
    picked: set[int] = set()
    xy: set[tuple[float, float]] = set()
    for i, ((x, y, _), _) in enumerate(ranked):
        if len(picked) == n:
            break
        if (round(x, 9), round(y, 9)) not in xy:
            xy.add((round(x, 9), round(y, 9)))
            picked.add(i)
    for i in range(len(ranked)):
        if len(picked) == n:
            break
        picked.add(i)
    batch = [ranked[i] for i in sorted(picked)]
    return batch, [r for i, r in enumerate(ranked) if i not in picked]


def _key(x: float, y: float, yaw: float, spec: PlacementSpec) -> tuple[float, float, float]:
    if spec.full_turn:
        yaw = spec.yaw[0] + (yaw - spec.yaw[0]) % (2 * math.pi)
    return (round(x, 9), round(y, 9), round(yaw, 9))


def _neighbours(
    c: Candidate, dxy: float, dyaw: float, spec: PlacementSpec
) -> list[tuple[float, float, float]]:
    """The 8 neighbours in (x, y) and the 2 in yaw of a candidate, inside the region."""
    out = []
    steps = [(i, j, 0) for i in (-1, 0, 1) for j in (-1, 0, 1) if (i, j) != (0, 0)]
    for i, j, k in [*steps, (0, 0, -1), (0, 0, 1)]:
        x, y, w = c.x + i * dxy, c.y + j * dxy, c.yaw + k * dyaw
        if spec.full_turn:
            w = spec.yaw[0] + (w - spec.yaw[0]) % (2 * math.pi)
        tol = 1e-12
        inside = (spec.x[0] - tol <= x <= spec.x[1] + tol and spec.y[0] - tol <= y <= spec.y[1]
                  + tol and spec.yaw[0] - tol <= w <= spec.yaw[1] + tol)  # fmt: skip
        if inside:
            out.append((x, y, w))
    return out


def _no_base_message(candidates: Sequence[Candidate], cells: int) -> str:
    reasons = Counter(_short(c.reason) for c in candidates)
    top = "; ".join(f"{n} x {why}" for why, n in reasons.most_common(3))
    planned = sum(c.status != "pruned" for c in candidates)
    return (f"placement: no base in the region gives a plan ({cells} coarse cells, the "
            f"{planned} not pruned planned exactly): {top or 'no candidate'}")  # fmt: skip


def _short(reason: str) -> str:
    """A reason without its detail (parentheses, where on the path), for counting: its first
    clause, e.g. ``no plan: no arm angle is feasible, closed by collision with wall``."""
    import re

    text = re.sub(r"\s*\([^()]*\)", "", reason)
    text = re.sub(r" at s = [-+0-9.e]+", "", text)
    return text.split(";")[0].strip()[:160]


# ------------------------------------------------------------------------------ outputs
def _prepare(out: Path) -> Path:
    from planner.app.outputs import prepare_out_dir

    folder = prepare_out_dir(out)
    for name in PLACEMENT_NAMES:
        p = folder / name
        if p.is_file() or p.is_symlink():
            p.unlink()
    return folder


def _summary(
    scene: Scene,
    candidates: Sequence[Candidate],
    cells: int,
    times: dict[str, float],
    executor: str,
    objective: dict[str, Any],
    best: Candidate | None,
    base: FloatArray | None,
) -> dict[str, Any]:
    from planner.core.poses import matrix_to_rpy

    spec = scene.placement
    evaluated = [c for c in candidates if c.status != "pruned"]
    ev = times.get("evaluate", 0.0)
    d: dict[str, Any] = {"success": best is not None}
    if best is not None and base is not None:
        d["base"] = {
            "xyz": [round(float(v), 9) for v in base[:3, 3]],
            "rpy": [round(float(v), 9) for v in matrix_to_rpy(base[:3, :3])],
            "x": round(best.x, 9), "y": round(best.y, 9), "yaw": round(best.yaw, 9),
        }  # fmt: skip
        d["value"] = best.value
    d["objective"] = objective
    if spec is not None:
        d["region"] = {"x": list(spec.x), "y": list(spec.y), "yaw": list(spec.yaw),
                       "resolution": {"xy": spec.xy_step, "yaw": spec.yaw_step},
                       "evaluate": spec.evaluate, "refine": spec.refine}  # fmt: skip
    d["executor"] = executor
    d["counts"] = {
        "coarse_cells": cells,
        "pruned": sum(c.status == "pruned" for c in candidates),
        "planned": len(evaluated),
        "with_value": sum(c.value is not None for c in candidates),
    }
    d["times_s"] = {k: round(v, 3) for k, v in times.items()}
    d["candidates_per_s"] = round(len(evaluated) / ev, 3) if ev > 0 else None
    d["candidates"] = [c.to_dict() for c in candidates]
    return d


def _write_json(path: Path, payload: dict[str, Any]) -> None:
    import json
    import os

    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(payload, indent=2) + "\n")
    os.replace(tmp, path)


def _write_placement(
    out: Path,
    payload: dict[str, Any],
    scene: Scene,
    result: PlacementResult | None,
    candidates: Sequence[Candidate],
    plots: bool,
) -> None:
    _write_json(out / "placement.json", payload)
    if plots:
        from planner.app.placement.plot import plot_placement

        chosen = None if result is None else result.candidate
        plot_placement(scene, candidates, chosen, out / "placement.png")
    if result is not None:
        from planner.app.placement.scene import write_placed_scene

        write_placed_scene(scene, result.base, out / "scene.yaml")
