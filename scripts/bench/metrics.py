"""Benchmark metrics: the results columns, the measurements of a trajectory, summaries."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from bench.context import Outcome, TaskContext
    from bench.suite import Suite


#: Columns of results.csv, in order (the test checks these).
COLUMNS: tuple[str, ...] = (
    "method",
    "task",
    "kind",
    "scene",
    "seed",
    "success",
    "reason",
    "planning_time_s",
    "adjustments",
    "goal_adjustments",
    "ik_solves",
    "set_computations",
    "collision_checks",
    "coal_queries",
    "joint_path_length_rad",
    "max_joint_step_rad",
    "tool_dev_mm",
    "tool_dev_rad",
    "min_clearance_mm",
    "min_self_distance_mm",
    "duration_s",
    "path_fraction",
    "waypoints",
)

#: Columns that are numbers in every row (failed runs included).
ALWAYS_NUMERIC = (
    "planning_time_s",
    "adjustments",
    "ik_solves",
    "set_computations",
    "collision_checks",
    "coal_queries",
    "path_fraction",
)

#: Columns that are numbers in every successful row.
SUCCESS_NUMERIC = (
    "joint_path_length_rad",
    "max_joint_step_rad",
    "tool_dev_mm",
    "tool_dev_rad",
    "min_clearance_mm",
    "min_self_distance_mm",
    "duration_s",
    "waypoints",
)

#: Samples of the joint path for the tool deviation and the joint path length.
DENSE_SAMPLES = 2001

#: Samples for the largest joint step (steps of 1 % of the path parameter).
STEP_SAMPLES = 101


class _KeepClearance:
    """Forwards to a collision model and keeps the result of its last `clearance_q` call."""

    def __init__(self, collision: Any) -> None:
        self.collision = collision
        self.last: Any = None

    def __getattr__(self, name: str) -> Any:
        return getattr(self.__dict__["collision"], name)

    def clearance_q(self, q: Any) -> Any:
        self.last = self.collision.clearance_q(q)
        return self.last


def measure(ctx: TaskContext, out: Outcome) -> dict[str, Any]:
    """The common metrics of a timed trajectory, after the package's trajectory check.

    Every control step is checked by `planner.planning.timing.verify.verify_trajectory` (joint
    position,
    velocity and acceleration limits; obstacle clearance >= the margin, self clearance >= the
    self margin, by coal), without a tool path: the 7-D path followers constrain the tool only
    at their waypoints, so their deviation from the path is a metric here, not a failure. A
    reach motion must end on the goal pose (0.1 mm, 1e-3 rad). A failed check turns the run
    into a failure with the check's message as the reason.

    Returns:
        The `SUCCESS_NUMERIC` columns (None where there is no trajectory or it failed).
    """
    from planner.core.poses import pose_error
    from planner.errors import PlannerError
    from planner.planning.timing.verify import verify_trajectory

    row: dict[str, Any] = {k: None for k in SUCCESS_NUMERIC}
    traj = out.traj
    if traj is None:
        return row
    robot = ctx.robot
    kept = _KeepClearance(ctx.collision)
    try:
        min_clear, _ = verify_trajectory(robot, kept, None, traj, ctx.vel, ctx.acc)
    except PlannerError as exc:
        out.success, out.reason = False, str(exc)
        return row
    s_dense = np.linspace(float(traj.s[0]), float(traj.s[-1]), DENSE_SAMPLES)
    q_dense = np.asarray(traj.path(s_dense)) if traj.path is not None else traj.q
    q_steps = (
        np.asarray(traj.path(np.linspace(float(traj.s[0]), float(traj.s[-1]), STEP_SAMPLES)))
        if traj.path is not None
        else traj.q
    )
    if ctx.path is not None:
        pe, re = pose_error(robot.fk_batch(q_dense), ctx.path.pose(np.clip(s_dense, 0.0, 1.0)))
    else:
        pe, re = pose_error(robot.fk(traj.q[-1]), ctx.goal)
    row.update(
        joint_path_length_rad=float(np.sum(np.linalg.norm(np.diff(q_dense, axis=0), axis=1))),
        max_joint_step_rad=float(np.max(np.abs(np.diff(q_steps, axis=0)))),
        tool_dev_mm=1e3 * float(np.max(pe)),
        tool_dev_rad=float(np.max(re)),
        min_clearance_mm=1e3 * min_clear,
        min_self_distance_mm=1e3 * float(np.min(kept.last.self_distance)),
        duration_s=float(traj.duration),
        waypoints=out.waypoints,
    )
    if ctx.path is None and (row["tool_dev_mm"] > 0.1 or row["tool_dev_rad"] > 1e-3):
        out.success = False
        out.reason = "trajectory check: the motion does not end at the goal pose"
    return row


def values(rows: list[dict[str, Any]], key: str, success_only: bool = False) -> np.ndarray:
    vals = [r[key] for r in rows if r.get(key) is not None and (r["success"] or not success_only)]
    return np.asarray(vals, dtype=float)


def stat(v: np.ndarray, how: str, fmt: str = "{:.3g}") -> str:
    if v.size == 0:
        return "–"
    x = {"median": np.median, "p95": lambda a: np.percentile(a, 95), "max": np.max, "min": np.min}[
        how
    ](v)
    return fmt.format(float(x))


def summarize(rows: list[dict[str, Any]], suite: Suite) -> list[dict[str, Any]]:
    """One summary per task x method (the markdown table rows)."""
    out = []
    for t in suite.tasks:
        methods = suite.path_methods if t.kind == "path" else suite.reach_methods
        for m in methods:
            rs = [r for r in rows if r["task"] == t.name and r["method"] == m]
            if not rs:
                continue
            ok = sum(bool(r["success"]) for r in rs)
            reasons = sorted({r["reason"].split(":")[0] for r in rs if not r["success"]})
            out.append(
                {
                    "task": t.name,
                    "kind": t.kind,
                    "method": m,
                    "runs": len(rs),
                    "success": ok,
                    "time_median": stat(values(rs, "planning_time_s"), "median", "{:.3f}"),
                    "time_p95": stat(values(rs, "planning_time_s"), "p95", "{:.3f}"),
                    "adjustments": stat(values(rs, "adjustments"), "median", "{:.0f}"),
                    "goal_adjustments": stat(values(rs, "goal_adjustments"), "median", "{:.0f}"),
                    "coal_queries": stat(values(rs, "coal_queries"), "median", "{:.0f}"),
                    "length": stat(values(rs, "joint_path_length_rad", True), "median", "{:.2f}"),
                    "max_step": stat(values(rs, "max_joint_step_rad", True), "median", "{:.3f}"),
                    "tool_dev_mm": stat(values(rs, "tool_dev_mm", True), "max", "{:.3g}"),
                    "clearance_mm": stat(values(rs, "min_clearance_mm", True), "min", "{:.1f}"),
                    "duration": stat(values(rs, "duration_s", True), "median", "{:.2f}"),
                    "failures": ", ".join(reasons),
                }
            )
    return out
