"""Benchmark report: results.csv and the markdown tables, failures and parameters."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

from bench.context import DENSIFY_STEP
from bench.metrics import COLUMNS, DENSE_SAMPLES, STEP_SAMPLES, stat, summarize, values
from bench.suite import PATH_METHODS, REACH_METHODS, Suite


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


def sort_rows(rows: list[dict[str, Any]], suite: Suite) -> list[dict[str, Any]]:
    order_t = {t.name: i for i, t in enumerate(suite.tasks)}
    order_m = {m: i for i, m in enumerate(PATH_METHODS + REACH_METHODS)}
    return sorted(rows, key=lambda r: (order_t[r["task"]], order_m[r["method"]], r["seed"]))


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
            stat(values(rs, "planning_time_s"), "median", "{:.3f}"),
            stat(values(rs, "adjustments"), "median", "{:.0f}"),
            stat(values(rs, "coal_queries"), "median", "{:.0f}"),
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
        "each; for `armangle` and `armangle-feasible` on paths: the feasibility-map slices) + "
        "configurations collision-checked, i.e. passed to the collision model (counted by "
        "wrapping it: `bench.counting.CountingCollision`; configurations outside the joint "
        "limits are rejected first and not counted; for the `armangle` methods on paths: every "
        "configuration `plan_scene` collision-checked, the in-limit (s, Ψ) states of its search "
        "and its final check of the control steps). "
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
        *_tracik_params(suite),
        *_mplib_params(suite),
        *_pyroboplan_params(suite),
        "",
    ]
    path.write_text("\n".join(parts))


def _params(cls_name: str, overrides: dict[str, Any]) -> str:
    from dataclasses import asdict

    from bench.greedy import GreedyParams
    from bench.ladder import LadderParams
    from bench.tracik import TracIKParams

    classes = {"LadderParams": LadderParams, "GreedyParams": GreedyParams}
    classes["TracIKParams"] = TracIKParams
    p = asdict(classes[cls_name](**overrides))
    return ", ".join(f"{k} {v}" for k, v in p.items())


def _tracik_params(suite: Suite) -> list[str]:
    """The tracik method's parameters (when it ran)."""
    if "tracik" not in suite.path_methods:
        return []
    from importlib.metadata import PackageNotFoundError, version

    try:
        ver = f"pytracik {version('pytracik')}"
    except PackageNotFoundError:
        ver = "pytracik not installed"
    b = suite.baselines
    return [
        f"- tracik ({ver}, SolveType.Speed, joints {b.ik_limit_margin} rad inside their limits, "
        f"the same C++ collision check): {_params('TracIKParams', b.tracik)}."
    ]


def _mplib_params(suite: Suite) -> list[str]:
    """The mplib methods' parameters (when they ran)."""
    if "mplib" not in suite.reach_methods and "mplib-screw" not in suite.path_methods:
        return []
    from bench.mplib_runners import SCREW
    from bench.mplib_venv import MPLIB_VERSION

    rng = suite.baselines.ompl_range
    return [
        f"- mplib {MPLIB_VERSION} (its own venv, FCL collision checks, no clearance margin): "
        "the obstacles grown by the scene's margin (`bench.mplib_shapes`); its joint paths are "
        "checked by the project (limits, tool on the path) and timed and verified like every "
        "other method's. `mplib`: plan_pose from the start (its IK: 20 attempts; RRTConnect, "
        f"range {rng if rng is not None else 0.1} rad, {suite.time_limit:g} s). `mplib-screw`: "
        f"plan_screw (qpos_step {SCREW.qpos_step} rad) chained through path poses at most "
        f"{SCREW.step_m} m / {SCREW.step_rad} rad apart, from the project's start at the first "
        f"pose; the tool within {1e3 * SCREW.tol_m:g} mm / {SCREW.tol_rad} rad of the path at "
        "every mplib waypoint. Its counts: mplib's IK attempts and the collision checks made "
        "from Python (OMPL's own state checks are not visible)."
    ]


def _pyroboplan_params(suite: Suite) -> list[str]:
    """The pyroboplan methods' parameters (when they ran)."""
    if (
        "pyroboplan-rrtconnect" not in suite.reach_methods
        and "pyroboplan-cartesian" not in suite.path_methods
    ):
        return []
    from bench import pyroboplan_peer as pp
    from bench.mplib_runners import SCREW

    return [
        f"- pyroboplan {pp.PYROBOPLAN_VERSION} (its own venv, Pinocchio + coal binary checks): "
        "the obstacles grown by the margin as for mplib; checked, timed and verified like every "
        "other method's paths. `pyroboplan-rrtconnect`: DifferentialIk for the goal from the "
        f"start ({pp.IK_RETRIES} random restarts), RRTPlanner with RRT-Connect (bidirectional, "
        f"connection distance {pp.MAX_CONNECTION} rad, edge check step {pp.MAX_STEP} rad, "
        f"{suite.time_limit:g} s), no shortcutting (its shortcut_path does not check the "
        "segments). `pyroboplan-cartesian`: CartesianPlanner through path poses at most "
        f"{pp.STEP_M} m / {pp.STEP_RAD} rad apart, sampled every {pp.DT} s at "
        f"{pp.LINEAR_VELOCITY} m/s / {pp.ANGULAR_VELOCITY} rad/s (one collision-checked "
        "differential-IK solve per sample, no restarts), from the project's start; the tool "
        f"within {1e3 * SCREW.tol_m:g} mm / {SCREW.tol_rad} rad of the path at every sample."
    ]
