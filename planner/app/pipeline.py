"""The plan job: scene -> feasibility maps -> OMPL search over (s, Ψ) -> joint path -> toppra."""

from __future__ import annotations

import csv
import json
import logging
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planner.app.scene import Scene
from planner.errors import NoPlanError, PlannerError, SceneError
from planner.planning.feasibility import (
    FeasibilityMap,
    Progress,
    build_feasibility_map,
    limits_only_screen,
)
from planner.planning.paths import CartesianPath
from planner.robot.ik import GC
from planner.robot.model import Robot, load_robot

log = logging.getLogger(__name__)


#: Joint-path sampling step in s before timing (the spline through these points is timed).
JOINT_PATH_DS = 0.002
#: Largest joint step [rad] allowed between consecutive joint-path samples (IK branch flips).
MAX_JOINT_STEP = 0.15
#: Tolerances of the final check of the sampled trajectory.
PATH_TOL_M, PATH_TOL_RAD, LIMIT_TOL_REL = 1e-4, 1e-3, 1e-6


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


def _fail_message(s: float, T: NDArray[np.float64], reason: str) -> str:
    p = T[:3, 3]
    return (
        f"no plan: the path cannot be followed at s = {s:.3f} (tool at x={p[0]:.3f} "
        f"y={p[1]:.3f} z={p[2]:.3f} m): {reason}"
    )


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

    from planner.planning.search import SearchSettings, search_psi
    from planner.planning.timing import check_continuity, time_parameterize
    from planner.sets.collision import CollisionModel

    if scene.task is None or scene.task.path is None:
        raise SceneError("a path task is required for `plan` (task.path)", field="task.path")
    robot = robot or robot_for_scene(scene)
    collision = collision or CollisionModel.from_scene(scene, robot)
    path: CartesianPath = scene.task.path.build()
    gcs = (GC.coerce(scene.task.gc),) if scene.task.gc is not None else GC.all()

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
    settings = SearchSettings(
        time_limit=scene.planner.time_limit,
        algorithm=scene.planner.algorithm,
        seed=scene.planner.seed if seed is None else seed,
        max_dpsi_ds=scene.planner.max_dpsi_ds,
        s_resolution=min(scene.planner.s_resolution, 0.01),
    )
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
            psi_path = search_psi(fmap, settings, start_psi=scene.task.start_psi)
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
            _fail_message(s_fail, path.pose(min(max(s_fail, 0.0), 1.0)), why),
            s=s_fail,
            reason=why,
        )
    g, fmap, psi_path = chosen

    # Joint path from the exact IK along the chosen Ψ(s), then toppra.
    t0 = time.perf_counter()
    n = max(int(np.ceil(1.0 / JOINT_PATH_DS)) + 1, 51)
    s_dense = np.linspace(0.0, 1.0, n)
    psi_dense = psi_path.psi_at(s_dense)
    q_dense = robot.ik_batch(path.pose(s_dense), psi_dense, g, on_unreachable="nan")
    if not np.all(np.isfinite(q_dense)):
        bad = float(s_dense[np.flatnonzero(~np.isfinite(q_dense).all(axis=1))[0]])
        raise NoPlanError(_fail_message(bad, path.pose(bad), "unreachable"), s=bad)
    check_continuity(s_dense, q_dense, MAX_JOINT_STEP)
    acc = np.asarray(scene.limits.acceleration, dtype=float)
    vel = robot.velocity_limits * scene.limits.velocity_scale
    traj = time_parameterize(
        s_dense,
        q_dense,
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
    )
    if out_dir is not None:
        write_outputs(result, Path(out_dir), plots=plots)
    return result


def verify_trajectory(
    robot: Robot,
    collision: Any,
    path: CartesianPath | None,
    traj: Any,
    vel: NDArray[np.float64],
    acc: NDArray[np.float64],
) -> tuple[float, tuple[float, float]]:
    """Check every control step: limits, tool on the path, clearance by coal.

    Returns:
        (min clearance [m], (max position error [m], max rotation error [rad])); without a
        path (a free motion) the tool is not checked and its errors are 0.

    Raises:
        PlannerError: a check fails (a bug somewhere upstream: the plan is not returned).
    """
    from planner.core.poses import pose_error

    q, dq, ddq = traj.q, traj.dq, traj.ddq
    tol_q = 1e-9
    if np.any(q < robot.lower - tol_q) or np.any(q > robot.upper + tol_q):
        raise PlannerError("trajectory check: a joint leaves its position limits")
    if np.any(np.abs(dq) > vel * (1 + LIMIT_TOL_REL)):
        raise PlannerError("trajectory check: a joint exceeds its velocity limit")
    if np.any(np.abs(ddq) > acc * (1 + LIMIT_TOL_REL)):
        raise PlannerError("trajectory check: a joint exceeds its acceleration limit")
    path_err = (0.0, 0.0)
    if path is not None:
        pe, re = pose_error(robot.fk_batch(q), path.pose(np.clip(traj.s, 0.0, 1.0)))
        path_err = (float(np.max(pe)), float(np.max(re)))
    if path_err[0] > PATH_TOL_M or path_err[1] > PATH_TOL_RAD:
        raise PlannerError(
            f"trajectory check: the tool leaves the path by {path_err[0]:.2e} m / "
            f"{path_err[1]:.2e} rad"
        )
    c = collision.clearance_q(q)
    min_clear = float(np.min(c.obstacle_distance)) if len(c.distance) else float("inf")
    low = (c.obstacle_distance < collision.margin - 1e-6) | (
        c.self_distance < collision.self_margin - 1e-6
    )
    if np.any(low):
        i = int(np.flatnonzero(low)[0])
        raise PlannerError(
            f"trajectory check: clearance {c.distance[i]:.4f} m below the margin at t = "
            f"{traj.t[i]:.3f} s ({c.pair[i][0]} / {c.pair[i][1]})"
        )
    return min_clear, path_err


def write_outputs(result: PlanResult, out: Path, *, plots: bool = True) -> None:
    """Write trajectory.csv, summary.json and the PNG plots into `out`."""
    out.mkdir(parents=True, exist_ok=True)
    traj = result.trajectory
    csv_path = out / "trajectory.csv"
    header = ["t", "s", "psi"]
    header += [f"q{i}" for i in range(1, 8)] + [f"dq{i}" for i in range(1, 8)]
    header += [f"ddq{i}" for i in range(1, 8)]
    psi = result.psi_wrapped()
    rows = np.column_stack([traj.t, traj.s, psi, traj.q, traj.dq, traj.ddq])
    with csv_path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows([[f"{v:.9g}" for v in row] for row in rows])
    result.files["trajectory"] = str(csv_path)
    if plots:
        from planner.app.plots import plot_feasibility_map, plot_joints

        fm = out / "feasibility_map.png"
        plot_feasibility_map(result.fmap, fm, psi_path=result.psi_path)
        result.files["feasibility_map"] = str(fm)
        jp = out / "joints.png"
        plot_joints(result.trajectory, result.robot, jp)
        result.files["joints"] = str(jp)
    summary_path = out / "summary.json"
    result.files["summary"] = str(summary_path)
    summary_path.write_text(json.dumps(result.summary(), indent=2) + "\n")
