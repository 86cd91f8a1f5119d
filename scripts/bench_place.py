"""`planner place` on the shipped path scenes seen from a robot moved away: time, rate, quality.

Each shipped scene with a path is made unreachable by standing its robot at (1.5, 1.2) m,
turned by 2 rad; the placement region (x in [-0.25, 0.35] m, y in [-0.3, 0.3] m, yaw in
[-0.6, 0.6] rad) holds the shipped base. The script times `place_base` on 2 local workers and
on a local Ray head with 2 CPUs, and plans a brute-force grid of the region (5 x 5 x 3 bases,
each exactly, on 2 workers) to compare the values with.

    python scripts/bench_place.py [--scenes default,tabletop] [--no-ray] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench.machine import machine_info

from planner.app.batch.runner import run_items
from planner.app.pipeline import plan_scene, with_objective_type
from planner.app.placement import (
    base_pose,
    dump_scene,
    evaluate_base,
    init_placement_worker,
    place_base,
)
from planner.app.scene import load_scene
from planner.app.scene.packaged import packaged_scene_path

SCENES = ("default", "tabletop", "shelf", "mesh_bin", "paper_fig27", "pick_place")
REGION = {"x": [-0.25, 0.35], "y": [-0.3, 0.3], "yaw": [-0.6, 0.6],
          "resolution": {"xy": 0.15, "yaw": 0.3}, "evaluate": 8, "refine": 2}  # fmt: skip
BRUTE = (5, 5, 3)


def moved_scene(name: str, folder: Path) -> Path:
    """The shipped scene with its robot at (1.5, 1.2) m, yaw 2 rad, and the placement region."""
    src = packaged_scene_path(name)
    data = yaml.safe_load(src.read_text())
    data.setdefault("robot", {})["base"] = {"xyz": [1.5, 1.2, 0.0], "rpy": [0, 0, 2.0]}
    for obs in data.get("obstacles") or []:
        if "file" in obs:
            obs["file"] = str((src.parent / obs["file"]).resolve())
    data["placement"] = REGION
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def brute_force(scene: Any, workers: int) -> dict[str, Any]:
    """The best exact value over a 5 x 5 x 3 grid of the region."""
    grid = [(x, y, w) for x in np.linspace(*REGION["x"], BRUTE[0])
            for y in np.linspace(*REGION["y"], BRUTE[1])
            for w in np.linspace(*REGION["yaw"], BRUTE[2])]  # fmt: skip
    items = [(i, tuple(base_pose(scene, *p).ravel())) for i, p in enumerate(grid)]
    t0 = time.perf_counter()
    outs = run_items(evaluate_base, items, workers=workers, initializer=init_placement_worker,
                     initargs=(dump_scene(with_objective_type(scene, "margin")),))  # fmt: skip
    elapsed = time.perf_counter() - t0
    values = [o.value["value"] for o in outs if o.error is None and o.value["value"] is not None]
    return {"bases": len(grid), "with_value": len(values), "best": max(values, default=None),
            "time_s": round(elapsed, 2)}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="bench_place.py", description=__doc__.splitlines()[0])
    p.add_argument("--scenes", default=",".join(SCENES), help="comma-separated shipped scenes")
    p.add_argument("--no-ray", action="store_true", help="local processes only")
    p.add_argument("--no-brute", action="store_true", help="skip the brute-force grid")
    p.add_argument("--out", type=Path, default=Path("out/bench_place"), help="output folder")
    args = p.parse_args(argv)
    logging.getLogger("toppra").setLevel(logging.ERROR)
    os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
    args.out.mkdir(parents=True, exist_ok=True)
    rows: list[dict[str, Any]] = []
    report = {"machine": machine_info(), "load_start": os.getloadavg(), "rows": rows}
    head = None
    if not args.no_ray:
        from bench_batch import RayHead

        head = RayHead(2).__enter__()
    try:
        for name in args.scenes.split(","):
            path = moved_scene(name, args.out)
            scene = load_scene(path)
            known = plan_scene(with_objective_type(load_scene(packaged_scene_path(name)),
                                                   "margin"), plots=False)  # fmt: skip
            row: dict[str, Any] = {"scene": name, "known": known.objective.get("optimum")}
            runs = [("local", {"workers": 2})]
            if head is not None:
                runs.append(("ray", {"ray_address": head.address}))
            for label, kw in runs:
                t0 = time.perf_counter()
                try:
                    res = place_base(scene, plan=False, **kw)
                except Exception as exc:
                    row[label] = {"error": str(exc).splitlines()[0]}
                    continue
                row[label] = {"value": res.value, "planned": res.evaluated,
                              "coarse_cells": res.coarse_cells,
                              "time_s": round(time.perf_counter() - t0, 2),
                              "evaluate_s": round(res.times_s["evaluate"], 2),
                              "candidates_per_s": round(res.evaluated / res.times_s["evaluate"], 3),
                              "base": [res.candidate.x, res.candidate.y,
                                       res.candidate.yaw]}  # fmt: skip
            if not args.no_brute:
                row["brute"] = brute_force(scene, 2)
            row["load"] = os.getloadavg()
            rows.append(row)
            print(json.dumps(row), flush=True)
            (args.out / "bench_place.json").write_text(json.dumps(report, indent=2) + "\n")
    finally:
        if head is not None:
            head.__exit__(None, None, None)
    report["load_end"] = os.getloadavg()
    (args.out / "bench_place.json").write_text(json.dumps(report, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
