"""Benchmark the collision checks of joint vectors: C++ yes/no against distances, per scene.

For every shipped scene (configs/scenes/*.yaml), on random in-limit joint vectors, in one run:

* ``free_q``: `CollisionModel.free_q`, Pinocchio's broad phase and coal in one C++ call per
  batch (one thread, and `pin_world.PARALLEL_THREADS` OpenMP threads);
* ``clearance_q``: `CollisionModel.clearance_q`, exact minimum distances, the pruned Python
  loop over coal queries (the distances the margin objective and the final check need);
* ``computeDistances``: the same distances by ``pin.computeDistances`` (C++, every pair, one
  call per configuration and pair kind), the alternative to the pruned loop;
* motion checks of random straight joint motions (0.02 rad resolution): the
  `JointSpaceChecker.motion_ok` of today (one C++ batch per motion, coarse to fine, stopping at
  the first collision) against the former one (chunks of 32 states through ``clearance_q``).

Times are per configuration (per motion for the motion checks) [us], best of ``--repeat``;
``agree`` counts free_q answers equal to ``clearance_q(q).free``. Prints a markdown table and
the machine's load.

Run:
    python scripts/bench_checker.py [--n 2000] [--motions 200] [--repeat 3] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from bench.machine import machine_info, print_machine

from planner.app.scene import load_scene
from planner.planning.motion.joint_motion import JointSpaceChecker
from planner.sets.collision import CollisionModel, pin_world

REPO = Path(__file__).resolve().parents[1]


def best_of(repeat: int, fn: Callable[[], Any]) -> float:
    """Smallest wall time [s] of `repeat` calls of fn."""
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def pin_distances(model: CollisionModel, q: np.ndarray) -> np.ndarray:
    """(N,) minimum obstacle distance [m] by pin.computeDistances (C++ over every obstacle pair)."""
    world = model._pin  # the model's Pinocchio geometry (pair k = model.pairs[k])
    gd = world.geometry_data()
    gd.deactivateAllCollisionPairs()
    for i, p in enumerate(model.pairs):
        if p.kind == "obstacle":
            gd.activateCollisionPair(i)
    data = world.model.createData()
    out = np.empty(q.shape[0])
    results = gd.distanceResults
    for k in range(q.shape[0]):
        j = pin.computeDistances(world.model, data, world.geometry_model, gd, q[k])
        out[k] = results[j].min_distance
    return out


def old_motion_ok(chk: JointSpaceChecker, qa: np.ndarray, qb: np.ndarray) -> bool:
    """The former `JointSpaceChecker.motion_ok`: states in chunks of 32 through clearance_q."""
    n = max(1, math.ceil(float(np.linalg.norm(qb - qa)) / chk.resolution - 1e-12))
    t = np.arange(1, n + 1, dtype=float) / n
    for k in range(0, n, 32):
        q = qa + t[k : k + 32, None] * (qb - qa)
        inside = np.all((q >= chk.lower) & (q <= chk.upper), axis=1)
        if not inside.all() or not chk.collision.clearance_q(q).free.all():
            return False
    return True


def bench_scene(path: Path, n: int, n_motions: int, repeat: int) -> dict[str, Any]:
    scene = load_scene(path)
    model = CollisionModel.from_scene(scene)
    robot = model.robot
    rng = np.random.default_rng(0)
    q = rng.uniform(robot.lower, robot.upper, size=(n, 7))
    model.free_q(q[:2])  # the thread's pool
    ref = model.clearance_q(q)
    one = model.free_q(q)
    old_min = pin_world.PARALLEL_MIN
    try:
        pin_world.PARALLEL_MIN = 10**9
        t_one = best_of(repeat, lambda: model.free_q(q))
        pin_world.PARALLEL_MIN = 1
        t_par = best_of(repeat, lambda: model.free_q(q))
        par = model.free_q(q)
    finally:
        pin_world.PARALLEL_MIN = old_min
    t_cl = best_of(repeat, lambda: model.clearance_q(q))
    m = min(n, 500)
    d_pin = pin_distances(model, q[:m])
    t_pd = best_of(repeat, lambda: pin_distances(model, q[:m])) * n / m
    chk = JointSpaceChecker(robot, model)
    ends = q[chk.valid_batch(q)]
    a = ends[rng.integers(ends.shape[0], size=n_motions)]
    step = rng.normal(size=a.shape)
    b = np.clip(a + 0.5 * step / np.linalg.norm(step, axis=1)[:, None], robot.lower, robot.upper)
    new_ok = [chk.motion_ok(x, y) for x, y in zip(a, b, strict=True)]
    old_ok = [old_motion_ok(chk, x, y) for x, y in zip(a, b, strict=True)]
    t_new = best_of(repeat, lambda: [chk.motion_ok(x, y) for x, y in zip(a, b, strict=True)])
    t_old = best_of(repeat, lambda: [old_motion_ok(chk, x, y) for x, y in zip(a, b, strict=True)])
    return {
        "scene": path.stem,
        "pairs": len(model.pairs),
        "free_share": float(ref.free.mean()),
        "agree": int(np.sum(one == ref.free)),
        "n": n,
        "parallel_equal": bool(np.array_equal(one, par)),
        "free_q_us": t_one / n * 1e6,
        "free_q_parallel_us": t_par / n * 1e6,
        "clearance_q_us": t_cl / n * 1e6,
        "compute_distances_us": t_pd / n * 1e6,
        "compute_distances_max_diff_m": float(
            np.max(np.abs(d_pin - ref.obstacle_distance[:m]), initial=0.0)
        ),
        "motions": n_motions,
        "motions_free": int(sum(new_ok)),
        "motions_agree": int(sum(x == y for x, y in zip(new_ok, old_ok, strict=True))),
        "motion_us": t_new / n_motions * 1e6,
        "old_motion_us": t_old / n_motions * 1e6,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=2000, help="configurations per scene")
    ap.add_argument("--motions", type=int, default=200, help="motions per scene")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    print_machine(machine_info())
    print(f"load before: {os.getloadavg()[0]:.2f}")
    rows = [
        bench_scene(p, args.n, args.motions, args.repeat)
        for p in sorted((REPO / "configs" / "scenes").glob("*.yaml"))
    ]
    print(f"load after: {os.getloadavg()[0]:.2f}\n")
    print(
        "| scene | pairs | free | agree | free_q [us] | free_q 2 thr [us] | clearance_q [us] | "
        "computeDistances [us] | motion_ok [us] | former motion_ok [us] | motions agree |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['scene']} | {r['pairs']} | {100 * r['free_share']:.0f} % | "
            f"{r['agree']}/{r['n']} | {r['free_q_us']:.1f} | {r['free_q_parallel_us']:.1f} | "
            f"{r['clearance_q_us']:.1f} | {r['compute_distances_us']:.1f} | "
            f"{r['motion_us']:.0f} | {r['old_motion_us']:.0f} | "
            f"{r['motions_agree']}/{r['motions']} |"
        )
    if args.json:
        args.json.write_text(json.dumps({"machine": machine_info(), "rows": rows}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
