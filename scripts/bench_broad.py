"""Benchmark the collision broad phase: ``free_q`` and whole plans with and without it.

For the scenes given (default: default, tabletop, shelf), on random in-limit joint vectors:
``CollisionModel.free_q`` with the compiled broad phase (`planner.sets.collision.broad`) and
without it (the C++ check alone), interleaved, the median of ``--repeat`` runs per batch, and the
share of configurations the broad phase decides; then ``plan_scene`` of the plan scenes
(default: tabletop_reach, default) in this process, with and without, interleaved, the median
of ``--plans`` runs each, and whether the two trajectories are equal. Prints a markdown table and
the machine's load.

Run:
    python scripts/bench_broad.py [--n 2000] [--repeat 7] [--plans 5]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

import numpy as np
from bench.machine import machine_info, print_machine

import planner.sets.collision.model as model_module
from planner import plan_scene
from planner.app.scene import load_scene
from planner.sets.collision import CollisionModel
from planner.sets.collision.geometry import random_configs

SCENES = Path(__file__).resolve().parents[1] / "configs" / "scenes"


def bench_free_q(name: str, n: int, repeat: int) -> str:
    """One table row: free_q of n random configurations with and without the broad phase."""
    model = CollisionModel.from_scene(load_scene(SCENES / f"{name}.yaml"))
    broad = model.broad
    assert broad is not None
    q = random_configs(model.robot, n, 1)
    times: dict[str, list[float]] = {"on": [], "off": []}
    answers = {}
    for _ in range(repeat):
        for key, b in (("on", broad), ("off", None)):
            model.broad = b
            t0 = time.perf_counter()
            answers[key] = model.free_q(q)
            times[key].append(time.perf_counter() - t0)
    model.broad = broad
    assert np.array_equal(answers["on"], answers["off"])
    decided = float(broad.decided(q).mean())
    on, off = (statistics.median(times[k]) * 1e6 / n for k in ("on", "off"))
    free = float(answers["off"].mean())
    cells = f"{free:.2f} | {decided:.2f} | {off:.2f} | {on:.2f} | {off / on:.2f}"
    return f"| free_q, {name} | {n} | {cells} |"


def bench_plan(name: str, runs: int) -> str:
    """One table row: plan_scene wall time with and without the broad phase (new models)."""
    scene = load_scene(SCENES / f"{name}.yaml")
    times: dict[bool, list[float]] = {True: [], False: []}
    q: dict[bool, np.ndarray] = {}
    for _ in range(runs):
        for on in (True, False):
            model_module.BROAD_PHASE = on
            t0 = time.perf_counter()
            q[on] = plan_scene(scene, seed=0).trajectory.q
            times[on].append(time.perf_counter() - t0)
    model_module.BROAD_PHASE = True
    same = q[True].shape == q[False].shape and bool(np.array_equal(q[True], q[False]))
    t_on, t_off = (statistics.median(times[k]) for k in (True, False))
    cells = f"{t_off:.3f} s | {t_on:.3f} s | {t_off / t_on:.2f}"
    return f"| plan, {name} (same plan: {same}) | {runs} runs | | | {cells} |"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=2000, help="configurations per free_q batch")
    ap.add_argument("--repeat", type=int, default=7, help="runs per free_q timing (median)")
    ap.add_argument("--plans", type=int, default=5, help="runs per plan timing (median)")
    ap.add_argument("--scenes", nargs="+", default=["default", "tabletop", "shelf"])
    ap.add_argument("--plan-scenes", nargs="+", default=["tabletop_reach", "default"])
    args = ap.parse_args()
    print_machine(machine_info())
    plan_scene(load_scene(SCENES / "default.yaml"), seed=0)  # compile / load the kernels
    print("| what | batch | free share | decided share | without [us/q] | with [us/q] | speed-up |")
    print("|---|---|---|---|---|---|---|")
    for name in args.scenes:
        print(bench_free_q(name, args.n, args.repeat), flush=True)
    for name in args.plan_scenes:
        print(bench_plan(name, args.plans), flush=True)
    print(f"\nLoad average (1 min) at the end: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
