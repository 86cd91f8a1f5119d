"""Benchmark the arm-angle planner against the usual 7-D joint-space approach, in one run.

Every method runs on the same scenes with the same coal collision model (one
`CollisionModel.from_scene` per scene, shared by all methods), the same URDF joint limits and the
same velocity / acceleration limits; each joint path is timed with toppra and checked at every
control step by the same clearance query.

Methods (see the ``bench`` package for the baselines' details and parameters):

path tasks (follow the scene's Cartesian tool path)
    armangle               ``planner.app.pipeline.plan_scene``: feasible (s, Ψ) maps + OMPL search
    ladder                 sampled numerical-IK solutions per waypoint + DP (Descartes-style)
    greedy                 greedy seeded numerical IK with a jump threshold (computeCartesianPath)
reach tasks (move from a start configuration to a goal pose among obstacles)
    armangle+RRTConnect    goal from the exact feasible Ψ set, approach by 7-D RRTConnect
    numik+RRTConnect       goal by numerical IK seeded with the start, rejection loop; RRTConnect
    numik+BKPIECE1         the same goal loop; BKPIECE1
    numik-random+RRTConnect  numerical IK from random starts only (the paper's conventional
                           method), rejection loop; RRTConnect

Adjustments (the paper's section VI count) are solve-and-judge operations: numerical-IK attempts
+ exact feasible-set computations + configurations collision-checked (for armangle on path
tasks: feasibility-map slices + (s, Ψ) states checked by the search). ``coal_queries`` counts
the coal distance queries behind all of them.

Run:
    python scripts/bench_compare.py [SUITE.yaml] [--quick] [--workers N] [--out DIR]
        [--seeds N] [--tasks a,b] [--methods a,b] [--no-plots] [--no-progress]

Writes DIR/results.csv (one row per method x task x seed), DIR/results.md (tables, the command,
the machine), DIR/*.png (success, planning time, adjustments, tool deviation) and
DIR/environment.json. Exit status: 0 done (failed plans are results), 2 bad input, 1 a bug.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import multiprocessing
import os
import shlex
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from bench.machine import environment

from planner.errors import PlannerError, SceneError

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

PATH_METHODS = ("armangle", "ladder", "greedy")
REACH_METHODS = (
    "armangle+RRTConnect",
    "numik+RRTConnect",
    "numik+BKPIECE1",
    "numik-random+RRTConnect",
)
#: Joint-space step [rad] of the polyline densification before timing an OMPL path.
DENSIFY_STEP = 0.05
#: Samples of the joint path for the tool deviation and the joint path length.
DENSE_SAMPLES = 2001
#: Samples for the largest joint step (steps of 1 % of the path parameter).
STEP_SAMPLES = 101
DEFAULT_SUITE = ("configs", "benchmarks", "default.yaml")


# --------------------------------------------------------------------------------------------
# suite description


@dataclass(frozen=True)
class BaselineSettings:
    """Parameters of the 7-D baselines (the suite's ``baselines`` section)."""

    motion_resolution: float = 0.02
    ompl_range: float | None = 0.5
    numik_max_attempts: int = 1000
    ik_limit_margin: float = 0.01
    ladder: dict[str, Any] = field(default_factory=dict)
    greedy: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class TaskDef:
    """One benchmark task (picklable: workers rebuild the models from it)."""

    name: str
    scene: Path
    kind: str  # "path" or "reach"
    goal: list[list[float]] | None = None  # (4, 4) for reach tasks
    start: dict[str, Any] | None = None


@dataclass(frozen=True)
class Suite:
    """A parsed benchmark suite."""

    name: str
    description: str
    source: Path
    seeds: tuple[int, ...]
    time_limit: float
    baselines: BaselineSettings
    path_methods: tuple[str, ...]
    reach_methods: tuple[str, ...]
    tasks: tuple[TaskDef, ...]
    quick: dict[str, Any] | None = None


def _err(field_: str, message: str) -> SceneError:
    return SceneError(message, field=field_)


def _seeds(value: Any, field_: str) -> tuple[int, ...]:
    if isinstance(value, bool):
        raise _err(field_, f"expected a count or a list of seeds, got {value!r}")
    if isinstance(value, int):
        if value < 1:
            raise _err(field_, f"expected at least 1 seed, got {value}")
        return tuple(range(value))
    if (
        isinstance(value, list)
        and value
        and all(isinstance(v, int) and not isinstance(v, bool) and v >= 0 for v in value)
    ):
        return tuple(value)
    raise _err(field_, f"expected a count or a list of integers >= 0, got {value!r}")


def _positive(value: Any, field_: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
        raise _err(field_, f"expected a positive number, got {value!r}")
    return float(value)


def _nonnegative(value: Any, field_: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value >= 0:
        raise _err(field_, f"expected a number >= 0, got {value!r}")
    return float(value)


def _keys(data: Any, field_: str, allowed: Iterable[str]) -> dict[str, Any]:
    if not isinstance(data, dict):
        raise _err(field_, f"expected a mapping, got {data!r}")
    allowed = tuple(allowed)
    unknown = [k for k in data if k not in allowed]
    if unknown:
        raise _err(field_, f"unknown key {unknown[0]!r} (expected one of {', '.join(allowed)})")
    return data


def load_suite(path: Path) -> Suite:
    """Parse and validate a benchmark suite YAML.

    Raises:
        SceneError: a missing file, bad YAML or a field that does not fit (names the field).
    """
    from planner.app.scene import parse_pose

    path = Path(path).resolve()
    if not path.is_file():
        raise _err("suite", f"file not found: {path}")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise _err("suite", f"{path}: YAML syntax error: {str(exc).splitlines()[0]}") from None
    data = _keys(
        data,
        "suite",
        ("name", "description", "seeds", "time_limit", "baselines", "methods", "tasks", "quick"),
    )
    b = _keys(
        data.get("baselines") or {},
        "baselines",
        (
            "motion_resolution",
            "ompl_range",
            "numik_max_attempts",
            "ik_limit_margin",
            "ladder",
            "greedy",
        ),
    )
    rng_value = b.get("ompl_range", 0.5)
    baselines = BaselineSettings(
        motion_resolution=_positive(
            b.get("motion_resolution", 0.02), "baselines.motion_resolution"
        ),
        ompl_range=None if rng_value is None else _positive(rng_value, "baselines.ompl_range"),
        numik_max_attempts=int(
            _positive(b.get("numik_max_attempts", 1000), "baselines.numik_max_attempts")
        ),
        ik_limit_margin=_nonnegative(b.get("ik_limit_margin", 0.01), "baselines.ik_limit_margin"),
        ladder=dict(_keys(b.get("ladder") or {}, "baselines.ladder", _LADDER_KEYS)),
        greedy=dict(_keys(b.get("greedy") or {}, "baselines.greedy", _GREEDY_KEYS)),
    )
    m = _keys(data.get("methods") or {}, "methods", ("path", "reach"))
    path_methods = tuple(m.get("path", PATH_METHODS))
    reach_methods = tuple(m.get("reach", REACH_METHODS))
    for kind, names, known in (
        ("path", path_methods, PATH_METHODS),
        ("reach", reach_methods, REACH_METHODS),
    ):
        for name in names:
            if name not in known:
                raise _err(
                    f"methods.{kind}",
                    f"unknown method {name!r} (expected one of {', '.join(known)})",
                )
    raw_tasks = data.get("tasks")
    if not isinstance(raw_tasks, list) or not raw_tasks:
        raise _err("tasks", "expected a non-empty list of tasks")
    tasks: list[TaskDef] = []
    for i, t in enumerate(raw_tasks):
        f = f"tasks[{i}]"
        t = _keys(t, f, ("name", "scene", "goal", "start"))
        name = t.get("name")
        if not isinstance(name, str) or not name:
            raise _err(f"{f}.name", f"expected a task name, got {name!r}")
        if any(x.name == name for x in tasks):
            raise _err(f"{f}.name", f"duplicate task name {name!r}")
        scene = t.get("scene")
        if not isinstance(scene, str):
            raise _err(f"{f}.scene", f"expected a scene file path, got {scene!r}")
        scene_path = (path.parent / scene).resolve()
        if not scene_path.is_file():
            raise _err(f"{f}.scene", f"file not found: {scene_path}")
        goal = None
        start = None
        if t.get("goal") is not None:
            goal = parse_pose(t["goal"], f"{f}.goal").tolist()
            start = _parse_start(t.get("start"), f"{f}.start")
        elif t.get("start") is not None:
            raise _err(f"{f}.start", "a start configuration needs a goal (reach task)")
        tasks.append(
            TaskDef(name, scene_path, "reach" if goal is not None else "path", goal, start)
        )
    quick = data.get("quick")
    if quick is not None:
        quick = _keys(quick, "quick", ("tasks", "seeds", "time_limit"))
        for name in quick.get("tasks", []):
            if not any(t.name == name for t in tasks):
                raise _err("quick.tasks", f"unknown task {name!r}")
    return Suite(
        name=str(data.get("name", path.stem)),
        description=str(data.get("description", "")).strip(),
        source=path,
        seeds=_seeds(data.get("seeds", 5), "seeds"),
        time_limit=_positive(data.get("time_limit", 5.0), "time_limit"),
        baselines=baselines,
        path_methods=path_methods,
        reach_methods=reach_methods,
        tasks=tuple(tasks),
        quick=quick,
    )


_LADDER_KEYS = (
    "step_m",
    "step_rad",
    "n_min",
    "n_max",
    "random_samples",
    "rung_size",
    "fill_attempts",
    "max_joint_step",
    "max_repairs",
)
_GREEDY_KEYS = (
    "step_m",
    "step_rad",
    "n_min",
    "n_max",
    "jump_threshold",
    "start_attempts",
    "start_max_attempts",
)


def _parse_start(value: Any, field_: str) -> dict[str, Any]:
    from planner.app.scene import parse_pose

    if value is None:
        raise _err(field_, "a reach task needs a start configuration ({q: [...]} or {pose, gc})")
    value = _keys(value, field_, ("q", "pose", "gc", "psi"))
    if "q" in value:
        q = value["q"]
        if not (
            isinstance(q, list) and len(q) == 7 and all(isinstance(v, (int, float)) for v in q)
        ):
            raise _err(f"{field_}.q", f"expected 7 joint angles [rad], got {q!r}")
        if len(value) > 1:
            raise _err(field_, "give either q or pose/gc/psi, not both")
        return {"q": [float(v) for v in q]}
    if "pose" not in value or "gc" not in value:
        raise _err(field_, "expected {q: [7]} or {pose: POSE, gc: [3], psi: optional}")
    gc = value["gc"]
    if not (isinstance(gc, list) and len(gc) == 3 and all(v in (1, -1) for v in gc)):
        raise _err(f"{field_}.gc", f"expected three signs +1 / -1, got {gc!r}")
    out: dict[str, Any] = {
        "pose": parse_pose(value["pose"], f"{field_}.pose").tolist(),
        "gc": [int(v) for v in gc],
    }
    if value.get("psi") is not None:
        psi = value["psi"]
        if isinstance(psi, bool) or not isinstance(psi, (int, float)) or abs(psi) > math.pi:
            raise _err(f"{field_}.psi", f"expected an arm angle in [-pi, pi], got {psi!r}")
        out["psi"] = float(psi)
    return out


def select(
    suite: Suite,
    *,
    quick: bool = False,
    seeds: int | None = None,
    tasks: Sequence[str] | None = None,
    methods: Sequence[str] | None = None,
) -> tuple[Suite, list[tuple[str, str, int]]]:
    """Apply --quick / --seeds / --tasks / --methods; return the suite and its jobs.

    Jobs are (task, method, seed), ordered seed-major so that a partial run covers every task.
    """
    if quick:
        q = suite.quick or {}  # without a quick section: every task, one seed
        keep = set(q.get("tasks", [t.name for t in suite.tasks]))
        suite = replace(
            suite,
            tasks=tuple(t for t in suite.tasks if t.name in keep),
            seeds=_seeds(q.get("seeds", 1), "quick.seeds"),
            time_limit=_positive(q.get("time_limit", suite.time_limit), "quick.time_limit"),
        )
    if seeds is not None:
        suite = replace(suite, seeds=tuple(range(seeds)))
    if tasks:
        unknown = [t for t in tasks if not any(x.name == t for x in suite.tasks)]
        if unknown:
            raise _err("--tasks", f"unknown task {unknown[0]!r}")
        suite = replace(suite, tasks=tuple(t for t in suite.tasks if t.name in tasks))
    if methods:
        unknown = [m for m in methods if m not in PATH_METHODS + REACH_METHODS]
        if unknown:
            raise _err("--methods", f"unknown method {unknown[0]!r}")
        suite = replace(
            suite,
            path_methods=tuple(m for m in suite.path_methods if m in methods),
            reach_methods=tuple(m for m in suite.reach_methods if m in methods),
        )
    jobs = [
        (t.name, m, seed)
        for seed in suite.seeds
        for t in suite.tasks
        for m in (suite.path_methods if t.kind == "path" else suite.reach_methods)
    ]
    return suite, jobs


# --------------------------------------------------------------------------------------------
# per-task models (built once per worker process)


@dataclass
class TaskContext:
    """Models of one task: scene, robot, the shared collision model, limits, path or goal."""

    task: TaskDef
    scene: Any
    robot: Any
    collision: Any
    vel: np.ndarray
    acc: np.ndarray
    rate: float
    path: Any = None
    goal: np.ndarray | None = None
    q_start: np.ndarray | None = None


_SUITE: list[Suite] = []
_CONTEXTS: dict[str, TaskContext] = {}


#: Loggers whose records would otherwise reach stderr through logging's last-resort handler.
_LOGGERS = ("planner", "toppra")


def _quiet_logging(verbose: bool) -> dict[str, int]:
    """Show library log records only from ERROR up (WARNING with --verbose).

    Returns the previous levels, for `_restore_logging` (main() leaves them as it found them).
    """
    import logging

    old = {name: logging.getLogger(name).level for name in _LOGGERS}
    logging.getLogger("planner").setLevel(logging.WARNING if verbose else logging.ERROR)
    logging.getLogger("toppra").setLevel(logging.ERROR)
    return old


def _restore_logging(levels: dict[str, int]) -> None:
    import logging

    for name, level in levels.items():
        logging.getLogger(name).setLevel(level)


def _init_worker(suite: Suite, verbose: bool = False) -> None:
    """Process initialiser: keep the suite, import and warm up the heavy modules."""
    _quiet_logging(verbose)
    _SUITE[:] = [suite]
    _CONTEXTS.clear()
    from ompl import base  # noqa: F401  (first import costs ~0.3 s: keep it out of the timings)

    from planner.planning.timing import time_parameterize

    q = np.zeros((2, 7))
    q[1] = 0.1
    time_parameterize(np.array([0.0, 1.0]), q, np.ones(7), np.ones(7))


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
            raise _err(f"task {task.name}", f"scene {task.scene} has no task.path")
        ctx.path = scene.task.path.build()
    else:
        ctx.goal = np.asarray(task.goal, dtype=float)
        ctx.q_start = _start_configuration(task, robot, collision)
    _CONTEXTS[task.name] = ctx
    return ctx


def _start_configuration(task: TaskDef, robot: Any, collision: Any) -> np.ndarray:
    from bench.joint_space import JointSpaceChecker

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
                raise _err(f, f"no feasible arm angle for the start pose with gc {list(gc)}")
            psi = feasible.arc_midpoint()
        q = np.asarray(robot.ik(T, psi, gc), dtype=float)
    if not JointSpaceChecker(robot, collision).valid(q):
        raise _err(
            f,
            f"the start configuration {np.round(q, 4).tolist()} is in collision or "
            "outside the joint limits",
        )
    return q


# --------------------------------------------------------------------------------------------
# running the methods


@dataclass
class Outcome:
    """What a method produced (before the common measurements)."""

    success: bool
    reason: str = ""
    time_s: float = 0.0
    traj: Any = None
    ik_solves: int = 0
    set_computations: int = 0
    collision_checks: int = 0
    goal_adjustments: int | None = None
    fraction: float = 0.0
    waypoints: int = 0

    @property
    def adjustments(self) -> int:
        return self.ik_solves + self.set_computations + self.collision_checks


def _time(ctx: TaskContext, s: np.ndarray, q: np.ndarray) -> Any:
    from planner.planning.timing import time_parameterize

    return time_parameterize(
        s,
        q,
        ctx.vel,
        ctx.acc,
        control_rate=ctx.rate,
        pos_lower=ctx.robot.lower,
        pos_upper=ctx.robot.upper,
    )


def _ik_params(suite: Suite) -> Any:
    from bench.numik import NumIKParams

    return NumIKParams(limit_margin=suite.baselines.ik_limit_margin)


def _checker(ctx: TaskContext, suite: Suite) -> Any:
    from bench.joint_space import JointSpaceChecker

    return JointSpaceChecker(ctx.robot, ctx.collision, resolution=suite.baselines.motion_resolution)


def run_armangle_path(ctx: TaskContext, suite: Suite, seed: int) -> Outcome:
    """The toolkit's planner: `plan_scene` (maps, OMPL over (s, Ψ), toppra)."""
    from planner.app.pipeline import plan_scene
    from planner.errors import NoPlanError

    t0 = time.perf_counter()
    try:
        res = plan_scene(
            ctx.scene, robot=ctx.robot, collision=ctx.collision, seed=seed, plots=False
        )
    except NoPlanError as exc:
        return Outcome(False, reason=str(exc), time_s=time.perf_counter() - t0)
    slices = sum(len(m.s) for m in res.maps.values())
    states = sum(int(m.stats.get("state_checks", 0)) for m in res.maps.values())
    return Outcome(
        True,
        time_s=res.planning_time_s,
        traj=res.trajectory,
        set_computations=slices,
        collision_checks=states,
        fraction=1.0,
        waypoints=int(res.psi_path.s.size),
    )


def _run_cartesian_7d(ctx: TaskContext, suite: Suite, seed: int, which: str) -> Outcome:
    from bench.greedy import GreedyParams, greedy_cartesian_path
    from bench.ladder import LadderParams, ladder_graph_path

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
            out.traj = _time(ctx, jp.s, jp.q)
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
    from bench.goals import exact_goal, numerical_goal
    from bench.joint_space import densify_joint_path, plan_joint_motion

    from planner.errors import NoPlanError

    if ctx.goal is None or ctx.q_start is None:
        raise _err(f"task {ctx.task.name}", "a reach method needs a goal and a start")
    chk = _checker(ctx, suite)
    rng = np.random.default_rng(seed)
    t0 = time.perf_counter()
    if goal == "armangle":
        g = exact_goal(ctx.robot, ctx.collision, ctx.goal, checker=chk, q_start=ctx.q_start)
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
    m = plan_joint_motion(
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
        out.traj = _time(ctx, s, q)
        out.success = True
    except NoPlanError as exc:
        out.reason = f"timing: {exc}"
    out.time_s = time.perf_counter() - t0
    return out


def _reach_runner(goal: str, planner: str) -> Callable[[TaskContext, Suite, int], Outcome]:
    def run(ctx: TaskContext, suite: Suite, seed: int) -> Outcome:
        return _run_reach(ctx, suite, seed, goal, planner)

    return run


RUNNERS: dict[str, Callable[[TaskContext, Suite, int], Outcome]] = {
    "armangle": run_armangle_path,
    "ladder": run_ladder,
    "greedy": run_greedy,
    "armangle+RRTConnect": _reach_runner("armangle", "RRTConnect"),
    "numik+RRTConnect": _reach_runner("numik", "RRTConnect"),
    "numik+BKPIECE1": _reach_runner("numik", "BKPIECE1"),
    "numik-random+RRTConnect": _reach_runner("numik-random", "RRTConnect"),
}


def measure(ctx: TaskContext, out: Outcome) -> dict[str, Any]:
    """The common metrics of a timed trajectory; also re-checks clearance and limits.

    A trajectory that leaves the joint limits or comes closer to an obstacle than the margin
    (or to itself than self_margin) at a control step turns the run into a failure.
    """
    from planner.core.poses import pose_error

    row: dict[str, Any] = {k: None for k in SUCCESS_NUMERIC}
    traj = out.traj
    if traj is None:
        return row
    robot = ctx.robot
    clear = ctx.collision.clearance_q(traj.q)
    s_dense = np.linspace(float(traj.s[0]), float(traj.s[-1]), DENSE_SAMPLES)
    q_dense = np.asarray(traj.path(s_dense)) if traj.path is not None else traj.q
    q_steps = (
        np.asarray(traj.path(np.linspace(float(traj.s[0]), float(traj.s[-1]), STEP_SAMPLES)))
        if traj.path is not None
        else traj.q
    )
    if ctx.path is not None:
        F = robot.fk_batch(q_dense)
        pe, re = pose_error(F, ctx.path.pose(np.clip(s_dense, 0.0, 1.0)))
    else:
        pe, re = pose_error(robot.fk(traj.q[-1]), ctx.goal)
    row.update(
        joint_path_length_rad=float(np.sum(np.linalg.norm(np.diff(q_dense, axis=0), axis=1))),
        max_joint_step_rad=float(np.max(np.abs(np.diff(q_steps, axis=0)))),
        tool_dev_mm=1e3 * float(np.max(pe)),
        tool_dev_rad=float(np.max(re)),
        min_clearance_mm=1e3 * float(np.min(clear.obstacle_distance)),
        min_self_distance_mm=1e3 * float(np.min(clear.self_distance)),
        duration_s=float(traj.duration),
        waypoints=out.waypoints,
    )
    tol = 1e-9
    in_limits = bool(np.all(traj.q >= robot.lower - tol) and np.all(traj.q <= robot.upper + tol))
    if not bool(np.all(clear.free)):
        out.success = False
        out.reason = (
            f"trajectory check: obstacle clearance {row['min_clearance_mm']:.1f} mm / self "
            f"distance {row['min_self_distance_mm']:.1f} mm, below the margins between the "
            "planned configurations"
        )
    elif not in_limits:
        out.success = False
        out.reason = "trajectory check: a joint leaves its limits"
    elif ctx.path is None and (row["tool_dev_mm"] > 0.1 or row["tool_dev_rad"] > 1e-3):
        out.success = False
        out.reason = "trajectory check: the motion does not end at the goal pose"
    return row


def run_job(job: tuple[str, str, int]) -> dict[str, Any]:
    """Run one (task, method, seed) in this process; returns its results row."""
    suite = _SUITE[0]
    name, method, seed = job
    task = next(t for t in suite.tasks if t.name == name)
    ctx = task_context(task)
    q0 = ctx.collision.n_queries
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
        "coal_queries": ctx.collision.n_queries - q0,
        "path_fraction": out.fraction,
    }
    row.update(metrics)
    return row


# --------------------------------------------------------------------------------------------
# progress


class Progress:
    """A one-line progress bar on stderr (plain lines every 10 % when not a terminal)."""

    def __init__(self, total: int, enabled: bool = True):
        self.total = total
        self.done = 0
        self.t0 = time.perf_counter()
        self.enabled = enabled
        self.tty = sys.stderr.isatty()
        self._last_decile = -1

    def update(self, label: str) -> None:
        self.done += 1
        if not self.enabled:
            return
        el = time.perf_counter() - self.t0
        eta = el / self.done * (self.total - self.done)
        frac = self.done / self.total
        if self.tty:
            bar = "#" * int(30 * frac) + "." * (30 - int(30 * frac))
            sys.stderr.write(
                f"\r[{bar}] {self.done}/{self.total} {el:5.0f} s, eta {eta:4.0f} s  "
                f"{label[:40]:<40}"
            )
            if self.done == self.total:
                sys.stderr.write("\n")
        elif int(10 * frac) > self._last_decile:
            self._last_decile = int(10 * frac)
            sys.stderr.write(f"{100 * frac:3.0f} % ({self.done}/{self.total}) {el:.0f} s\n")
        sys.stderr.flush()


def run_jobs(
    suite: Suite,
    jobs: list[tuple[str, str, int]],
    workers: int,
    progress: bool = True,
    verbose: bool = False,
) -> list[dict[str, Any]]:
    """Run the jobs in this process (workers = 1) or in `workers` spawned processes."""
    bar = Progress(len(jobs), progress)
    rows: list[dict[str, Any]] = []
    if workers <= 1:
        _init_worker(suite, verbose)
        for job in jobs:
            rows.append(run_job(job))
            bar.update(f"{job[1]} {job[0]} seed {job[2]}")
        return rows
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")  # one core per worker
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(
        max_workers=workers, mp_context=ctx, initializer=_init_worker, initargs=(suite, verbose)
    ) as pool:
        futures = {pool.submit(run_job, job): job for job in jobs}
        for fut in as_completed(futures):
            job = futures[fut]
            rows.append(fut.result())
            bar.update(f"{job[1]} {job[0]} seed {job[2]}")
    return rows


# --------------------------------------------------------------------------------------------
# output: CSV, markdown, plots


def _fmt_csv(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def write_csv(rows: list[dict[str, Any]], path: Path) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(COLUMNS)
        for r in rows:
            w.writerow([_fmt_csv(r.get(c)) for c in COLUMNS])


def _sort_rows(rows: list[dict[str, Any]], suite: Suite) -> list[dict[str, Any]]:
    order_t = {t.name: i for i, t in enumerate(suite.tasks)}
    order_m = {m: i for i, m in enumerate(PATH_METHODS + REACH_METHODS)}
    return sorted(rows, key=lambda r: (order_t[r["task"]], order_m[r["method"]], r["seed"]))


def _values(rows: list[dict[str, Any]], key: str, success_only: bool = False) -> np.ndarray:
    vals = [r[key] for r in rows if r.get(key) is not None and (r["success"] or not success_only)]
    return np.asarray(vals, dtype=float)


def _stat(v: np.ndarray, how: str, fmt: str = "{:.3g}") -> str:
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
                    "time_median": _stat(_values(rs, "planning_time_s"), "median", "{:.3f}"),
                    "time_p95": _stat(_values(rs, "planning_time_s"), "p95", "{:.3f}"),
                    "adjustments": _stat(_values(rs, "adjustments"), "median", "{:.0f}"),
                    "goal_adjustments": _stat(_values(rs, "goal_adjustments"), "median", "{:.0f}"),
                    "coal_queries": _stat(_values(rs, "coal_queries"), "median", "{:.0f}"),
                    "length": _stat(_values(rs, "joint_path_length_rad", True), "median", "{:.2f}"),
                    "max_step": _stat(_values(rs, "max_joint_step_rad", True), "median", "{:.3f}"),
                    "tool_dev_mm": _stat(_values(rs, "tool_dev_mm", True), "max", "{:.3g}"),
                    "clearance_mm": _stat(_values(rs, "min_clearance_mm", True), "min", "{:.1f}"),
                    "duration": _stat(_values(rs, "duration_s", True), "median", "{:.2f}"),
                    "failures": ", ".join(reasons),
                }
            )
    return out


def _table(summary: list[dict[str, Any]], kind: str) -> str:
    if kind == "path":
        head = (
            "task",
            "method",
            "success",
            "time median [s]",
            "time p95 [s]",
            "adjustments",
            "coal queries",
            "joint path [rad]",
            "max joint step [rad]",
            "max tool deviation [mm]",
            "min clearance [mm]",
            "duration [s]",
        )
        keys = (
            "task",
            "method",
            "ok",
            "time_median",
            "time_p95",
            "adjustments",
            "coal_queries",
            "length",
            "max_step",
            "tool_dev_mm",
            "clearance_mm",
            "duration",
        )
    else:
        head = (
            "task",
            "method",
            "success",
            "time median [s]",
            "time p95 [s]",
            "goal adjustments",
            "adjustments",
            "coal queries",
            "joint path [rad]",
            "min clearance [mm]",
            "duration [s]",
        )
        keys = (
            "task",
            "method",
            "ok",
            "time_median",
            "time_p95",
            "goal_adjustments",
            "adjustments",
            "coal_queries",
            "length",
            "clearance_mm",
            "duration",
        )
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    prev = None
    for s in summary:
        if s["kind"] != kind:
            continue
        cells = dict(s, ok=f"{s['success']}/{s['runs']}")
        if s["task"] == prev:
            cells["task"] = ""
        prev = s["task"]
        lines.append("| " + " | ".join(str(cells[k]) for k in keys) + " |")
    return "\n".join(lines)


def _by_method(rows: list[dict[str, Any]], suite: Suite) -> str:
    """Per method over its tasks: success, median time, median adjustments and coal queries."""
    head = (
        "method",
        "tasks",
        "runs",
        "success",
        "time median [s]",
        "adjustments median",
        "coal queries median",
    )
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    for m in suite.path_methods + suite.reach_methods:
        rs = [r for r in rows if r["method"] == m]
        if not rs:
            continue
        ok = sum(bool(r["success"]) for r in rs)
        n_tasks = len({r["task"] for r in rs})
        cells = (
            m,
            str(n_tasks),
            str(len(rs)),
            f"{ok} ({100.0 * ok / len(rs):.0f} %)",
            _stat(_values(rs, "planning_time_s"), "median", "{:.3f}"),
            _stat(_values(rs, "adjustments"), "median", "{:.0f}"),
            _stat(_values(rs, "coal_queries"), "median", "{:.0f}"),
        )
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _failures(summary: list[dict[str, Any]], rows: list[dict[str, Any]]) -> str:
    lines = []
    for s in summary:
        if s["success"] == s["runs"]:
            continue
        rs = [
            r
            for r in rows
            if r["task"] == s["task"] and r["method"] == s["method"] and not r["success"]
        ]
        example = rs[0]["reason"] if rs else ""
        lines.append(
            f"- {s['task']} / {s['method']}: {s['runs'] - s['success']} of {s['runs']} "
            f'failed, e.g. "{example}"'
        )
    return "\n".join(lines) if lines else "- none"


def write_markdown(
    rows: list[dict[str, Any]],
    suite: Suite,
    path: Path,
    *,
    command: str,
    env: dict[str, Any],
    wall_s: float,
    workers: int,
    plots: list[str],
) -> None:
    summary = summarize(rows, suite)
    b = suite.baselines
    vers = ", ".join(f"{k} {v}" for k, v in env["versions"].items())
    parts = [
        f"## Results ({suite.name} suite)",
        "",
        f"Produced by `{command}` in {wall_s / 60:.1f} min with {workers} worker process(es) on "
        f"{env['cpu']} ({env['cores']} cores), {env['platform']}, Python {env['python']} "
        f"({vers}). {len(suite.tasks)} tasks x {len(suite.seeds)} seeds; every method ran on "
        "every task and seed with the same coal collision model, joint limits and toppra "
        "limits. Times are wall-clock planning times including toppra (final checks "
        "excluded), over all runs; path metrics are over successful runs.",
        "",
        "### By method",
        "",
        _by_method(rows, suite),
        "",
        "### Path tasks (follow the scene's Cartesian tool path)",
        "",
        _table(summary, "path"),
        "",
        "### Reach tasks (start configuration -> goal pose among obstacles)",
        "",
        _table(summary, "reach"),
        "",
        "### Failures",
        "",
        _failures(summary, rows),
        "",
    ]
    if plots:
        parts += ["### Plots", ""] + [f"![{Path(p).stem}]({Path(p).name})" for p in plots] + [""]
    parts += [
        "### Metrics",
        "",
        "- *adjustments*: solve-and-judge operations, the count of the paper's section VI: "
        "numerical-IK attempts + exact feasible-set computations (one pose and configuration "
        "each; for `armangle` on paths: the feasibility-map slices) + configurations "
        "collision-checked (for `armangle` on paths: the (s, Ψ) states its search checked). "
        "*goal adjustments*: the same, for choosing the goal configuration only. "
        "*coal queries*: coal distance queries behind all of it.",
        f"- *joint path*: Euclidean joint-space length; *max joint step*: largest change of one "
        f"joint between {STEP_SAMPLES} samples of the joint path evenly spaced in its parameter "
        "(1 % of the path); *max tool deviation*: largest distance of the tool from the "
        f"required pose at the same path parameter, over {DENSE_SAMPLES} samples of the timed "
        "joint spline (reach tasks: the final pose against the goal); *min clearance*: smallest "
        "coal distance to an obstacle over the control steps (self-collision is checked too, "
        "with the scene's self margin); *duration*: trajectory duration after toppra.",
        "",
        "### Baseline parameters",
        "",
        f"- collision checks along joint-space motions every {b.motion_resolution} rad; the "
        "same `CollisionModel` (coal, scene margin, self-collision) for every method.",
        f"- OMPL planners (RRTConnect, BKPIECE1): RealVectorStateSpace(7) bounded by the URDF "
        f"limits, range {b.ompl_range if b.ompl_range is not None else 'OMPL default'} rad, "
        f"{suite.time_limit:g} s per motion, PathSimplifier.simplifyMax, then the polyline "
        f"densified to {DENSIFY_STEP} rad steps and timed by toppra.",
        f"- numerical IK everywhere: Pinocchio DLS (1e-9 tolerance), joints kept "
        f"{b.ik_limit_margin} rad inside their limits (waypoints exactly on a limit make the "
        "timing spline overshoot it).",
        f"- conventional goal: numerical IK, "
        f"collision-rejected and restarted from random configurations, up to "
        f"{b.numik_max_attempts} attempts; `numik` seeds the first attempt with the start "
        "configuration, `numik-random` does not.",
        f"- ladder: {_params('LadderParams', b.ladder)}.",
        f"- greedy: {_params('GreedyParams', b.greedy)}.",
        "",
    ]
    path.write_text("\n".join(parts))


def _params(cls_name: str, overrides: dict[str, Any]) -> str:
    from dataclasses import asdict

    from bench.greedy import GreedyParams
    from bench.ladder import LadderParams

    classes = {"LadderParams": LadderParams, "GreedyParams": GreedyParams}
    p = asdict(classes[cls_name](**overrides))
    return ", ".join(f"{k} {v}" for k, v in p.items())


def write_plots(rows: list[dict[str, Any]], suite: Suite, out: Path) -> list[str]:
    """Success rate, planning time, adjustments and tool deviation per task and method."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    methods = [
        m for m in PATH_METHODS + REACH_METHODS if m in suite.path_methods + suite.reach_methods
    ]
    colors = {m: plt.get_cmap("tab10")(i) for i, m in enumerate(methods)}
    files = []

    def grouped(kind: str, ax: Any, key: str, how: str, log: bool, ylabel: str) -> None:
        tasks = [t.name for t in suite.tasks if t.kind == kind]
        ms = suite.path_methods if kind == "path" else suite.reach_methods
        width = 0.8 / max(1, len(ms))
        for j, m in enumerate(ms):
            xs, ys, pts = [], [], []
            for i, t in enumerate(tasks):
                rs = [r for r in rows if r["task"] == t and r["method"] == m]
                if not rs:
                    continue
                x = i + (j - (len(ms) - 1) / 2) * width
                if how == "rate":
                    xs.append(x)
                    ys.append(100.0 * sum(bool(r["success"]) for r in rs) / len(rs))
                else:
                    v = _values(rs, key, success_only=(how == "success"))
                    v = v[v > 0] if log else v
                    if v.size:
                        xs.append(x)
                        ys.append(float(np.median(v)))
                    for ok, marker in ((True, "."), (False, "x")):
                        sel = [r for r in rs if bool(r["success"]) == ok]
                        w = _values(sel, key, success_only=(how == "success"))
                        w = w[w > 0] if log else w
                        if w.size:
                            pts.append((x, w, marker))
            ax.bar(xs, ys, width=width, color=colors[m], label=m, alpha=0.8)
            for x, v, marker in pts:
                color = "k" if marker == "." else "r"
                ax.plot(np.full(v.size, x), v, marker, color=color, ms=3, alpha=0.6)
        ax.set_xticks(range(len(tasks)))
        ax.set_xticklabels(tasks, rotation=20, ha="right", fontsize=8)
        ax.set_ylabel(ylabel)
        if log:
            ax.set_yscale("log")
        ax.legend(fontsize=7)
        ax.grid(axis="y", alpha=0.3)

    specs = [
        ("success_rate", "planning_time_s", "rate", False, "success [%]"),
        (
            "planning_time",
            "planning_time_s",
            "all",
            True,
            "planning time [s] (bar: median; x: failed run)",
        ),
        ("adjustments", "adjustments", "all", True, "adjustments (bar: median; x: failed run)"),
    ]
    for name, key, how, log, label in specs:
        kinds = [k for k in ("path", "reach") if any(t.kind == k for t in suite.tasks)]
        fig, axes = plt.subplots(1, len(kinds), figsize=(6.5 * len(kinds), 4.2), squeeze=False)
        for ax, kind in zip(axes[0], kinds, strict=True):
            grouped(kind, ax, key, how, log, label)
            ax.set_title(f"{kind} tasks")
        fig.tight_layout()
        f = out / f"{name}.png"
        fig.savefig(f, dpi=110)
        plt.close(fig)
        files.append(str(f))
    if any(t.kind == "reach" for t in suite.tasks):
        fig, ax = plt.subplots(figsize=(6.5, 4.2))
        grouped(
            "reach",
            ax,
            "goal_adjustments",
            "all",
            True,
            "goal adjustments (bar: median; x: failed run)",
        )
        ax.set_title("choosing the goal configuration (paper section VI)")
        fig.tight_layout()
        f = out / "goal_adjustments.png"
        fig.savefig(f, dpi=110)
        plt.close(fig)
        files.append(str(f))
    if any(t.kind == "path" for t in suite.tasks):
        fig, ax = plt.subplots(figsize=(6.5, 4.2))
        grouped("path", ax, "tool_dev_mm", "success", True, "max tool deviation [mm] (successes)")
        ax.set_title("tool deviation from the required path")
        fig.tight_layout()
        f = out / "tool_deviation.png"
        fig.savefig(f, dpi=110)
        plt.close(fig)
        files.append(str(f))
    return files


# --------------------------------------------------------------------------------------------
# command line


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="bench_compare.py",
        description="Arm-angle planner vs 7-D joint-space baselines on shared scenes.",
    )
    p.add_argument(
        "suite",
        nargs="?",
        default=None,
        help="benchmark suite YAML (default: configs/benchmarks/default.yaml)",
    )
    p.add_argument("--quick", action="store_true", help="the suite's CI-sized subset")
    p.add_argument("--workers", type=int, default=1, help="worker processes (default 1)")
    p.add_argument("--out", type=Path, default=Path("out/bench"), help="output folder")
    p.add_argument("--seeds", type=int, default=None, help="override: seeds 0..N-1")
    p.add_argument("--tasks", default=None, help="comma-separated task names")
    p.add_argument("--methods", default=None, help="comma-separated method names")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument("--no-progress", action="store_true", help="no progress output")
    p.add_argument("--verbose", action="store_true", help="show library warnings")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)
    levels = _quiet_logging(args.verbose)
    try:
        return _main(args)
    finally:
        _restore_logging(levels)


def _main(args: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    try:
        if args.workers < 1:
            raise _err("--workers", f"expected at least 1, got {args.workers}")
        if args.seeds is not None and args.seeds < 1:
            raise _err("--seeds", f"expected at least 1, got {args.seeds}")
        if args.suite is None:
            from planner.core.data import data_path

            suite_path = data_path(*DEFAULT_SUITE)
        else:
            suite_path = Path(args.suite)
        suite = load_suite(suite_path)
        suite, jobs = select(
            suite,
            quick=args.quick,
            seeds=args.seeds,
            tasks=args.tasks.split(",") if args.tasks else None,
            methods=args.methods.split(",") if args.methods else None,
        )
        if not jobs:
            raise _err("--methods", "no job left to run")
        # Build every task's models once here: a bad start configuration fails fast.
        for t in suite.tasks:
            task_context(t)
        _CONTEXTS.clear()
    except PlannerError as exc:
        print(f"bench_compare: {exc}", file=sys.stderr)
        return 2
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    rows = _sort_rows(
        run_jobs(suite, jobs, args.workers, not args.no_progress, args.verbose), suite
    )
    wall = time.perf_counter() - t0
    write_csv(rows, out / "results.csv")
    env = environment()
    plots = [] if args.no_plots else write_plots(rows, suite, out)
    command = shlex.join(["python", "scripts/bench_compare.py", *args.argv])
    write_markdown(
        rows,
        suite,
        out / "results.md",
        command=command,
        env=env,
        wall_s=wall,
        workers=args.workers,
        plots=plots,
    )
    (out / "environment.json").write_text(
        json.dumps(
            dict(
                env,
                command=command,
                wall_time_s=round(wall, 1),
                workers=args.workers,
                suite=str(suite.source),
                jobs=len(jobs),
            ),
            indent=2,
        )
        + "\n"
    )
    n_ok = sum(bool(r["success"]) for r in rows)
    print(
        f"{len(rows)} runs ({n_ok} successful) in {wall:.1f} s -> {out}/results.csv, "
        f"results.md" + (", plots" if plots else "")
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
