"""The plan job: scene -> feasibility maps -> OMPL search over (s, Ψ) -> joint path -> toppra."""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planner.app.outputs import write_outputs
from planner.app.scene import Scene
from planner.errors import SceneError
from planner.planning.feasibility import FeasibilityMap, Progress
from planner.planning.follow import JOINT_PATH_DS, MAX_JOINT_STEP, follow_path, objective_json
from planner.planning.objective import Objective
from planner.planning.paths import CartesianPath
from planner.planning.search_types import SearchSettings
from planner.planning.verify import verify_trajectory
from planner.robot.ik import GC
from planner.robot.model import Robot, load_robot

log = logging.getLogger(__name__)

__all__ = [
    "JOINT_PATH_DS",
    "MAX_JOINT_STEP",
    "PlanResult",
    "plan_scene",
    "robot_for_scene",
    "verify_trajectory",
    "write_outputs",
]


@dataclass(frozen=True, eq=False)
class PlanResult:
    """What `plan_scene` produced.

    Attributes:
        gc: the configuration that worked.
        trajectory: the timed trajectory (planner.planning.timing.Trajectory).
        psi_path: Ψ(s) found by the search (planner.planning.search.PsiPath).
        fmap: the feasibility map of that configuration.
        maps: maps built for every configuration tried.
        tried: {gc: outcome} for each configuration considered.
        stage_times: seconds per stage: map, search, timing (and check).
        min_clearance_m: smallest clearance over the control steps [m].
        max_path_error: (position [m], rotation [rad]) of the tool against the path.
        files: written files by kind.
    """

    scene: Scene
    robot: Robot
    gc: GC
    trajectory: Any
    psi_path: Any
    fmap: FeasibilityMap
    maps: dict[GC, FeasibilityMap]
    tried: dict[GC, str]
    stage_times: dict[str, float]
    min_clearance_m: float
    max_path_error: tuple[float, float]
    files: dict[str, str] = field(default_factory=dict)
    objective: dict[str, Any] = field(default_factory=dict)
    margin_grid: Any = None

    @property
    def planning_time_s(self) -> float:
        """Map + search + timing [s] (imports, checks, plotting and file output excluded)."""
        return sum(self.stage_times[k] for k in ("map", "search", "timing"))

    def psi_wrapped(self) -> NDArray[np.float64]:
        """Ψ at each control step, wrapped to [-pi, pi)."""
        psi = self.psi_path.psi_at(self.trajectory.s)
        return (psi + np.pi) % (2 * np.pi) - np.pi

    def summary(self) -> dict[str, Any]:
        """The `plan` JSON of DESIGN.md, plus stage times and what was tried."""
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
            "planner": self.psi_path.planner_name,
            "objective": self.objective,
        }

    def report(self) -> str:
        """A few lines for a person."""
        t = self.stage_times
        lines = [
            f"plan found with gc {tuple(self.gc)} ({self.psi_path.planner_name})",
            f"  planning time {self.planning_time_s:.3f} s (map {t['map']:.3f}, search "
            f"{t['search']:.3f}, timing {t['timing']:.3f})",
            f"  trajectory {self.trajectory.duration:.3f} s, {self.trajectory.t.size} samples at "
            f"{1.0 / self.trajectory.dt:.0f} Hz",
            f"  min clearance {self.min_clearance_m * 1000:.1f} mm, tool on path within "
            f"{self.max_path_error[0] * 1000:.4f} mm / {self.max_path_error[1]:.2e} rad",
        ]
        for g, why in self.tried.items():
            if g != self.gc:
                lines.append(f"  gc {tuple(g)}: {why}")
        for kind, path in self.files.items():
            lines.append(f"  {kind}: {path}")
        return "\n".join(lines)


def robot_for_scene(scene: Scene) -> Robot:
    """Load the scene's robot, placed at its base."""
    return load_robot(scene.robot.urdf, tip=scene.robot.tip, base=scene.robot.base)


def plan_scene(
    scene: Scene,
    *,
    out_dir: Path | None = None,
    plots: bool = True,
    progress: Progress | None = None,
    robot: Robot | None = None,
    collision: Any = None,
    seed: int | None = None,
) -> PlanResult:
    """Plan the scene's path task and time it.

    Args:
        scene: a loaded scene with a `task.path`.
        out_dir: if given, write trajectory.csv, summary.json and plots there.
        plots: write PNG plots (with out_dir).
        progress: callback (stage label, fraction) for long stages.
        robot, collision: reuse already built models (benchmarks).
        seed: override the scene's planner seed.

    Raises:
        NoPlanError: no configuration can follow the path (names s, pose and reason), or the
            search found nothing in the time limit.
    """
    import toppra  # noqa: F401  (imported here so its import time is not counted as timing)

    from planner.planning.timing import time_parameterize
    from planner.sets.collision import CollisionModel

    if scene.task is None or scene.task.path is None:
        raise SceneError("a path task is required for `plan` (task.path)", field="task.path")
    robot = robot or robot_for_scene(scene)
    collision = collision or CollisionModel.from_scene(scene, robot)
    path: CartesianPath = scene.task.path.build()
    gcs = (GC.coerce(scene.task.gc),) if scene.task.gc is not None else GC.all()
    settings = SearchSettings(
        time_limit=scene.planner.time_limit,
        algorithm=scene.planner.algorithm,
        seed=scene.planner.seed if seed is None else seed,
        max_dpsi_ds=scene.planner.max_dpsi_ds,
        s_resolution=min(scene.planner.s_resolution, 0.01),
    )
    follow = follow_path(
        robot,
        collision,
        path,
        settings,
        gcs=gcs,
        start_psi=scene.task.start_psi,
        progress=progress,
        objective=Objective(*scene.planner.objective),
        joint_margin=scene.limits.joint_margin,
    )

    # toppra along the joint path from the exact IK.
    t0 = time.perf_counter()
    acc = np.asarray(scene.limits.acceleration, dtype=float)
    vel = robot.velocity_limits * scene.limits.velocity_scale
    traj = time_parameterize(
        follow.s,
        follow.q,
        vel,
        acc,
        control_rate=scene.limits.control_rate,
        pos_lower=robot.lower,
        pos_upper=robot.upper,
    )
    timing_time = time.perf_counter() - t0

    t0 = time.perf_counter()
    min_clear, path_err = verify_trajectory(robot, collision, path, traj, vel, acc)
    check_time = time.perf_counter() - t0
    g, fmap, psi_path, maps, tried = (
        follow.gc,
        follow.fmap,
        follow.psi_path,
        follow.maps,
        follow.tried,
    )
    map_time, search_time = follow.stage_times["map"], follow.stage_times["search"]
    result = PlanResult(
        scene=scene,
        robot=robot,
        gc=g,
        trajectory=traj,
        psi_path=psi_path,
        fmap=fmap,
        maps=maps,
        tried=tried,
        stage_times={
            "map": map_time,
            "search": search_time,
            "timing": timing_time,
            "check": check_time,
        },
        min_clearance_m=min_clear,
        max_path_error=path_err,
        objective=objective_json(follow),
        margin_grid=follow.margin_grid,
    )
    if out_dir is not None:
        write_outputs(result, Path(out_dir), plots=plots)
    return result
