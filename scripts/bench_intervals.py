"""Benchmark the closed-form joint-limit Ψ sets against dense sampling of the same sets.

Measures, on this machine and in one run, for the packaged KUKA LBR iiwa 14:

* time per (pose, GC) of the closed-form set keeping all 7 joints within their limits
  (``robot.joint_limit_intervals``; target <= 100 µs);
* beside it, dense sampling of the same set: the vectorised IK at 3,600 and 36,000 uniform Ψ
  (``robot.ik(T, grid, gc)`` + ``robot.within_limits``), the in-limit samples turned into a set
  from their runs; its time per (pose, GC) and its Hausdorff distance to the exact set;
* how often a 64-sample uniform Ψ scan misses a feasible pose: (pose, GC) pairs whose exact set
  is non-empty but none of 64 uniform samples is within limits, and poses that have a feasible
  GC but whose 64-sample scan over all 8 GC finds nothing (16 and 32 samples too); also how many
  pairs have a narrow set (widest arc below the 64-sample spacing).

For scale: a public Python SRS solver reports about 45 ms for its exact feasible-swivel
resolver and notes that 16-64 uniform swivel samples miss narrow feasible arcs on 1-26 % of
poses. Poses are tip poses of joint vectors drawn uniformly within the limits (seeded).

Run:
    python scripts/bench_intervals.py [--poses 2000] [--dense-poses 50] [--seed 0] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import math
import time
from typing import Any

import numpy as np
from bench.machine import machine_info, print_machine

from planner.core.intervals import IntervalSet
from planner.robot.ik import GC
from planner.robot.model import Robot, load_robot

TARGET_CLOSED_FORM_US = 100.0
SCAN_SIZES = (16, 32, 64)


def uniform_grid(n: int) -> np.ndarray:
    """n uniform arm angles -pi + 2 pi k / n [rad]."""
    return -math.pi + (2.0 * math.pi / n) * np.arange(n)


def set_from_samples(grid: np.ndarray, ok: np.ndarray) -> IntervalSet:
    """The union of the closed runs [grid[i], grid[j]] of in-limit samples, joined across ±pi."""
    if ok.all():
        return IntervalSet.full()
    d = np.diff(ok.astype(np.int8), prepend=np.int8(0), append=np.int8(0))
    starts = np.flatnonzero(d == 1)
    ends = np.flatnonzero(d == -1) - 1
    lo = grid[starts]
    hi = grid[ends]
    if ok[0] and ok[-1]:  # the first run continues the last one across the seam
        hi[-1] = math.pi
    return IntervalSet(np.stack([lo, hi], axis=1))


def dense_set(robot: Robot, T: np.ndarray, gc: GC, grid: np.ndarray) -> IntervalSet:
    """Sampled joint-limit set: vectorised IK on the grid, classified by the limits."""
    return set_from_samples(grid, robot.within_limits(robot.ik(T, grid, gc)))


def arc_len(lo: float, hi: float) -> float:
    return hi - lo if lo <= hi else hi - lo + 2.0 * math.pi


def run(n_poses: int, n_dense: int, seed: int, repeats: int) -> dict[str, Any]:
    robot = load_robot()
    rng = np.random.default_rng(seed)
    qs = rng.uniform(robot.lower, robot.upper, size=(n_poses, 7))
    Ts = np.array([robot.fk(q) for q in qs])
    gcs = GC.all()
    out: dict[str, Any] = {"poses": n_poses, "dense_poses": n_dense, "seed": seed}

    # --- closed form: all poses x 8 GC, timed per call and in bulk (after a warm-up call that
    # fills the robot's cached limit arcs)
    robot.joint_limit_intervals(Ts[0], gcs[0])
    exact: list[list[IntervalSet]] = []
    per_call = np.empty((n_poses, 8))
    for i, T in enumerate(Ts):
        row = []
        for k, gc in enumerate(gcs):
            t0 = time.perf_counter()
            s = robot.joint_limit_intervals(T, gc)
            per_call[i, k] = time.perf_counter() - t0
            row.append(s)
        exact.append(row)
    bulk, bulk_cpu = [], []
    sub = Ts[: min(n_poses, 500)]
    for _ in range(repeats):
        c0, t0 = time.process_time(), time.perf_counter()
        for T in sub:
            for gc in gcs:
                robot.joint_limit_intervals(T, gc)
        bulk.append((time.perf_counter() - t0) / (len(sub) * 8))
        bulk_cpu.append((time.process_time() - c0) / (len(sub) * 8))
    out["closed_form_us_median_call"] = float(np.median(per_call)) * 1e6
    out["closed_form_us_mean"] = float(np.median(bulk)) * 1e6
    out["closed_form_cpu_us_mean"] = float(np.median(bulk_cpu)) * 1e6
    out["closed_form_us_p95"] = float(np.percentile(per_call, 95)) * 1e6
    out["closed_form_us_max"] = float(per_call.max()) * 1e6

    # --- dense sampling of the same sets on the first n_dense poses
    for n in (3600, 36000):
        grid = uniform_grid(n)
        times, haus, arcs_differ = [], [], 0
        reps = repeats if n <= 3600 else 1
        for i in range(n_dense):
            for k, gc in enumerate(gcs):
                best = math.inf
                for _ in range(reps):
                    t0 = time.perf_counter()
                    s = dense_set(robot, Ts[i], gc, grid)
                    best = min(best, time.perf_counter() - t0)
                times.append(best)
                e = exact[i][k]
                if e.is_empty or s.is_empty:
                    haus.append(0.0 if e.is_empty and s.is_empty else math.inf)
                else:
                    haus.append(e.hausdorff(s))
                arcs_differ += len(e.arcs()) != len(s.arcs())
        h = np.array(haus)
        out[f"dense{n}_us_median"] = float(np.median(times)) * 1e6
        out[f"dense{n}_us_mean"] = float(np.mean(times)) * 1e6
        out[f"dense{n}_hausdorff_max_rad"] = float(h.max())
        out[f"dense{n}_hausdorff_median_rad"] = float(np.median(h))
        out[f"dense{n}_spacing_rad"] = 2.0 * math.pi / n
        out[f"dense{n}_arc_count_differs"] = int(arcs_differ)
        out[f"dense{n}_pairs"] = n_dense * 8

    # --- how often a coarse uniform scan misses a feasible (pose, GC) / pose
    nonempty = np.array([[not s.is_empty for s in row] for row in exact])
    widest = np.array([[arc_len(*s.widest()) if s else 0.0 for s in row] for row in exact])
    out["pairs"] = int(nonempty.size)
    out["pairs_nonempty"] = int(nonempty.sum())
    out["poses_feasible"] = int(nonempty.any(axis=1).sum())
    h64 = 2.0 * math.pi / 64
    out["pairs_narrow"] = int((nonempty & (widest < h64)).sum())
    out["poses_narrow"] = int(
        (nonempty.any(axis=1) & (np.where(nonempty, widest, 0.0).max(axis=1) < h64)).sum()
    )
    for n in SCAN_SIZES:
        grid = uniform_grid(n)
        hit = np.empty((n_poses, 8), dtype=bool)
        psi = np.broadcast_to(grid, (n_poses, n))
        t0 = time.perf_counter()
        for k, gc in enumerate(gcs):
            q = robot.ik_batch(Ts, psi, gc)
            hit[:, k] = robot.within_limits(q).any(axis=1)
        t_scan = time.perf_counter() - t0
        miss_pairs = nonempty & ~hit
        miss_poses = nonempty.any(axis=1) & ~hit.any(axis=1)
        out[f"scan{n}_false_hits"] = int((hit & ~nonempty).sum())  # must be 0
        out[f"scan{n}_miss_pairs"] = int(miss_pairs.sum())
        out[f"scan{n}_miss_pairs_frac"] = float(miss_pairs.sum() / max(1, nonempty.sum()))
        out[f"scan{n}_miss_poses"] = int(miss_poses.sum())
        out[f"scan{n}_miss_poses_frac"] = float(
            miss_poses.sum() / max(1, nonempty.any(axis=1).sum())
        )
        out[f"scan{n}_missed_widest_max_rad"] = float(widest[miss_pairs].max(initial=0.0))
        out[f"scan{n}_us_per_pair"] = t_scan / (n_poses * 8) * 1e6
    return out


def table(r: dict[str, Any]) -> str:
    """Markdown tables of the results."""
    cf = r["closed_form_us_mean"]
    lines = [
        f"| Per (pose, GC), all 7 joints (seed {r['seed']}) | Time | Max error vs exact "
        "(Hausdorff) | Arc count differs |",
        "|---|---|---|---|",
        f"| Closed form, {r['poses']} poses x 8 GC (mean / median call / p95 / max) | "
        f"{cf:.1f} / {r['closed_form_us_median_call']:.1f} / {r['closed_form_us_p95']:.1f} / "
        f"{r['closed_form_us_max']:.0f} µs, CPU mean {r['closed_form_cpu_us_mean']:.1f} µs "
        f"(target <= {TARGET_CLOSED_FORM_US:g} µs: "
        f"{'met' if cf <= TARGET_CLOSED_FORM_US else '**not met**'}) | exact | - |",
    ]
    for n in (3600, 36000):
        lines.append(
            f"| Dense sampling, {n:,} Ψ, {r['dense_poses']} poses x 8 GC (median / mean) | "
            f"{r[f'dense{n}_us_median'] / 1e3:.2f} / {r[f'dense{n}_us_mean'] / 1e3:.2f} ms "
            f"({r[f'dense{n}_us_median'] / r['closed_form_us_median_call']:.0f}x) | "
            f"{r[f'dense{n}_hausdorff_max_rad']:.2e} rad (spacing "
            f"{r[f'dense{n}_spacing_rad']:.2e}) | {r[f'dense{n}_arc_count_differs']} of "
            f"{r[f'dense{n}_pairs']} |"
        )
    lines += [
        "",
        "A Hausdorff distance above the sample spacing means the samples missed a narrow arc "
        "or gap of the exact set (then the arc count differs too). Times are wall clock; the "
        "closed-form mean is the median of repeated bulk runs over 500 poses x 8 GC.",
        "",
        f"| Uniform Ψ scan, {r['poses']} poses x 8 GC | Missed (pose, GC) with a non-empty "
        "set | Missed feasible poses (all 8 GC scanned) | Widest missed arc | False hits | "
        "Time per (pose, GC) |",
        "|---|---|---|---|---|---|",
    ]
    for n in SCAN_SIZES:
        lines.append(
            f"| {n} samples | {r[f'scan{n}_miss_pairs']} of {r['pairs_nonempty']} "
            f"({100 * r[f'scan{n}_miss_pairs_frac']:.3f} %) | {r[f'scan{n}_miss_poses']} of "
            f"{r['poses_feasible']} ({100 * r[f'scan{n}_miss_poses_frac']:.3f} %) | "
            f"{math.degrees(r[f'scan{n}_missed_widest_max_rad']):.2f}° | "
            f"{r[f'scan{n}_false_hits']} | {r[f'scan{n}_us_per_pair']:.1f} µs |"
        )
    lines += [
        "",
        f"Narrow sets (widest arc < 360°/64 = 5.63°): {r['pairs_narrow']} of "
        f"{r['pairs_nonempty']} non-empty (pose, GC) pairs; {r['poses_narrow']} of "
        f"{r['poses_feasible']} feasible poses have no arc at least that wide in any GC. "
        f"Non-empty pairs: {r['pairs_nonempty']} of {r['pairs']}.",
        "Reference (published, public Python SRS solver): exact feasible-swivel resolver about "
        "45 ms; 16-64 uniform swivel samples miss narrow feasible arcs on 1-26 % of poses.",
    ]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--poses", type=int, default=2000, help="poses for the scan miss rate")
    parser.add_argument(
        "--dense-poses", type=int, default=50, help="poses (x 8 GC) for dense sampling"
    )
    parser.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    parser.add_argument("--repeats", type=int, default=3, help="timing repeats (default 3)")
    parser.add_argument("--json", metavar="PATH", help="also write the numbers as JSON")
    args = parser.parse_args()
    if args.poses < 1 or args.repeats < 1 or not 1 <= args.dense_poses <= args.poses:
        parser.error("need --poses >= 1, --repeats >= 1 and 1 <= --dense-poses <= --poses")
    info = machine_info()
    print_machine(info)
    t0 = time.perf_counter()
    res = run(args.poses, args.dense_poses, args.seed, args.repeats)
    res["wall_time_s"] = time.perf_counter() - t0
    print(table(res))
    print(f"\nTotal benchmark time: {res['wall_time_s']:.1f} s")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump({"machine": info, "results": res}, fh, indent=2)
        print(f"Wrote {args.json}")


if __name__ == "__main__":
    main()
