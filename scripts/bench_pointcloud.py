"""Benchmark point-cloud obstacles: the default ellipse against scans of its own obstacles.

The packaged default scene's obstacles (table, post, ball) are replaced by N points sampled
evenly by area on their surfaces (trimesh, seeded), saved as ``.npy`` and planned as one
``pointcloud`` obstacle; the primitives scene is planned alongside. Per N: the time to read and
downsample the file (``load_scene``), the voxels kept, ``planning_time_s`` of `plan_scene`
(best of ``--repeat``; the numba kernels are compiled by a warm-up plan first) and the plan's
minimum clearance (to the balls around the voxel centres: at most resolution * sqrt(3) below
the clearance to the points). Prints a markdown table, the machine and its load.

Run:
    python scripts/bench_pointcloud.py [--points 10000 100000 1000000] [--resolution 0.01]
        [--repeat 3] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import trimesh
import yaml

from planner.app.pipeline import plan_scene
from planner.app.scene import load_scene, packaged_scene_path


def surface_points(scene_path: Path, n: int, seed: int = 0) -> np.ndarray:
    """n points (world frame) sampled evenly by area on the surfaces of a scene's obstacles."""
    meshes = []
    for o in load_scene(scene_path).obstacles:
        if o.type == "box":
            m = trimesh.creation.box(o.size)
        elif o.type == "cylinder":
            m = trimesh.creation.cylinder(o.radius, o.length, sections=128)
        elif o.type == "sphere":
            m = trimesh.creation.icosphere(5, o.radius)
        else:
            raise SystemExit(f"bench_pointcloud: cannot sample obstacle type {o.type!r}")
        m.apply_transform(o.pose)
        meshes.append(m)
    pts, _ = trimesh.sample.sample_surface(trimesh.util.concatenate(meshes), n, seed=seed)
    return np.asarray(pts, dtype=float)


def _plan(scene_path: Path, repeat: int) -> tuple[float, float]:
    """(best planning_time_s [s], min clearance [m]) of `repeat` plans of a scene."""
    best, clear = float("inf"), float("nan")
    for _ in range(repeat):
        r = plan_scene(load_scene(scene_path), seed=0)
        best, clear = min(best, r.planning_time_s), r.min_clearance_m
    return best, clear


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, nargs="+", default=[10_000, 100_000, 1_000_000])
    ap.add_argument("--resolution", type=float, default=0.01)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    default = packaged_scene_path("default")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        data = yaml.safe_load(default.read_text())
        for n in args.points:
            np.save(d / f"scan{n}.npy", surface_points(default, n))
            data["obstacles"] = [{"name": "scan", "type": "pointcloud", "file": f"scan{n}.npy",
                                  "resolution": args.resolution}]  # fmt: skip
            (d / f"scan{n}.yaml").write_text(yaml.safe_dump(data))
        _plan(d / f"scan{args.points[0]}.yaml", 1)  # warm-up: numba kernels compiled or loaded
        t, c = _plan(default, args.repeat)
        rows.append({"scene": "primitives (3 obstacles)", "points": 0, "voxels": 0,
                     "load_s": None, "planning_time_s": t, "min_clearance_m": c})  # fmt: skip
        for n in args.points:
            path = d / f"scan{n}.yaml"
            t0 = time.perf_counter()
            scene = load_scene(path)
            load = time.perf_counter() - t0
            voxels = len(np.asarray(scene.obstacle("scan").points))
            t, c = _plan(path, args.repeat)
            rows.append({"scene": f"cloud of {n:,} points", "points": n, "voxels": voxels,
                         "load_s": load, "planning_time_s": t, "min_clearance_m": c})  # fmt: skip
            print(f"{n:>9,} points: {voxels:,} voxels, load {load:.2f} s, plan {t:.2f} s",
                  file=sys.stderr)  # fmt: skip
    machine = f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores"
    load_avg = " ".join(f"{v:.1f}" for v in os.getloadavg())
    print(f"machine: {machine}; load average {load_avg}; resolution {args.resolution} m; "
          f"best of {args.repeat}")  # fmt: skip
    print("\n| scene | voxels | read + downsample [s] | planning time [s] | min clearance [mm] |")
    print("|---|---:|---:|---:|---:|")
    for r in rows:
        load = "" if r["load_s"] is None else f"{r['load_s']:.2f}"
        vox = "" if not r["voxels"] else f"{r['voxels']:,}"
        print(f"| {r['scene']} | {vox} | {load} | {r['planning_time_s']:.2f} | "
              f"{1000 * r['min_clearance_m']:.1f} |")  # fmt: skip
    if args.json:
        args.json.write_text(json.dumps({"machine": machine, "load": load_avg, "rows": rows}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
