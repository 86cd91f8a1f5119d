"""The compared methods: per-task models, one runner per method, one results row per job."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np

from bench.context import DENSIFY_STEP, Outcome, TaskContext, time_joint_path
from bench.counting import CountingCollision
from bench.metrics import SUCCESS_NUMERIC, measure
from bench.mplib_runners import MPLIB_RUNNERS
from bench.suite import Suite, TaskDef, suite_error
from planner.errors import PlannerError

_SUITE: list[Suite] = []

_CONTEXTS: dict[str, TaskContext] = {}

#: Loggers whose records would otherwise reach stderr through logging's last-resort handler.
_LOGGERS = ("planner", "toppra")


def quiet_logging(verbose: bool) -> dict[str, int]:
    """Show library log records only from ERROR up (WARNING with --verbose).

    Returns the previous levels, for `restore_logging` (main() leaves them as it found them).
    """
    import logging

    old = {name: logging.getLogger(name).level for name in _LOGGERS}
    logging.getLogger("planner").setLevel(logging.WARNING if verbose else logging.ERROR)
    logging.getLogger("toppra").setLevel(logging.ERROR)
    return old


def restore_logging(levels: dict[str, int]) -> None:
    import logging

    for name, level in levels.items():
        logging.getLogger(name).setLevel(level)


def init_worker(suite: Suite, verbose: bool = False) -> None:
    """Process initialiser: keep the suite, import and warm up the heavy modules."""
    quiet_logging(verbose)
    _SUITE[:] = [suite]
    _CONTEXTS.clear()
    from ompl import base  # noqa: F401  (first import costs ~0.3 s: keep it out of the timings)

    from planner.planning.timing.parameterize import time_parameterize

    q = np.zeros((2, 7))
    q[1] = 0.1
    time_parameterize(np.array([0.0, 1.0]), q, np.ones(7), np.ones(7))


def clear_contexts() -> None:
    """Forget the per-task models built in this process."""
    _CONTEXTS.clear()


def task_context(task: TaskDef) -> TaskContext:
    """Build (or reuse) the models of a task in this process.

    Raises:
        SceneError: the start configuration is infeasible or the scene lacks what the task needs.
    """
    if task.name in _CONTEXTS:
        return _CONTEXTS[task.name]
    from planner.app.pipeline import robot_for_scene
    from planner.app.scene import load_scene
    from planner.sets.collision import CollisionModel

    scene = load_scene(task.scene)
    robot = robot_for_scene(scene)
    collision = CollisionModel.from_scene(scene, robot)
    ctx = TaskContext(
        task=task,
        scene=scene,
        robot=robot,
        collision=collision,
        vel=np.asarray(robot.velocity_limits, dtype=float) * scene.limits.velocity_scale,
        acc=np.asarray(scene.limits.acceleration, dtype=float),
        rate=float(scene.limits.control_rate),
    )
    if task.kind == "path":
        if scene.task is None or scene.task.path is None:
            raise suite_error(f"task {task.name}", f"scene {task.scene} has no task.path")
        ctx.path = scene.task.path.build()
    else:
        ctx.goal = np.asarray(task.goal, dtype=float)
        ctx.q_start = _start_configuration(task, robot, collision)
    _CONTEXTS[task.name] = ctx
    return ctx


def _start_configuration(task: TaskDef, robot: Any, collision: Any) -> np.ndarray:
    from planner.planning.motion.joint_motion import JointSpaceChecker
    from planner.sets.feasible import feasible_set

    spec = task.start or {}
    f = f"task {task.name}: start"
    if "q" in spec:
        q = np.asarray(spec["q"], dtype=float)
    else:
        T = np.asarray(spec["pose"], dtype=float)
        gc = tuple(spec["gc"])
        if "psi" in spec:
            psi = float(spec["psi"])
        else:
            feasible = feasible_set(robot, collision, T, gc).feasible
            if feasible.is_empty:
                raise suite_error(f, f"no feasible arm angle for the start pose with gc {list(gc)}")
            psi = feasible.arc_midpoint()
        q = np.asarray(robot.ik(T, psi, gc), dtype=float)
    if not JointSpaceChecker(robot, collision).valid(q):
        raise suite_error(
            f,
            f"the start configuration {np.round(q, 4).tolist()} is in collision or "
            "outside the joint limits",
        )
    return q


def _ik_params(suite: Suite) -> Any:
    from bench.numik import NumIKParams

    return NumIKParams(limit_margin=suite.baselines.ik_limit_margin)


def _checker(ctx: TaskContext, suite: Suite) -> Any:
    from bench.counting import counted_checker

    return counted_checker(ctx.robot, ctx.collision, resolution=suite.baselines.motion_resolution)


def run_armangle_path(ctx: TaskContext, suite: Suite, seed: int) -> Outcome:
    """The toolkit's planner: `plan_scene` (maps, OMPL over (s, Ψ), toppra)."""
    return _armangle_path(ctx, seed, None)


def run_armangle_feasible(ctx: TaskContext, suite: Suite, seed: int) -> Outcome:
    """The toolkit's planner with the feasible objective (continuation first, maps if stuck)."""
    return _armangle_path(ctx, seed, "feasible")


def _armangle_path(ctx: TaskContext, seed: int, objective: str | None) -> Outcome:
    """`plan_scene` on the task's scene, with its objective type replaced if given."""
    from planner.app.pipeline import plan_scene, with_objective_type
    from planner.errors import NoPlanError

    scene = with_objective_type(ctx.scene, objective)
    n0 = ctx.collision.configs_checked  # ctx.collision is the job's CountingCollision
    t0 = time.perf_counter()
    try:
        res = plan_scene(scene, robot=ctx.robot, collision=ctx.collision, seed=seed, plots=False)
    except NoPlanError as exc:
        return Outcome(False, reason=str(exc), time_s=time.perf_counter() - t0)
    slices = sum(len(m.s) for m in res.maps.values())
    return Outcome(
        True,
        time_s=res.planning_time_s,
        traj=res.trajectory,
        set_computations=slices,
        collision_checks=ctx.collision.configs_checked - n0,
        fraction=1.0,
        waypoints=int(res.psi_path.s.size),
    )


def _run_cartesian_7d(ctx: TaskContext, suite: Suite, seed: int, which: str) -> Outcome:
    from bench.greedy import GreedyParams, greedy_cartesian_path
    from bench.ladder import LadderParams, ladder_graph_path
    from bench.tracik import TracIKParams, tracik_cartesian_path
    from planner.errors import NoPlanError

    chk = _checker(ctx, suite)
    rng = np.random.default_rng(seed)
    ik = _ik_params(suite)
    t0 = time.perf_counter()
    if which == "ladder":
        jp = ladder_graph_path(
            ctx.robot,
            chk,
            ctx.path,
            rng=rng,
            ik_params=ik,
            params=LadderParams(**suite.baselines.ladder),
        )
    elif which == "tracik":
        jp = tracik_cartesian_path(
            ctx.robot,
            chk,
            ctx.path,
            rng=rng,
            params=TracIKParams(**suite.baselines.tracik),
            limit_margin=suite.baselines.ik_limit_margin,
        )
    else:
        jp = greedy_cartesian_path(
            ctx.robot,
            chk,
            ctx.path,
            rng=rng,
            ik_params=ik,
            params=GreedyParams(**suite.baselines.greedy),
        )
    out = Outcome(
        jp.success,
        reason=jp.reason,
        ik_solves=jp.ik_solves,
        collision_checks=jp.collision_checks,
        fraction=jp.fraction,
        waypoints=int(jp.q.shape[0]),
    )
    if jp.success:
        try:
            out.traj = time_joint_path(ctx, jp.s, jp.q)
        except NoPlanError as exc:
            out.success, out.reason = False, f"timing: {exc}"
    out.time_s = time.perf_counter() - t0
    return out


def run_ladder(ctx: TaskContext, suite: Suite, seed: int) -> Outcome:
    """Descartes-style ladder graph over sampled numerical-IK solutions."""
    return _run_cartesian_7d(ctx, suite, seed, "ladder")


def run_greedy(ctx: TaskContext, suite: Suite, seed: int) -> Outcome:
    """computeCartesianPath-style greedy IK steps with a jump threshold."""
    return _run_cartesian_7d(ctx, suite, seed, "greedy")


def _run_reach(ctx: TaskContext, suite: Suite, seed: int, goal: str, planner: str) -> Outcome:
    from bench.goals import arm_angle_goal, numerical_goal
    from bench.motion import joint_motion_path
    from planner.errors import NoPlanError
    from planner.planning.motion.joint_motion import densify_joint_path

    if ctx.goal is None or ctx.q_start is None:
        raise suite_error(f"task {ctx.task.name}", "a reach method needs a goal and a start")
    chk = _checker(ctx, suite)
    rng = np.random.default_rng(seed)
    t0 = time.perf_counter()
    if goal == "armangle":
        g = arm_angle_goal(ctx.robot, chk.collision, ctx.goal, q_start=ctx.q_start)
    else:
        g = numerical_goal(
            ctx.robot,
            chk,
            ctx.goal,
            rng=rng,
            q_seed=ctx.q_start if goal == "numik" else None,
            max_attempts=suite.baselines.numik_max_attempts,
            params=_ik_params(suite),
        )
    out = Outcome(
        False,
        ik_solves=g.ik_solves,
        set_computations=g.set_computations,
        collision_checks=g.collision_checks,
        goal_adjustments=g.adjustments,
    )
    if not g.success or g.q is None:
        out.reason = f"goal: {g.reason}"
        out.time_s = time.perf_counter() - t0
        return out
    m = joint_motion_path(
        chk,
        ctx.q_start,
        g.q,
        algorithm=planner,
        time_limit=suite.time_limit,
        seed=seed,
        range_=suite.baselines.ompl_range,
    )
    out.collision_checks += m.collision_checks
    out.waypoints = int(m.q.shape[0])
    if not m.success:
        out.reason = f"motion: {m.reason}"
        out.time_s = time.perf_counter() - t0
        return out
    out.fraction = 1.0
    try:
        s, q = densify_joint_path(m.q, DENSIFY_STEP)
        out.traj = time_joint_path(ctx, s, q)
        out.success = True
    except NoPlanError as exc:
        out.reason = f"timing: {exc}"
    out.time_s = time.perf_counter() - t0
    return out


def run_tracik(ctx: TaskContext, suite: Suite, seed: int) -> Outcome:
    """computeCartesianPath-style greedy TRAC-IK steps with a jump threshold (`bench.tracik`)."""
    return _run_cartesian_7d(ctx, suite, seed, "tracik")


def _reach_runner(goal: str, planner: str) -> Callable[[TaskContext, Suite, int], Outcome]:
    def run(ctx: TaskContext, suite: Suite, seed: int) -> Outcome:
        return _run_reach(ctx, suite, seed, goal, planner)

    return run


def _peer_runner(method: str) -> Callable[[TaskContext, Suite, int], Outcome]:
    def run(ctx: TaskContext, suite: Suite, seed: int) -> Outcome:
        if method.startswith("pyroboplan"):
            from bench.pyroboplan_peer import PYROBOPLAN_RUNNERS

            return PYROBOPLAN_RUNNERS[method](ctx, suite, seed)
        return MPLIB_RUNNERS[method](ctx, suite, seed)

    return run


RUNNERS: dict[str, Callable[[TaskContext, Suite, int], Outcome]] = {
    "armangle": run_armangle_path,
    "armangle-feasible": run_armangle_feasible,
    "ladder": run_ladder,
    "greedy": run_greedy,
    "tracik": run_tracik,
    "armangle+RRTConnect": _reach_runner("armangle", "RRTConnect"),
    "numik+RRTConnect": _reach_runner("numik", "RRTConnect"),
    "numik+BKPIECE1": _reach_runner("numik", "BKPIECE1"),
    "numik-random+RRTConnect": _reach_runner("numik-random", "RRTConnect"),
    "mplib-screw": _peer_runner("mplib-screw"),
    "mplib": _peer_runner("mplib"),
    "pyroboplan-cartesian": _peer_runner("pyroboplan-cartesian"),
    "pyroboplan-rrtconnect": _peer_runner("pyroboplan-rrtconnect"),
}


def failed_row(suite: Suite, job: tuple[str, str, int], reason: str) -> dict[str, Any]:
    """The results row of a job that produced nothing (its worker died): failed, with `reason`."""
    name, method, seed = job
    task = next(t for t in suite.tasks if t.name == name)
    row: dict[str, Any] = {
        "method": method,
        "task": name,
        "kind": task.kind,
        "scene": task.scene.stem,
        "seed": seed,
        "success": False,
        "reason": reason,
        "planning_time_s": 0.0,
        "adjustments": 0,
        "goal_adjustments": None,
        "ik_solves": 0,
        "set_computations": 0,
        "collision_checks": 0,
        "coal_queries": 0,
        "path_fraction": 0.0,
    }
    row.update({k: None for k in SUCCESS_NUMERIC})
    return row


def run_job(job: tuple[str, str, int]) -> dict[str, Any]:
    """Run one (task, method, seed) in this process; returns its results row."""
    suite = _SUITE[0]
    name, method, seed = job
    task = next(t for t in suite.tasks if t.name == name)
    counter = CountingCollision(task_context(task).collision)
    ctx = replace(task_context(task), collision=counter)  # this job's work is counted by counter
    try:
        out = RUNNERS[method](ctx, suite, seed)
        metrics = measure(ctx, out)
    except PlannerError as exc:  # an input problem of a method: a failed run, reported
        out = Outcome(False, reason=f"error: {exc}")
        metrics = {k: None for k in SUCCESS_NUMERIC}
    if not out.success:
        metrics = {k: None for k in SUCCESS_NUMERIC}
    row: dict[str, Any] = {
        "method": method,
        "task": name,
        "kind": task.kind,
        "scene": task.scene.stem,
        "seed": seed,
        "success": bool(out.success),
        "reason": out.reason,
        "planning_time_s": out.time_s,
        "adjustments": out.adjustments,
        "goal_adjustments": out.goal_adjustments,
        "ik_solves": out.ik_solves,
        "set_computations": out.set_computations,
        "collision_checks": out.collision_checks,
        "coal_queries": counter.coal_queries,
        "path_fraction": out.fraction,
    }
    row.update(metrics)
    return row
