"""What `plan_scene` returns: `PlanResult`, its summary.json entry and its report."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planner.app.scene import Scene
from planner.app.scene.pointcloud import cloud_summary
from planner.planning.maps.feasibility import FeasibilityMap
from planner.planning.timing.jerk_profile import jerk_summary
from planner.robot.ik import GC
from planner.robot.model import Robot

__all__ = ["PLANNING_STAGES", "PlanResult"]

#: The stages whose times make up `PlanResult.planning_time_s`.
PLANNING_STAGES = ("map", "search", "goal", "motion", "timing")


@dataclass(frozen=True, eq=False)
class PlanResult:
    """What `plan_scene` produced.

    Attributes:
        gc: the configuration of the first path followed (of the final configuration when the
            task follows no path).
        trajectory: the timed trajectory of the whole task (planner.planning.timing.trajectory.
            Trajectory; for a task of one part, that part's own, with its spline and time law).
        psi_path: Ψ(s) of the first path followed (planner.planning.search.types.PsiPath),
            or None.
        fmap: the feasibility map of that path's configuration, or None.
        maps: maps built for every configuration tried on that path.
        tried: {gc: outcome} for each configuration considered on that path.
        stage_times: seconds per stage: map, search, goal, motion, timing, check.
        min_clearance_m: smallest clearance over the control steps [m].
        max_path_error: (position [m], rotation [rad]) of the tool against the paths.
        files: written files by kind.
        task: the planned task (planner.planning.task.plan.TaskPlan): segments and parts.
    """

    scene: Scene
    robot: Robot
    gc: GC
    trajectory: Any
    psi_path: Any
    fmap: FeasibilityMap | None
    maps: dict[GC, FeasibilityMap]
    tried: dict[GC, str]
    stage_times: dict[str, float]
    min_clearance_m: float
    max_path_error: tuple[float, float]
    files: dict[str, str] = field(default_factory=dict)
    task: Any = None
    objective: dict[str, Any] = field(default_factory=dict)
    margin_grid: Any = None

    @property
    def planning_time_s(self) -> float:
        """Map + search + goal + motion + timing [s] (imports, checks, plotting, files excluded)."""
        return sum(self.stage_times.get(k, 0.0) for k in PLANNING_STAGES)

    @property
    def segment(self) -> NDArray[np.int64]:
        """(N,) 0-based index of the task segment of each control step."""
        return np.asarray(self.task.segment)

    @property
    def segment_index(self) -> NDArray[np.int64]:
        """(N,) the same as `segment` (the name the 3-D view reads)."""
        return self.segment

    @property
    def planner_name(self) -> str:
        """The planner of the first path ((s, Ψ) search), else of the first free motion."""
        if self.psi_path is not None:
            return str(self.psi_path.planner_name)
        return str(self.task.pieces[0].algorithm)

    @property
    def segment_names(self) -> tuple[str, ...]:
        """The task segments' names, by index."""
        return tuple(self.task.segment_names)

    def segment_bounds(self) -> list[tuple[float, float]]:
        """(start, end) time [s] of each task segment (equal for a segment that does not move)."""
        t, seg = self.trajectory.t, self.segment
        out, t_end = [], 0.0
        for k in range(len(self.task.segments)):
            idx = np.flatnonzero(seg == k)
            if idx.size:
                # a segment starts where the previous sample (the last one's end) is
                start = float(t[idx[0] - 1]) if idx[0] > 0 else 0.0
                t_end = float(t[idx[-1]])
                out.append((start, t_end))
            else:
                out.append((t_end, t_end))
        return out

    def psi_wrapped(self) -> NDArray[np.float64]:
        """Ψ at each control step (the arm angle of q), wrapped to [-pi, pi)."""
        return np.asarray(self.task.psi)

    def segment_summaries(self) -> list[dict[str, Any]]:
        """One JSON entry per task segment (summary.json "segments")."""
        out = []
        for sp, (t0, t1) in zip(self.task.segments, self.segment_bounds(), strict=True):
            entry: dict[str, Any] = {
                "index": sp.index,
                "name": sp.name,
                "kind": sp.kind.value,
                "t_start_s": round(t0, 6),
                "t_end_s": round(t1, 6),
                "duration_s": round(t1 - t0, 6),
                "samples": int(np.count_nonzero(self.segment == sp.index)),
                "gc": list(sp.gc),
                "q_end": [float(v) for v in sp.q_end],
                "parts": [
                    {
                        "kind": p.kind,
                        "duration_s": round(float(p.trajectory.duration), 6),
                        "planner": p.algorithm,
                        "min_clearance_m": round(p.min_clearance_m, 6),
                    }
                    for p in sp.pieces
                ],
            }
            clear = [p.min_clearance_m for p in sp.pieces]
            entry["min_clearance_m"] = round(min(clear), 6) if clear else None
            paths = [p for p in sp.pieces if p.kind == "path"]
            if paths:
                entry["gc"] = list(paths[0].follow.gc)
                entry["max_path_error_m"] = max(p.path_error[0] for p in paths)
                entry["max_path_error_rad"] = max(p.path_error[1] for p in paths)
            if sp.kind.value == "goal":
                entry["goal_error_m"], entry["goal_error_rad"] = sp.goal_error
            out.append(entry)
        return out

    def summary(self) -> dict[str, Any]:
        """The `plan` JSON of docs/cli.md, plus stage times, what was tried and the segments."""
        return {
            "success": True,
            "gc": list(self.gc),
            "planning_time_s": round(self.planning_time_s, 6),
            "duration_s": round(float(self.trajectory.duration), 6),
            "min_clearance_m": round(self.min_clearance_m, 6),
            "files": dict(self.files),
            "stage_times_s": {k: round(v, 6) for k, v in self.stage_times.items()},
            "tried": {",".join(str(v) for v in g): why for g, why in self.tried.items()},
            "max_path_error_m": self.max_path_error[0],
            "max_path_error_rad": self.max_path_error[1],
            "control_rate_hz": 1.0 / self.trajectory.dt,
            "samples": int(self.trajectory.t.size),
            "time_scale": float(getattr(self.trajectory, "time_scale", 1.0)),
            **jerk_summary(self.trajectory, self.scene.limits.jerk, self.task.pieces),
            "planner": self.planner_name,
            "segments": self.segment_summaries(),
            "objective": self.objective,
            **({"point_clouds": c} if (c := cloud_summary(self.scene.obstacles)) else {}),
        }

    def report(self, *, verbose: bool = False) -> str:
        """A few lines for a person; ``verbose`` adds why each other configuration was not
        planned."""
        t = self.stage_times
        lines = [
            f"plan found with gc {tuple(self.gc)} ({self.planner_name})",
            f"  planning time {self.planning_time_s:.3f} s ("
            + ", ".join(f"{k} {t.get(k, 0.0):.3f}" for k in PLANNING_STAGES if t.get(k))
            + ")",
            f"  trajectory {self.trajectory.duration:.3f} s, {self.trajectory.t.size} samples at "
            f"{1.0 / self.trajectory.dt:.0f} Hz",
            f"  min clearance {self.min_clearance_m * 1000:.1f} mm"
            + (
                f", tool on path within {self.max_path_error[0] * 1000:.4f} mm / "
                f"{self.max_path_error[1]:.2e} rad"
                if self.psi_path is not None
                else ""
            ),
        ]
        goals = [sp.goal_error[0] for sp in self.task.segments if sp.kind.value == "goal"]
        if goals:
            lines.append(f"  tool at its goal(s) within {max(goals) * 1000:.4f} mm")
        if len(self.task.segments) > 1 or self.scene.task.start is not None:  # type: ignore[union-attr]
            for e, (t0, t1) in zip(self.task.segments, self.segment_bounds(), strict=True):
                lines.append(
                    f"  segment {e.index} ({e.name}, {e.kind.value}): {t0:.3f} - {t1:.3f} s"
                )
        for g, why in self.tried.items() if verbose else ():
            if g != self.gc:
                lines.append(f"  gc {tuple(g)}: {why}")
        for kind, path in self.files.items():
            lines.append(f"  {kind}: {path}")
        return "\n".join(lines)
