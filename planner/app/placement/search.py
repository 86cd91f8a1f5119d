"""The placement search's state: the coarse grid ranked, batches planned exactly, refinement."""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

from planner.app.placement.grid import best_centres, cell_key, diverse_first, neighbours
from planner.app.placement.rank import base_pose, rank_base, rank_model
from planner.app.placement.result import Candidate
from planner.app.placement.workers import dump_scene, evaluate_base, init_placement_worker

if TYPE_CHECKING:
    from planner.app.scene import Scene

log = logging.getLogger(__name__)

#: A progress callback: (stage label, fraction done).
Progress = Callable[[str, float], None]
#: A cell (x [m], y [m], yaw [rad]) and its cheap rank [rad].
Ranked = tuple[tuple[float, float, float], float]


class PlacementSearch:
    """The candidates of one placement search, grown stage by stage (not thread-safe).

    Attributes:
        grid: the coarse cells (x, y, yaw) in grid order.
        candidates: every candidate evaluated exactly or pruned, in evaluation order.
        t_eval: seconds spent planning candidates exactly so far.
    """

    def __init__(self, scene: Scene, workers: int | None, ray_address: str | None,
                 progress: Progress | None) -> None:  # fmt: skip
        from planner.app.pipeline import with_objective_type

        if scene.placement is None:
            raise ValueError("PlacementSearch needs a scene with a placement region")
        self.scene, self.spec = scene, scene.placement
        self.workers, self.ray_address, self.progress = workers, ray_address, progress
        self.model = rank_model(scene)
        self.eval_scene = with_objective_type(scene, "margin")
        xs, ys, yaws = self.spec.axes()
        self.grid = [(float(x), float(y), float(w)) for x in xs for y in ys for w in yaws]
        self.candidates: list[Candidate] = []
        self.ranked: list[Ranked] = []
        self.seen: set[tuple[float, float, float]] = set()
        self.t_eval = 0.0

    def rank_coarse(self) -> None:
        """Rank every coarse cell cheaply; prune those the rank proves hopeless."""
        ranked: list[tuple[float, int, tuple[float, float, float]]] = []
        n = len(self.grid)
        for i, (x, y, w) in enumerate(self.grid):
            rank, why = rank_base(self.model, base_pose(self.scene, x, y, w))
            if rank is None:
                self.candidates.append(Candidate(x, y, w, "coarse", "pruned", reason=why))
            else:
                ranked.append((rank, i, (x, y, w)))
            if self.progress is not None and (i % 64 == 0 or i == n - 1):
                self.progress(f"rank {i + 1}/{n}", (i + 1) / n)
        ranked.sort(key=lambda r: (-r[0], r[1]))
        self.ranked = [(p, r) for r, _, p in ranked]
        self.seen = {cell_key(c.x, c.y, c.yaw, self.spec) for c in self.candidates}
        log.info("placement: %d coarse cells, %d pruned", n, n - len(ranked))

    def plan_coarse(self) -> None:
        """Plan batches of ``placement.evaluate`` cells (then twice as many, ...), distinct
        (x, y) first, until one has a value: every cell not pruned is planned before "no
        base" is said."""
        todo, size = list(self.ranked), self.spec.evaluate
        while todo and not any(c.value is not None for c in self.candidates):
            batch, todo = diverse_first(todo, size)
            self.seen.update(cell_key(*p, self.spec) for p, _ in batch)
            self.evaluate(batch, "coarse")
            size *= 2  # each further batch twice as large: few pool starts for a region that fails

    def refine(self) -> None:
        """``placement.refine`` rounds: plan the neighbours of the best exact bases, the
        steps halved each round."""
        spec = self.spec
        for r in range(1, spec.refine + 1):
            batch: list[Ranked] = []
            for c in best_centres(self.candidates):
                for p in neighbours(c, spec.xy_step / 2**r, spec.yaw_step / 2**r, spec):
                    k = cell_key(*p, spec)
                    if k in self.seen:
                        continue
                    self.seen.add(k)
                    rank, why = rank_base(self.model, base_pose(self.scene, *p))
                    if rank is None:
                        self.candidates.append(Candidate(*p, f"refine {r}", "pruned", reason=why))
                    else:
                        batch.append((p, rank))
            if batch:
                self.evaluate(batch, f"refine {r}")

    def evaluate(self, batch: Sequence[Ranked], stage: str) -> None:
        """Plan each cell of `batch` exactly on the workers; record its candidate."""
        from planner.app.batch.runner import run_items

        items = [(k, tuple(base_pose(self.scene, *p).ravel())) for k, (p, _) in enumerate(batch)]
        done = [0]

        def on_done(_: Any) -> None:
            done[0] += 1
            if self.progress is not None:
                self.progress(f"{stage} {done[0]}/{len(items)}", done[0] / len(items))

        t0 = time.perf_counter()
        outcomes = run_items(evaluate_base, items, workers=self.workers,
                             ray_address=self.ray_address, initializer=init_placement_worker,
                             initargs=(dump_scene(self.eval_scene),), on_done=on_done)  # fmt: skip
        self.t_eval += time.perf_counter() - t0
        for (p, rank), o in zip(batch, outcomes, strict=True):
            if o.error is not None:
                self.candidates.append(Candidate(*p, stage, "failed", reason=o.error, rank=rank))
            elif o.value["value"] is None:
                self.candidates.append(Candidate(*p, stage, "no plan", reason=o.value["reason"],
                                                 rank=rank, time_s=o.value["time_s"]))  # fmt: skip
            else:
                self.candidates.append(Candidate(*p, stage, "value", value=o.value["value"],
                                                 rank=rank, time_s=o.value["time_s"]))  # fmt: skip
