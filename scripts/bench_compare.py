"""Benchmark the arm-angle planner against the usual 7-D joint-space approach, in one run.

Every method runs on the same scenes with the same coal collision model (one
`CollisionModel.from_scene` per scene, shared by all methods; every yes/no check of a joint
vector, the planner's and the 7-D baselines' alike, goes through its C++ check
`CollisionModel.free_q`), the same URDF joint limits and the same velocity / acceleration limits;
each joint path is timed with toppra and checked at every control step by the same clearance
query.

Methods (see the ``bench`` package for the baselines' details and parameters):

path tasks (follow the scene's Cartesian tool path)
    armangle               ``planner.app.pipeline.plan_scene``: feasible (s, Ψ) maps + OMPL search
    ladder                 sampled numerical-IK solutions per waypoint + DP (Descartes-style)
    greedy                 greedy seeded numerical IK with a jump threshold (computeCartesianPath)
    tracik                 the same greedy steps on TRAC-IK (C++, PyPI pytracik): the MoveIt-style
                           peer (computeCartesianPath with the TRAC-IK plugin)
    mplib-screw            mplib's plan_screw (C++ peer) chained along the path
reach tasks (move from a start configuration to a goal pose among obstacles)
    armangle+RRTConnect    goal from the exact feasible Ψ set, approach by 7-D RRTConnect
    numik+RRTConnect       goal by numerical IK seeded with the start, rejection loop; RRTConnect
    numik+BKPIECE1         the same goal loop; BKPIECE1
    numik-random+RRTConnect  numerical IK from random starts only (the paper's conventional
                           method), rejection loop; RRTConnect
    mplib                  mplib's plan_pose (C++ peer: its IK, OMPL RRTConnect, FCL)

The mplib methods run in a venv of their own (mplib pins numpy < 2), made on first use at
--mplib-venv, $PLANNER_BENCH_MPLIB_VENV or ~/.cache/planner-bench/mplib-venv (pip install mplib,
2-3 min once), through a JSON-lines worker (bench/mplib_worker.py); mplib plans among the
obstacles grown by the margin (it has none) and every result it returns is checked by the
project (joint limits, tool on the path, then the trajectory checks below) before it counts.
`--peers none` leaves them out with a one-line notice.

Adjustments (the paper's section VI count) are solve-and-judge operations: numerical-IK attempts
+ exact feasible-set computations + configurations collision-checked (for armangle on path
tasks: feasibility-map slices + the configurations `plan_scene` passed to the collision model,
i.e. the in-limit (s, Ψ) states its search checked and its final check of the control steps).
All work is counted by wrapping the shared collision model in ``bench.counting.CountingCollision``
(configurations = rows passed to ``clearance_q`` and ``free_q``, and the rows a motion check's
``first_collision_q`` checked, up to its first collision; a configuration outside the joint
limits is rejected before it reaches the model and is not counted);
``coal_queries`` counts the coal distance queries behind all of them, the final trajectory check
included.

Run:
    python scripts/bench_compare.py [SUITE.yaml] [--quick] [--workers N] [--ray ADDRESS] [--out DIR]
        [--seeds N] [--tasks a,b] [--methods a,b] [--no-plots] [--no-progress]
        [--peers mplib|none] [--mplib-venv DIR]

Writes DIR/results.csv (one row per method x task x seed), DIR/results.md (tables, the command,
the machine), DIR/*.png (success, planning time, adjustments, tool deviation) and
DIR/environment.json. Exit status: 0 done (failed plans are results), 2 bad input, 1 a bug.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from bench.jobs import run_jobs
from bench.machine import environment
from bench.metrics import ALWAYS_NUMERIC, COLUMNS, SUCCESS_NUMERIC, summarize
from bench.mplib_peer import prepare_peers
from bench.plots import write_plots
from bench.report import sort_rows, write_csv, write_markdown
from bench.runners import clear_contexts, quiet_logging, restore_logging, task_context
from bench.suite import (
    DEFAULT_SUITE,
    PATH_METHODS,
    REACH_METHODS,
    load_suite,
    select,
    suite_error,
)

from planner.app.batch.runner import check_ray_address
from planner.errors import PlannerError

__all__ = [
    "ALWAYS_NUMERIC",
    "COLUMNS",
    "PATH_METHODS",
    "REACH_METHODS",
    "SUCCESS_NUMERIC",
    "environment",
    "load_suite",
    "main",
    "select",
    "summarize",
    "write_csv",
    "write_markdown",
]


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
    p.add_argument(
        "--ray",
        metavar="ADDRESS",
        default=None,
        help="run the jobs on Ray (auto, ray://HOST:PORT or HOST:PORT; the cluster extra)",
    )
    p.add_argument("--out", type=Path, default=Path("out/bench"), help="output folder")
    p.add_argument("--seeds", type=int, default=None, help="override: seeds 0..N-1")
    p.add_argument("--tasks", default=None, help="comma-separated task names")
    p.add_argument("--methods", default=None, help="comma-separated method names")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument("--no-progress", action="store_true", help="no progress output")
    p.add_argument("--verbose", action="store_true", help="show library warnings")
    p.add_argument(
        "--peers",
        default="mplib",
        help="peer planners run in environments of their own: mplib (default) or none",
    )
    p.add_argument(
        "--mplib-venv",
        type=Path,
        default=None,
        help="the mplib venv (default $PLANNER_BENCH_MPLIB_VENV or "
        "~/.cache/planner-bench/mplib-venv; made on first use)",
    )
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)
    levels = quiet_logging(args.verbose)
    try:
        return _main(args)
    finally:
        restore_logging(levels)


def _main(args: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    try:
        if args.workers < 1:
            raise suite_error("--workers", f"expected at least 1, got {args.workers}")
        if args.ray is not None:
            check_ray_address(args.ray)
        if args.seeds is not None and args.seeds < 1:
            raise suite_error("--seeds", f"expected at least 1, got {args.seeds}")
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
        suite, jobs = prepare_peers(
            suite,
            jobs,
            args.peers,
            args.mplib_venv,
            lambda m: print(m, file=sys.stderr),
            keep=args.workers <= 1,
        )
        if not jobs:
            raise suite_error("--methods", "no job left to run")
        # Build every task's models once here: a bad start configuration fails fast.
        for t in suite.tasks:
            task_context(t)
        clear_contexts()
    except PlannerError as exc:
        print(f"bench_compare: {exc}", file=sys.stderr)
        return 2
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    try:
        rows = run_jobs(suite, jobs, args.workers, not args.no_progress, args.verbose, args.ray)
    except PlannerError as exc:  # Ray missing or not reachable
        print(f"bench_compare: {exc}", file=sys.stderr)
        return 2
    rows = sort_rows(rows, suite)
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
                ray=args.ray,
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
