"""Compare OMPL planners for the reach's joint-space motion on the benchmark's reach tasks.

Every planner gets the same goal configuration (chosen from the exact feasible arm-angle set,
as ``armangle+RRTConnect`` in scripts/bench_compare.py), the same start, collision model,
motion check, range and time limit, and its result is timed by toppra and checked at every
control step exactly as bench_compare checks every method (``bench.runners.run_job``). The
planners are those of `planner.planning.motion.joint_motion.JOINT_PLANNERS` that the installed
OMPL bindings have; the jobs run interleaved (seed by seed, task by task, planner by planner)
in this process, so that the machine's load hits every planner alike. The asymptotically
optimal planners (RRTstar, BITstar) use their whole time limit by design: they are run with
``--optimal-time-limit`` (default 1 s) instead, which the table states.

Run:  python scripts/bench_reach_planners.py [SUITE.yaml] [--seeds 10] [--tasks a,b]
                                             [--planners RRTConnect,BKPIECE1,...]
                                             [--optimal-time-limit 1.0] [--markdown PATH]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

from bench.machine import machine_info, print_machine
from bench.runners import RUNNERS, _reach_runner, quiet_logging
from bench.suite import DEFAULT_SUITE, REACH_METHODS, load_suite

from planner.planning.motion.joint_motion import JOINT_PLANNERS

#: Planners that optimise until their time limit ends.
OPTIMAL = ("RRTstar", "BITstar")


def _available() -> list[str]:
    import ompl.geometric as og

    return [p for p in JOINT_PLANNERS if hasattr(og, p)]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("suite", nargs="?", default=None, help="suite YAML (default: the default)")
    ap.add_argument("--seeds", type=int, default=10, help="seeds 0..N-1 per task and planner")
    ap.add_argument("--tasks", default=None, help="comma-separated reach tasks (default: all)")
    ap.add_argument("--planners", default=None, help="comma-separated OMPL planners")
    ap.add_argument("--optimal-time-limit", type=float, default=1.0,
                    help="time limit [s] of RRTstar and BITstar")  # fmt: skip
    ap.add_argument("--markdown", type=Path, help="append the table here")
    args = ap.parse_args(argv)
    from bench import runners

    from planner.core.data import data_path

    levels = quiet_logging(False)
    suite = load_suite(Path(args.suite) if args.suite else data_path(*DEFAULT_SUITE))
    planners = args.planners.split(",") if args.planners else _available()
    tasks = [t for t in suite.tasks if t.kind == "reach"]
    if args.tasks:
        tasks = [t for t in tasks if t.name in args.tasks.split(",")]
    methods = [f"armangle+{p}" for p in planners]
    for p, m in zip(planners, methods, strict=True):
        RUNNERS.setdefault(m, _reach_runner("armangle", p))
    info = machine_info()
    print_machine(info)
    load0 = os.getloadavg()[0]
    runners.init_worker(suite)  # once: the task models are built once and shared
    rows: list[dict[str, Any]] = []
    t0 = time.perf_counter()
    for seed in range(args.seeds):
        for task in tasks:
            for p, m in zip(planners, methods, strict=True):
                limit = args.optimal_time_limit if p in OPTIMAL else suite.time_limit
                s = replace(suite, time_limit=limit, reach_methods=(*REACH_METHODS, m))
                runners._SUITE[0] = s
                rows.append(runners.run_job((task.name, m, seed)))
                r = rows[-1]
                print(f"{task.name} {p} seed {seed}: {r['success']} {r['planning_time_s']:.3f} s",
                      file=sys.stderr, flush=True)  # fmt: skip
    wall = time.perf_counter() - t0
    out = [
        f"`python scripts/bench_reach_planners.py {' '.join(argv or sys.argv[1:])}`, "
        f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {info.get('platform', '?')}, "
        f"load average (1 min) {load0:.2f} at the start, {os.getloadavg()[0]:.2f} at the end; "
        f"{len(rows)} runs in {wall:.0f} s. Time limit {suite.time_limit:g} s "
        f"({args.optimal_time_limit:g} s for {', '.join(OPTIMAL)}), range "
        f"{suite.baselines.ompl_range} rad. Time: goal + motion + timing, as bench_compare's "
        "planning time; length: joint-space path length [rad]; duration: the "
        "timed trajectory [s].",
        "",
        "| task | planner | success | median time [s] | p90 time [s] | median length [rad] "
        "| median duration [s] |",
        "|---|---|---:|---:|---:|---:|---:|",
    ]
    for task in tasks:
        for p, m in zip(planners, methods, strict=True):
            rs = [r for r in rows if r["task"] == task.name and r["method"] == m]
            ok = [r for r in rs if r["success"]]
            times = sorted(r["planning_time_s"] for r in rs)
            p90 = times[min(len(times) - 1, int(0.9 * len(times)))] if times else float("nan")

            def med(key: str, ok: list[dict[str, Any]] = ok) -> str:
                vals = [r[key] for r in ok if r.get(key) is not None]
                return f"{statistics.median(vals):.2f}" if vals else "-"

            med_t = f"{statistics.median(times):.3f}" if times else "-"
            out.append(
                f"| {task.name} | {p} | {len(ok)}/{len(rs)} | {med_t} | {p90:.3f} | "
                f"{med('joint_path_length_rad')} | {med('duration_s')} |"
            )
    print("\n".join(out))
    if args.markdown:
        with open(args.markdown, "a") as f:
            f.write("\n".join(out) + "\n\n")
    runners.restore_logging(levels)
    return 0


if __name__ == "__main__":
    sys.exit(main())
