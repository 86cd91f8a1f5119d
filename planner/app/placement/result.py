"""The placement search's records: each candidate base considered and what the search found."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from planner.core.types import FloatArray

if TYPE_CHECKING:
    from planner.app.pipeline import PlanResult
    from planner.app.scene import Scene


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
        return placement_summary(self.scene, self.candidates, self.coarse_cells, self.times_s,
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


def placement_summary(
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
