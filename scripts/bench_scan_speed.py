"""Benchmark the certified Ψ scan per (pose, GC): packaged iiwa vs Drake's off-axis URDF.

For the packaged default scene, once with the packaged iiwa model and once with Drake's iiwa
URDF (tests/data/drake_iiwa14.urdf, tip iiwa_link_ee; its collision cylinders sit off the joint
axes, so links 1, 2, 5, 6 ride on general carriers), in one run on this machine:

* the scan as the feasibility map calls it: `CollisionModel.collision_free(T, gc,
  within=joint-limit set)` at `--poses` evenly spaced s along the path, all 8 GC (joint-limit
  sets computed beforehand, not timed): ms per (pose, GC), coal queries per (pose, GC), µs per
  query (scan time / queries);
* the feasibility map of GC (1, 1, 1) (`build_feasibility_map`, adaptive s grid): ms per slice.

Each (code, URDF) runs in its own process, alternating, `--repeat` times; the best total is
kept (load from other processes only adds time). ``--baseline DIR`` also runs the same
measurement with another checkout's `planner` package (e.g. an export of the commit before
the change) side by side, so ratios between versions are measured under the same load.

Run:
    PYTHONPATH=.:scripts python scripts/bench_scan_speed.py [--poses 30] [--repeat 3]
        [--baseline /tmp/base] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
DRAKE = REPO / "tests" / "data" / "drake_iiwa14.urdf"
URDFS = ("packaged", "drake")


def _scene_text(urdf: str) -> str:
    text = (REPO / "configs" / "scenes" / "default.yaml").read_text()
    return text if urdf == "packaged" else text.replace("urdf: iiwa14", f"urdf: {DRAKE}")


def worker(urdf: str, n_poses: int) -> dict[str, Any]:
    """Time the scans of one URDF (run in a fresh process)."""
    import tempfile

    import numpy as np

    from planner.app.scene import load_scene
    from planner.errors import UnreachableError
    from planner.planning.maps.feasibility import build_feasibility_map
    from planner.robot.ik import GC
    from planner.sets.collision import CollisionModel

    with tempfile.TemporaryDirectory() as tmp:
        f = Path(tmp) / "scene.yaml"
        f.write_text(_scene_text(urdf))
        scene = load_scene(f)
    model = CollisionModel.from_scene(scene)
    robot = model.robot
    assert scene.task is not None and scene.task.path is not None
    path = scene.task.path.build()
    cases = []
    for T in path.pose(np.linspace(0.0, 1.0, n_poses)):
        for gc in GC.all():
            try:
                lim = robot.joint_limit_intervals(T, gc)
            except UnreachableError:
                continue
            if not lim.is_empty:
                cases.append((T, gc, lim))
    model.collision_free(cases[0][0], cases[0][1], within=cases[0][2])  # warm (JIT cache load)
    t_scan, n_q, n_s = 0.0, 0, 0
    for T, gc, lim in cases:
        t0 = time.perf_counter()
        res = model.collision_free(T, gc, within=lim)
        t_scan += time.perf_counter() - t0
        n_q += res.stats.n_queries
        n_s += res.stats.n_samples
    t0 = time.perf_counter()
    fmap = build_feasibility_map(robot, path, GC(1, 1, 1), model)
    t_map = time.perf_counter() - t0
    return {
        "urdf": urdf,
        "cases": len(cases),
        "scan_s": t_scan,
        "queries": n_q,
        "samples": n_s,
        "map_s": t_map,
        "map_slices": int(fmap.s.size),
    }


def _run(pythonpath: str, urdf: str, n_poses: int) -> dict[str, Any]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([pythonpath, str(REPO / "scripts")])
    cmd = [sys.executable, __file__, "--worker", urdf, "--poses", str(n_poses)]
    out = subprocess.run(cmd, env=env, capture_output=True, text=True)
    if out.returncode:
        raise SystemExit(f"worker {urdf} with {pythonpath} failed:\n{out.stderr}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--poses", type=int, default=30, help="poses along the path (x 8 GC)")
    ap.add_argument("--repeat", type=int, default=3, help="alternating runs; the best is kept")
    ap.add_argument("--baseline", help="directory whose planner/ is the baseline version")
    ap.add_argument("--json", type=Path, help="write all numbers to this file")
    ap.add_argument("--worker", choices=URDFS, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        print(json.dumps(worker(args.worker, args.poses)))
        return 0
    from bench.machine import machine_info, print_machine

    codes = {"this": str(REPO)}
    if args.baseline:
        codes = {"baseline": str(Path(args.baseline).resolve()), **codes}
    info = machine_info()
    best: dict[tuple[str, str], dict[str, Any]] = {}
    loads = [os.getloadavg()[0]]
    for _ in range(args.repeat):
        for code, pp in codes.items():
            for urdf in URDFS:
                r = _run(pp, urdf, args.poses)
                key = (code, urdf)
                if key not in best or r["scan_s"] < best[key]["scan_s"]:
                    best[key] = {**r, "map_s": min(r["map_s"], best.get(key, r)["map_s"])}
                loads.append(os.getloadavg()[0])
    print("# Certified Ψ scan per (pose, GC): packaged iiwa vs Drake URDF (default scene)\n")
    print_machine(info)
    print(f"Load average (1 min) during the run: {min(loads):.1f} - {max(loads):.1f}\n")
    print(
        "| code | URDF | (pose, GC) | ms per (pose, GC) | queries per (pose, GC) | "
        "samples per (pose, GC) | µs per query | map (1,1,1): slices | ms per slice |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for (code, urdf), r in best.items():
        n = r["cases"]
        print(
            f"| {code} | {urdf} | {n} | {1e3 * r['scan_s'] / n:.2f} | {r['queries'] / n:.0f} | "
            f"{r['samples'] / n:.0f} | {1e6 * r['scan_s'] / r['queries']:.1f} | "
            f"{r['map_slices']} | {1e3 * r['map_s'] / r['map_slices']:.2f} |"
        )
    print()
    for code in codes:
        p, d = best[(code, "packaged")], best[(code, "drake")]
        ratio = (d["scan_s"] / d["cases"]) / (p["scan_s"] / p["cases"])
        qr = (d["queries"] / d["cases"]) / (p["queries"] / p["cases"])
        mr = (d["map_s"] / d["map_slices"]) / (p["map_s"] / p["map_slices"])
        print(
            f"{code}: Drake / packaged per (pose, GC): time {ratio:.2f}x, queries {qr:.2f}x; "
            f"map per slice {mr:.2f}x (target: time <= 2x)"
        )
    if args.json:
        rows = [{"code": c, **r} for (c, _), r in best.items()]
        args.json.write_text(json.dumps({"machine": info, "loads": loads, "rows": rows}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
