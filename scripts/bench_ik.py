"""Benchmark the analytic arm-angle IK against ssik, Pinocchio FK and a numerical IK baseline.

Measures, on this machine and in one run, for the packaged KUKA LBR iiwa 14:

* against ssik (PyPI ``ssik``, C++; `bench.ssik_peer`), on the same poses, interleaved in one
  process: one-shot IK (pose + Ψ -> q: ours ``robot.ik``; ssik: build the pose's charts, one q),
  prepared per-pose calls (ours ``robot.self_motion(T).ik(psi, gc)``; ssik ``chart.q(t)``), a
  batch of 100,000 Ψ, and the in-limit Ψ sets per (pose, branch) (ours
  ``sm.joint_limit_intervals(gc)``; ssik ``chart.in_limits()``), both through ssik's public
  API and its native C++ objects; the answers are compared (same q, same sets) first;

* the analytic IK per call (scalar fast path, one pose and one Ψ) and per solve in a vectorised
  batch of 100,000 Ψ for one pose (and, for reference, vectorised over all poses);
* Pinocchio forward kinematics per call, the yardstick (``robot.fk`` and the bare
  ``pinocchio.framesForwardKinematics``);
* a full analytic solve per pose: for each of the 8 configurations the exact joint-limit Ψ set
  (``robot.joint_limit_intervals``), Ψ = the middle of its widest arc, the IK, and a check with
  Pinocchio FK (position and rotation error < 1e-9) and the joint limits; the first
  configuration that passes ends the solve. A 1-degree Ψ scan over the 8 configurations is
  measured beside it;
* the numerical baseline `bench.numik.numerical_ik` (Pinocchio damped-least-squares CLIK
  with joint limits and random restarts) on the same poses: success rate (within limits,
  1e-9 error) and time per solve.

Poses are the tip poses of joint vectors drawn uniformly within the limits (seeded), so every
pose has an in-limit solution. Times are medians over repeated runs (time.perf_counter).
For scale: TRAC-IK reports 99.84 % at 0.31 ms on the iiwa 14 (C++), KDL 37.6 % at 3.4 ms.

Run:
    python scripts/bench_ik.py [--poses 1000] [--peer-poses 200] [--set-poses 40] [--seed 0]
        [--repeats 5] [--peers-only] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin
from bench.ik_compare import Timing, peer_table, run_peers, startup
from bench.machine import machine_info, print_machine
from bench.numik import numerical_ik

from planner.robot.ik import GC
from planner.robot.model import Robot, load_robot

TOL = 1e-9
TARGET_SCALAR_US = 20.0
TARGET_BATCH_US = 0.5


def median_time(fn: Callable[[], object], repeats: int) -> Timing:
    """Median wall (perf_counter) and CPU (process_time) time [s] of fn() over `repeats` runs,
    after one warm-up run. CPU time is less disturbed by other processes on a busy machine."""
    fn()
    wall, cpu = [], []
    for _ in range(repeats):
        c0, t0 = time.process_time(), time.perf_counter()
        fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return Timing(float(np.median(wall)), float(np.median(cpu)))


def errors(robot: Robot, data: Any, fid: int, q: np.ndarray, T: np.ndarray) -> tuple[float, float]:
    """Position [m] and rotation [rad] error of Pinocchio FK of q against pose T (root frame)."""
    pin.framesForwardKinematics(robot.model, data, q)
    M = data.oMf[fid]
    dp = float(np.linalg.norm(M.translation - T[:3, 3]))
    dr = float(np.linalg.norm(pin.log3(M.rotation.T @ T[:3, :3])))
    return dp, dr


def analytic_solve(
    robot: Robot, data: Any, fid: int, T: np.ndarray
) -> tuple[np.ndarray | None, GC | None]:
    """One in-limit solution from the exact Ψ sets, checked with Pinocchio FK, and its GC.

    Returns (None, None) if no configuration yields one.
    """
    for gc in GC.all():
        s = robot.joint_limit_intervals(T, gc)
        if s.is_empty:
            continue
        psi = s.arc_midpoint()
        q = robot.ik(T, psi, gc)
        if robot.within_limits(q) and max(errors(robot, data, fid, q, T)) < TOL:
            return q, gc
    return None, None


def scan_solve(
    robot: Robot, data: Any, fid: int, T: np.ndarray, grid: np.ndarray
) -> np.ndarray | None:
    """One in-limit solution from a Ψ grid over the 8 configurations; None if none is found."""
    for gc in GC.all():
        q = robot.ik(T, grid, gc)
        ok = np.flatnonzero(robot.within_limits(q))
        if ok.size:
            qi = q[ok[ok.size // 2]]
            if max(errors(robot, data, fid, qi, T)) < TOL:
                return qi
    return None


def run(n_poses: int, seed: int, repeats: int, batch: int) -> dict[str, Any]:
    robot = load_robot()
    model = robot.model
    data = model.createData()
    fid = model.getFrameId(robot.tip_frame)
    rng = np.random.default_rng(seed)
    qs = rng.uniform(robot.lower, robot.upper, size=(n_poses, 7))
    Ts = [robot.fk(q) for q in qs]
    cfg = [robot.arm_angle(q) for q in qs]  # the generating (Ψ, GC) of each pose
    out: dict[str, Any] = {"poses": n_poses, "seed": seed, "repeats": repeats}

    # --- analytic IK, scalar: every pose at its own (Ψ, GC)
    def scalar_all() -> None:
        for T, (psi, gc) in zip(Ts, cfg, strict=True):
            robot.ik(T, psi, gc)

    out["analytic_scalar_us"], out["analytic_scalar_cpu_us"] = (
        median_time(scalar_all, repeats) / n_poses
    ).us()
    q_back = np.array([robot.ik(T, psi, gc) for T, (psi, gc) in zip(Ts, cfg, strict=True)])
    err = np.array([errors(robot, data, fid, q, T) for q, T in zip(q_back, Ts, strict=True)])
    out["analytic_scalar_max_pos_err_m"] = float(err[:, 0].max())
    out["analytic_scalar_max_rot_err_rad"] = float(err[:, 1].max())
    out["analytic_scalar_max_joint_diff_rad"] = float(
        np.max(np.abs(np.angle(np.exp(1j * (q_back - qs)))))
    )

    # --- analytic IK, vectorised: 100,000 Ψ for one pose (a few poses, median)
    grid = np.linspace(-math.pi, math.pi, batch, endpoint=False)
    per_solve: list[Timing] = []
    for T, (_, gc) in zip(Ts[:5], cfg[:5], strict=False):

        def one_batch(T: np.ndarray = T, gc: GC = gc) -> None:
            robot.ik(T, grid, gc)

        per_solve.append(median_time(one_batch, repeats) / batch)
    out["analytic_batch_size"] = batch
    out["analytic_batch_us"] = float(np.median([t.wall for t in per_solve])) * 1e6
    out["analytic_batch_cpu_us"] = float(np.median([t.cpu for t in per_solve])) * 1e6
    T_all = np.array(Ts)
    psi_all = np.array([c[0] for c in cfg])
    t = median_time(lambda: robot.ik_batch(T_all, psi_all, (1, 1, 1)), repeats)
    out["analytic_over_poses_us"], out["analytic_over_poses_cpu_us"] = (t / n_poses).us()

    # --- Pinocchio FK per call
    def fk_wrapped() -> None:
        for q in qs:
            robot.fk(q)

    def fk_raw() -> None:
        for q in qs:
            pin.framesForwardKinematics(model, data, q)

    out["pinocchio_fk_us"], out["pinocchio_fk_cpu_us"] = (
        median_time(fk_wrapped, repeats) / n_poses
    ).us()
    out["pinocchio_fk_raw_us"], out["pinocchio_fk_raw_cpu_us"] = (
        median_time(fk_raw, repeats) / n_poses
    ).us()

    # --- analytic full solve (exact Ψ sets) and the 1-degree scan
    sols = [analytic_solve(robot, data, fid, T) for T in Ts]
    ok = [q is not None and bool(robot.within_limits(q)) for q, _ in sols]
    out["analytic_solve_success"] = float(np.mean(ok))
    times = []
    for T in Ts:
        t0 = time.perf_counter()
        analytic_solve(robot, data, fid, T)
        times.append(time.perf_counter() - t0)
    t_total = median_time(lambda: [analytic_solve(robot, data, fid, T) for T in Ts], repeats)
    out["analytic_solve_ms_median"] = float(np.median(times)) * 1e3
    out["analytic_solve_ms_mean"] = t_total.wall / n_poses * 1e3
    out["analytic_solve_cpu_ms_mean"] = t_total.cpu / n_poses * 1e3
    t_sets = median_time(
        lambda: [robot.joint_limit_intervals(T, gc) for T in Ts for gc in GC.all()], 1
    )
    out["analytic_all8_sets_ms"] = t_sets.wall / n_poses * 1e3
    out["analytic_all8_sets_cpu_ms"] = t_sets.cpu / n_poses * 1e3
    grid1 = np.radians(np.arange(-180.0, 180.0, 1.0))
    t0 = time.perf_counter()
    scan = [scan_solve(robot, data, fid, T, grid1) for T in Ts]
    out["scan1deg_solve_ms_mean"] = (time.perf_counter() - t0) / n_poses * 1e3
    out["scan1deg_success"] = float(np.mean([q is not None for q in scan]))

    # --- numerical baseline on the same poses
    def numeric_all() -> list[Any]:
        g = np.random.default_rng(seed + 1)
        return [numerical_ik(robot, T, rng=g) for T in Ts]

    res = numeric_all()
    good = []
    for r, T in zip(res, Ts, strict=True):
        good.append(
            r.success
            and r.q is not None
            and bool(robot.within_limits(r.q))
            and max(errors(robot, data, fid, r.q, T)) < TOL
        )
    t_num = median_time(numeric_all, max(1, repeats // 2))
    solve_times = np.array([r.time_s for r in res])
    out["numerical_success"] = float(np.mean(good))
    out["numerical_ms_mean"] = t_num.wall / n_poses * 1e3
    out["numerical_cpu_ms_mean"] = t_num.cpu / n_poses * 1e3
    out["numerical_ms_median"] = float(np.median(solve_times)) * 1e3
    out["numerical_ms_p95"] = float(np.percentile(solve_times, 95)) * 1e3
    out["numerical_ms_max"] = float(solve_times.max()) * 1e3
    out["numerical_restarts_mean"] = float(np.mean([r.restarts for r in res]))
    out["numerical_restarts_max"] = int(max(r.restarts for r in res))
    out["numerical_iterations_mean"] = float(np.mean([r.iterations for r in res]))
    return out


def table(r: dict[str, Any]) -> str:
    """Markdown table of the results."""

    def ok(v: float, target: float) -> str:
        return "yes" if v <= target else "**no**"

    n = r["poses"]

    def wc(key: str, unit: str, digits: int) -> str:
        label = "µs" if unit == "us" else unit
        return f"{r[f'{key}_{unit}']:.{digits}f} {label} (CPU {r[f'{key}_cpu_{unit}']:.{digits}f})"

    err = max(r["analytic_scalar_max_pos_err_m"], r["analytic_scalar_max_rot_err_rad"])
    rows = [
        ("Analytic IK, scalar, per call", wc("analytic_scalar", "us", 2),
         f"<= {TARGET_SCALAR_US:g} µs", ok(r["analytic_scalar_us"], TARGET_SCALAR_US)),
        (f"Analytic IK, batch of {r['analytic_batch_size']:,} Ψ (one pose), per solve",
         wc("analytic_batch", "us", 3), f"<= {TARGET_BATCH_US:g} µs",
         ok(r["analytic_batch_us"], TARGET_BATCH_US)),
        (f"Analytic IK, batch over {n} poses (one Ψ each), per solve",
         wc("analytic_over_poses", "us", 3), "", ""),
        ("Pinocchio FK `robot.fk`, per call", wc("pinocchio_fk", "us", 2), "yardstick", ""),
        ("Pinocchio `framesForwardKinematics`, per call", wc("pinocchio_fk_raw", "us", 2),
         "yardstick", ""),
        ("Analytic IK round trip, max error (pos / rot)",
         f"{r['analytic_scalar_max_pos_err_m']:.1e} m / {r['analytic_scalar_max_rot_err_rad']:.1e}"
         " rad", "< 1e-9", ok(err, 1e-9)),
        ("Analytic solve (exact Ψ sets -> Ψ -> IK -> FK check): success",
         f"{100 * r['analytic_solve_success']:.2f} %", "100 %",
         "yes" if r["analytic_solve_success"] == 1.0 else "**no**"),
        ("Analytic solve: time per pose (median / mean)",
         f"{r['analytic_solve_ms_median']:.3f} / {r['analytic_solve_ms_mean']:.3f} ms "
         f"(CPU mean {r['analytic_solve_cpu_ms_mean']:.3f})", "", ""),
        ("Exact Ψ sets of all 8 GC, per pose", wc("analytic_all8_sets", "ms", 3), "", ""),
        ("Analytic 1° Ψ scan over 8 GC: success / mean time",
         f"{100 * r['scan1deg_success']:.2f} % / {r['scan1deg_solve_ms_mean']:.3f} ms", "", ""),
        ("Numerical CLIK (DLS, limits, restarts): success",
         f"{100 * r['numerical_success']:.2f} %", "100 %",
         "yes" if r["numerical_success"] == 1.0 else "**no**"),
        ("Numerical CLIK: time per solve (median / mean / p95 / max)",
         f"{r['numerical_ms_median']:.3f} / {r['numerical_ms_mean']:.3f} / "
         f"{r['numerical_ms_p95']:.3f} / {r['numerical_ms_max']:.2f} ms "
         f"(CPU mean {r['numerical_cpu_ms_mean']:.3f})", "", ""),
        ("Numerical CLIK: restarts (mean / max), iterations (mean)",
         f"{r['numerical_restarts_mean']:.3f} / {r['numerical_restarts_max']}, "
         f"{r['numerical_iterations_mean']:.1f}", "", ""),
        ("TRAC-IK (C++, iiwa 14, published)", "99.84 % at 0.31 ms", "reference", ""),
        ("KDL (C++, iiwa 14, published)", "37.6 % at 3.4 ms", "reference", ""),
    ]  # fmt: skip
    lines = [
        f"| Quantity ({n} poses, seed {r['seed']}) | Measured | Target | Met |",
        "|---|---|---|---|",
    ]
    lines += [f"| {a} | {b} | {c} | {d} |" for a, b, c, d in rows]
    lines.append(
        "\nTimes are wall-clock medians over repeats (perf_counter); CPU = process time, less "
        "disturbed by other processes. Targets are judged on wall time."
    )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--poses", type=int, default=1000, help="number of poses (default 1000)")
    parser.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    parser.add_argument("--repeats", type=int, default=5, help="timing repeats (default 5)")
    parser.add_argument("--batch", type=int, default=100_000, help="Ψ per vectorised batch")
    parser.add_argument("--peer-poses", type=int, default=200, help="poses against ssik")
    parser.add_argument("--set-poses", type=int, default=40, help="poses x 8 for the sets")
    parser.add_argument("--peers-only", action="store_true", help="only the ssik comparison")
    parser.add_argument(
        "--startup", action="store_true", help="also the one-time numba / kernel costs"
    )
    parser.add_argument("--json", metavar="PATH", help="also write the numbers as JSON")
    args = parser.parse_args()
    if min(args.poses, args.repeats, args.batch, args.peer_poses, args.set_poses) < 1:
        parser.error("--poses, --repeats, --batch, --peer-poses, --set-poses must be positive")
    if args.peer_poses < 5:
        parser.error("--peer-poses must be at least 5")
    info = machine_info()
    print_machine(info)
    t0 = time.perf_counter()
    robot = load_robot()
    res = run_peers(robot, args.peer_poses, args.set_poses, args.seed, args.repeats, args.batch)
    print(peer_table(res) + "\n")
    if not args.peers_only:
        res.update(run(args.poses, args.seed, args.repeats, args.batch))
        print(table(res))
    if args.startup:
        res.update(startup(3))
        print(
            f"\nOne-time costs (fresh processes): import numba "
            f"{res['startup_import_numba_s']:.2f} s; every kernel loaded from the on-disk cache "
            f"{res['startup_kernels_warm_s']:.2f} s (median of 3); compiled with an empty cache "
            f"(first run after installing) {res['startup_kernels_cold_s']:.1f} s."
        )
    res["load_average_1min_end"] = os.getloadavg()[0]
    res["wall_time_s"] = time.perf_counter() - t0
    print(f"Load average (1 min) at the end: {res['load_average_1min_end']}")
    print(f"\nTotal benchmark time: {res['wall_time_s']:.1f} s")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump({"machine": info, "results": res}, fh, indent=2)
        print(f"Wrote {args.json}")


if __name__ == "__main__":
    main()
