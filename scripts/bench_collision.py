"""Benchmark the certified collision-free Ψ scan against the paper's uniform discretisation.

For every (pose, GC) of the table-top and shelf scenes (poses at evenly spaced s along each
scene's task path, all 8 configurations), in one run on this machine:

* the certified scan (`CollisionModel.collision_free`, boundaries to 1e-4 rad, whole circle):
  wall time per (pose, GC) (best of `--repeat`) and coal distance queries;
* the uniform scan of the paper (`bench.scan.uniform_scan`, 3,600 samples, every pair that
  varies with Ψ at every sample): time and queries;
* how far the two sets differ (measure of the symmetric difference, which is at most about
  one uniform sample spacing per boundary, 1.7e-3 rad).

Targets: <= 5 ms per (pose, GC) and <= 10 % of the uniform scan's queries. Prints a markdown
table (and per-case rows with --detail).

Run:
    python scripts/bench_collision.py [--poses 20] [--repeat 3] [--detail] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from bench.machine import machine_info, print_machine
from bench.scan import uniform_scan

from planner.app.scene import load_scene
from planner.robot.ik import GC
from planner.sets.collision import CollisionModel

REPO = Path(__file__).resolve().parents[1]
SCENES = ("tabletop", "shelf")
TARGET_MS = 5.0
TARGET_QUERY_RATIO = 0.10
UNIFORM_SAMPLES = 3600
TOL = 1e-4


def bench_scene(name: str, n_poses: int, repeat: int) -> list[dict[str, Any]]:
    """One row per (pose, GC) of the scene's path."""
    scene = load_scene(REPO / "configs" / "scenes" / f"{name}.yaml")
    model = CollisionModel.from_scene(scene)
    if scene.task is None or scene.task.path is None:
        raise SystemExit(f"{name}: the scene has no task path")
    s_values = np.linspace(0.0, 1.0, n_poses)
    poses = scene.task.path.build().pose(s_values)
    rows = []
    for s, T in zip(s_values, poses, strict=True):
        for gc in GC.all():
            best = float("inf")
            for _ in range(repeat):
                t0 = time.perf_counter()
                res = model.collision_free(T, gc, tol=TOL)
                best = min(best, time.perf_counter() - t0)
            t0 = time.perf_counter()
            uni = uniform_scan(model, T, gc, UNIFORM_SAMPLES)
            t_uni = time.perf_counter() - t0
            diff = (res.free - uni.free).measure() + (uni.free - res.free).measure()
            rows.append(
                {
                    "scene": name,
                    "s": float(s),
                    "gc": list(gc),
                    "ms": best * 1e3,
                    "queries": res.stats.n_queries,
                    "samples": res.stats.n_samples,
                    "uniform_ms": t_uni * 1e3,
                    "uniform_queries": uni.stats.n_queries,
                    "free_measure": res.free.measure(),
                    "symmetric_difference": diff,
                    "pieces": len(res.free),
                }
            )
    return rows


def summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    ms = np.array([r["ms"] for r in rows])
    q = np.array([r["queries"] for r in rows], dtype=float)
    uq = np.array([r["uniform_queries"] for r in rows], dtype=float)
    ums = np.array([r["uniform_ms"] for r in rows])
    return {
        "cases": len(rows),
        "ms_median": float(np.median(ms)),
        "ms_mean": float(ms.mean()),
        "ms_p90": float(np.percentile(ms, 90)),
        "ms_max": float(ms.max()),
        "queries_mean": float(q.mean()),
        "queries_max": float(q.max()),
        "uniform_ms_mean": float(ums.mean()),
        "uniform_queries_mean": float(uq.mean()),
        "query_ratio_mean": float((q / uq).mean()),
        "query_ratio_max": float((q / uq).max()),
        "symdiff_max": float(max(r["symmetric_difference"] for r in rows)),
        "partly_blocked": int(sum(0.0 < r["free_measure"] < 2 * np.pi - 1e-9 for r in rows)),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--poses", type=int, default=20, help="poses along each path (x 8 GC)")
    ap.add_argument("--repeat", type=int, default=3, help="timing repeats (best is kept)")
    ap.add_argument("--detail", action="store_true", help="also print one row per case")
    ap.add_argument("--json", type=Path, help="write all numbers to this file")
    args = ap.parse_args(argv)
    if args.poses < 1 or args.repeat < 1:
        ap.error("--poses and --repeat must be >= 1")

    results = {name: bench_scene(name, args.poses, args.repeat) for name in SCENES}
    sums = {name: summary(rows) for name, rows in results.items()}
    print(
        f"# Collision-free Ψ sets: certified scan (tol {TOL:g} rad) vs uniform "
        f"{UNIFORM_SAMPLES}-sample scan\n"
    )
    print_machine(machine_info())
    print(
        "| scene | cases | partly blocked | ms median | ms mean | ms p90 | ms max | queries mean "
        "| uniform ms | uniform queries | query ratio mean / max | max sym. diff [rad] |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    ok = True
    for name, sm in sums.items():
        print(
            f"| {name} | {sm['cases']} | {sm['partly_blocked']} | {sm['ms_median']:.2f} | "
            f"{sm['ms_mean']:.2f} | {sm['ms_p90']:.2f} | {sm['ms_max']:.2f} | "
            f"{sm['queries_mean']:.0f} | {sm['uniform_ms_mean']:.0f} | "
            f"{sm['uniform_queries_mean']:.0f} | {100 * sm['query_ratio_mean']:.2f} % / "
            f"{100 * sm['query_ratio_max']:.2f} % | {sm['symdiff_max']:.1e} |"
        )
        ok &= sm["ms_mean"] <= TARGET_MS and sm["query_ratio_max"] <= TARGET_QUERY_RATIO
    print(
        f"\ntargets: mean <= {TARGET_MS:g} ms per (pose, GC), queries <= "
        f"{100 * TARGET_QUERY_RATIO:g} % of the uniform scan: {'met' if ok else 'NOT met'}"
    )
    if args.detail:
        print(
            "\n| scene | s | gc | ms | queries | samples | uniform queries | pieces | sym. diff |"
        )
        print("|---|---|---|---|---|---|---|---|---|")
        for rows in results.values():
            for r in rows:
                print(
                    f"| {r['scene']} | {r['s']:.3f} | {tuple(r['gc'])} | {r['ms']:.2f} | "
                    f"{r['queries']} | {r['samples']} | {r['uniform_queries']} | {r['pieces']} | "
                    f"{r['symmetric_difference']:.1e} |"
                )
    if args.json:
        args.json.write_text(json.dumps({"summary": sums, "rows": results}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
