"""The mplib methods of the benchmark, and the project's checks of every result they return.

``mplib`` (reach tasks): ``Planner.plan_pose`` from the task's start configuration to the goal
pose: mplib's numerical IK (20 attempts, the first from the start), OMPL RRTConnect with the
suite's time limit and range, mplib's simplification and toppra.

``mplib-screw`` (path tasks): ``Planner.plan_screw``, mplib's Cartesian motion (pseudo-inverse
Jacobian steps of ``qpos_step`` rad along the screw to a goal pose, collision-checked each
step, no redundancy resolution), chained through poses of the path: a screw to a pose whose
orientation differs is a helix, not the path's line, so one screw per path would leave the path
by up to 10 cm (free_line); `screw_goals` cuts the path into the fewest equal steps of s with at
most ``step_m`` of tool travel and ``step_rad`` of tool rotation each. The start configuration
is chosen at the path's first pose the way the project chooses one (`reach_goal`: the widest
feasible arc's midpoint in the first configuration that has one), or is the task's start.

Both plan among the scene's obstacles grown by the margin (`bench.mplib_shapes`: mplib has no
clearance margin). Nothing mplib returns counts until the project has checked it
(`reach_outcome`, `screw_outcome`): the path must start at the start configuration and stay in
the joint limits; a screw path must keep the tool on the path (within ``tol_m`` / ``tol_rad``
at every mplib waypoint, in order, ending at the path's end). It is then timed by the project's
toppra like every other method's path, and `bench.metrics.measure` checks every control step
(limits, velocity, acceleration, clearance by coal with the true margin, self-collision, a
reach ending at the goal).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from bench.context import DENSIFY_STEP, Outcome, TaskContext, time_joint_path
from bench.mplib_shapes import grown_shapes
from bench.suite import Suite, suite_error
from planner.errors import NoPlanError, PlannerError

if TYPE_CHECKING:
    from bench.mplib_peer import MplibPeer

__all__ = [
    "MPLIB_RUNNERS",
    "SCREW",
    "ScrewSettings",
    "reach_outcome",
    "run_mplib",
    "run_mplib_screw",
    "scene_request",
    "screw_goals",
    "screw_outcome",
]

FloatArray = NDArray[np.float64]

#: Default mplib range [rad] when the suite leaves OMPL's range unset (mplib's own default).
MPLIB_DEFAULT_RANGE = 0.1


@dataclass(frozen=True)
class ScrewSettings:
    """How ``mplib-screw`` follows a path, and how close its tool must stay.

    Attributes:
        step_m: largest tool travel between two screw goals [m].
        step_rad: largest tool rotation between two screw goals [rad].
        qpos_step: plan_screw's joint step [rad] (mplib's default 0.1 drifts 1.2-1.6 mm off
            the line on free_line and fig27_line, more than tol_m).
        tol_m: largest tool distance from the path at an mplib waypoint [m] (mplib's own IK
            accepts 1e-3 in position + quaternion distance).
        tol_rad: largest tool rotation from the path's at an mplib waypoint [rad].
    """

    step_m: float = 0.05
    step_rad: float = 0.1
    qpos_step: float = 0.02
    tol_m: float = 1e-3
    tol_rad: float = 1e-2


SCREW = ScrewSettings()

#: Samples of s used to measure the path's travel and rotation (`screw_goals`).
_PATH_SAMPLES = 2001


def scene_request(ctx: TaskContext) -> dict[str, Any]:
    """The ``scene`` request of a task: the robot files, its base, grown obstacles, limits."""
    robot = ctx.robot
    urdf = robot.urdf_path
    srdf = urdf.with_suffix(".srdf")
    return {
        "key": ctx.task.name,
        "urdf": str(urdf),
        "srdf": str(srdf) if srdf.is_file() else None,
        "move_group": robot.tip_frame,
        "base": np.asarray(robot.base, dtype=float).tolist(),
        "shapes": grown_shapes(ctx.scene.obstacles, ctx.collision.margin),
        "vel": np.asarray(ctx.vel, dtype=float).tolist(),
        "acc": np.asarray(ctx.acc, dtype=float).tolist(),
    }


def _with_scene(ctx: TaskContext) -> MplibPeer:
    from bench.mplib_peer import peer

    p = peer()
    if ctx.task.name not in p.scenes:
        p.request("scene", **scene_request(ctx))
        p.scenes.add(ctx.task.name)
    return p


def _path_array(answer: dict[str, Any]) -> FloatArray | None:
    try:
        q = np.asarray(answer.get("path"), dtype=float)
    except (TypeError, ValueError):
        return None
    if q.ndim != 2 or q.shape[0] < 1 or q.shape[1] != 7 or not np.all(np.isfinite(q)):
        return None
    return q


def common_checks(ctx: TaskContext, q: FloatArray | None, q_start: FloatArray) -> str:
    """ "" if the joint path starts at q_start and stays in the limits, else why not."""
    if q is None:
        return "mplib result: the path is not an (M, 7) array of finite joint angles"
    if np.max(np.abs(q[0] - q_start)) > 1e-6:
        return "mplib result: the path does not start at the start configuration"
    lo, hi = ctx.robot.lower, ctx.robot.upper
    bad = np.flatnonzero(np.any((q < lo - 1e-9) | (q > hi + 1e-9), axis=1))
    if bad.size:
        k = int(bad[0])
        return f"mplib result: waypoint {k} of {q.shape[0]} is outside the joint limits"
    return ""


def _outcome(answer: dict[str, Any]) -> Outcome:
    ik = int(answer.get("ik_solves", 0))
    checks = int(answer.get("collision_checks", 0))
    return Outcome(
        False, time_s=float(answer.get("time_s", 0.0)), ik_solves=ik, collision_checks=checks
    )


def reach_outcome(ctx: TaskContext, answer: dict[str, Any]) -> Outcome:
    """The project's reading of a ``plan_pose`` answer: checked, densified and timed.

    The goal pose, the clearance with the true margin and the dynamic limits are checked
    afterwards by `bench.metrics.measure`, as for every reach method.
    """
    if ctx.q_start is None or ctx.goal is None:
        raise suite_error(f"task {ctx.task.name}", "mplib needs a reach task (start and goal)")
    out = _outcome(answer)
    out.goal_adjustments = out.ik_solves + out.collision_checks
    if not answer.get("success"):
        out.reason = f"mplib: {answer.get('status', 'no status')}"
        return out
    q = _path_array(answer)
    out.reason = common_checks(ctx, q, ctx.q_start)
    if out.reason or q is None:
        return out
    out.waypoints = int(q.shape[0])
    if q.shape[0] < 2 or not np.any(np.abs(np.diff(q, axis=0)) > 0.0):
        out.reason = "mplib result: the path does not move"
        return out
    from planner.planning.motion.joint_motion import densify_joint_path

    try:
        s, qd = densify_joint_path(q, DENSIFY_STEP)
        out.traj = time_joint_path(ctx, s, qd)
    except (NoPlanError, PlannerError) as exc:
        out.reason = f"timing: {exc}"
        return out
    out.success, out.fraction = True, 1.0
    return out


def screw_goals(path: Any, settings: ScrewSettings = SCREW) -> FloatArray:
    """Path parameters of the screw goals: the fewest equal steps of s within the step limits.

    Returns:
        (n + 1,) s values from 0 to 1 (the start and the n goals).
    """
    from planner.core.poses import pose_error

    s = np.linspace(0.0, 1.0, _PATH_SAMPLES)
    T = path.pose(s)
    dp, dr = pose_error(T[1:], T[:-1])
    travel = np.concatenate([[0.0], np.cumsum(dp)])
    turn = np.concatenate([[0.0], np.cumsum(dr)])
    n = max(1, math.ceil(max(travel[-1] / settings.step_m, turn[-1] / settings.step_rad)))
    while True:  # equal steps of s need not be equal steps of travel: grow n until they fit
        idx = np.round(np.linspace(0, _PATH_SAMPLES - 1, n + 1)).astype(int)
        if (
            np.max(np.diff(travel[idx])) <= settings.step_m
            and np.max(np.diff(turn[idx])) <= settings.step_rad
        ) or n >= _PATH_SAMPLES - 1:
            return s[idx]
        n += 1


def nearest_s(path: Any, T: FloatArray, a: float, b: float, settings: ScrewSettings) -> float:
    """The s in [a, b] where the path's pose is nearest T (errors scaled by the tolerances)."""
    from scipy.optimize import minimize_scalar

    from planner.core.poses import pose_error

    def cost(s: Any) -> Any:
        pe, re = pose_error(path.pose(np.atleast_1d(s)), np.broadcast_to(T, (np.size(s), 4, 4)))
        return pe / settings.tol_m + re / settings.tol_rad

    grid = np.linspace(a, b, 41)
    k = int(np.argmin(cost(grid)))
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
    if hi <= lo:
        return float(grid[k])
    res = minimize_scalar(lambda x: float(cost(x)[0]), bounds=(lo, hi), method="bounded")
    return float(res.x) if res.fun <= cost(grid[k : k + 1])[0] else float(grid[k])


def _why_screw_stopped(ctx: TaskContext, answer: dict[str, Any]) -> str:
    """ " (in collision: pairs; true clearance d mm)", or the joint limits / a stalled step."""
    blocked = [str(b) for b in answer.get("blocked_by") or []]
    try:
        q = np.asarray(answer.get("q_fail"), dtype=float).reshape(7)
    except (TypeError, ValueError):
        return f" (in collision: {', '.join(blocked)})" if blocked else ""
    if not np.all(np.isfinite(q)):
        return ""
    if blocked:
        c = ctx.collision.clearance_q(q[None])
        d = float(np.min(c.obstacle_distance)) if len(c.distance) else float("inf")
        return f" (in collision: {', '.join(blocked)}; coal clearance there {1e3 * d:.1f} mm)"
    lo, hi = ctx.robot.lower, ctx.robot.upper
    if np.any(q < lo - 1e-3) or np.any(q > hi + 1e-3):
        return " (a joint beyond its limit)"
    return " (no collision, in the limits: mplib stops when a step moves the tool by < 1e-4)"


def screw_outcome(
    ctx: TaskContext,
    answer: dict[str, Any],
    q_start: FloatArray,
    goals_s: FloatArray,
    settings: ScrewSettings = SCREW,
) -> Outcome:
    """The project's reading of a ``plan_screw`` answer: tool on the path, then timed.

    Each mplib waypoint of the call toward goal k gets the s in [s_(k-1), s_k] nearest its tool
    pose; the tool must be within the tolerances there, and the last waypoint within them of
    the path's end. The waypoints are timed along those s by the project's toppra; `measure`
    then checks every control step as for the other path followers.
    """
    out = _outcome(answer)
    n_goals = len(goals_s) - 1
    out.fraction = float(goals_s[min(int(answer.get("reached", 0)), n_goals)])
    if not answer.get("success"):
        k = int(answer.get("reached", 0))
        out.reason = (
            f"mplib: {answer.get('status', 'no status')} on the screw toward s = "
            f"{goals_s[min(k + 1, n_goals)]:.3f}" + _why_screw_stopped(ctx, answer)
        )
        return out
    q = _path_array(answer)
    out.reason = common_checks(ctx, q, q_start)
    if out.reason or q is None:
        return out
    out.waypoints = int(q.shape[0])
    segments = [int(v) for v in answer.get("segments", [])]
    if len(segments) != n_goals or sum(segments) != q.shape[0] - 1 or min(segments) < 1:
        out.reason = "mplib result: the screw segments do not match the goals and the path"
        return out
    fk = ctx.robot.fk_batch(q)
    s = np.zeros(q.shape[0])
    i = 1
    for k, m in enumerate(segments):
        for _ in range(m):
            s[i] = nearest_s(ctx.path, fk[i], float(goals_s[k]), float(goals_s[k + 1]), settings)
            i += 1
    return judge_on_path(ctx, out, q, s, "mplib", settings)


def judge_on_path(
    ctx: TaskContext, out: Outcome, q: FloatArray, s: FloatArray, label: str,
    settings: ScrewSettings = SCREW,
) -> Outcome:  # fmt: skip
    """A peer's joint path `q` (M, 7) read at path parameters `s` (M,): the tool within the
    tolerances at every waypoint (the last against the path's end), moving forward, then
    timed by the project's toppra (`out` filled in: reason, or success and its trajectory)."""
    from planner.core.poses import pose_error

    s[-1] = 1.0  # the last waypoint is judged against the path's end
    pe, re = pose_error(ctx.robot.fk_batch(q), ctx.path.pose(s))
    off = np.flatnonzero((pe > settings.tol_m) | (re > settings.tol_rad))
    if off.size:
        k = int(off[0])
        out.reason = (
            f"{label} result: the tool is {1e3 * pe[k]:.2f} mm / {re[k]:.4f} rad off the path at "
            f"waypoint {k} of {q.shape[0]} (s = {s[k]:.3f}; tolerance {1e3 * settings.tol_m:g} "
            f"mm / {settings.tol_rad:g} rad)"
        )
        return out
    if np.any(np.diff(s) <= 0.0):
        out.reason = f"{label} result: the tool does not move forward along the path"
        return out
    try:
        out.traj = time_joint_path(ctx, s, q)
    except (NoPlanError, PlannerError) as exc:
        out.reason = f"timing: {exc}"
        return out
    out.success, out.fraction = True, 1.0
    return out


_SCREW_STARTS: dict[str, tuple[FloatArray | None, str]] = {}


def screw_start(ctx: TaskContext) -> tuple[FloatArray | None, str]:
    """The start configuration at the path's first pose (cached per task), or why there is none."""
    if ctx.task.name in _SCREW_STARTS:
        return _SCREW_STARTS[ctx.task.name]
    if ctx.q_start is not None:
        found: tuple[FloatArray | None, str] = (np.asarray(ctx.q_start, dtype=float), "")
    else:
        from planner.planning.motion.reach import reach_goal
        from planner.robot.ik import GC

        gc = ctx.scene.task.gc if ctx.scene.task is not None else None
        gcs = (GC.coerce(gc),) if gc is not None else None
        T0 = ctx.path.pose(np.array([0.0]))[0]
        try:
            found = (np.asarray(reach_goal(ctx.robot, ctx.collision, T0, gcs=gcs).q), "")
        except NoPlanError as exc:
            found = (None, f"start: {exc}")
    _SCREW_STARTS[ctx.task.name] = found
    return found


def run_mplib(ctx: TaskContext, suite: Suite, seed: int) -> Outcome:
    """mplib's plan_pose from the task's start to its goal pose (see the module docstring)."""
    if ctx.q_start is None or ctx.goal is None:
        raise suite_error(f"task {ctx.task.name}", "mplib needs a reach task (start and goal)")
    p = _with_scene(ctx)
    rng = suite.baselines.ompl_range
    answer = p.request(
        "plan_pose",
        key=ctx.task.name,
        q_start=np.asarray(ctx.q_start, dtype=float).tolist(),
        goal=np.asarray(ctx.goal, dtype=float).tolist(),
        seed=int(seed),
        time_limit=float(suite.time_limit),
        rrt_range=float(rng) if rng is not None else MPLIB_DEFAULT_RANGE,
    )
    return reach_outcome(ctx, answer)


def run_mplib_screw(ctx: TaskContext, suite: Suite, seed: int) -> Outcome:
    """mplib's plan_screw chained along the task's path (see the module docstring)."""
    if ctx.path is None:
        raise suite_error(f"task {ctx.task.name}", "mplib-screw needs a path task")
    q_start, why = screw_start(ctx)
    if q_start is None:
        return Outcome(False, reason=why)
    goals_s = screw_goals(ctx.path)
    p = _with_scene(ctx)
    answer = p.request(
        "plan_screw",
        key=ctx.task.name,
        q_start=q_start.tolist(),
        goals=[T.tolist() for T in ctx.path.pose(goals_s[1:])],
        seed=int(seed),
        qpos_step=SCREW.qpos_step,
    )
    return screw_outcome(ctx, answer, q_start, goals_s)


MPLIB_RUNNERS = {"mplib": run_mplib, "mplib-screw": run_mplib_screw}
