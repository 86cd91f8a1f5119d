"""Benchmark `planner plan` per shipped path scene: stage times and success rate over seeds.

Run:  python scripts/bench_plan.py [--seeds 20] [--scenes default shelf ...] [--json PATH] [--start]
                                   [--objective margin|length|feasible]
      python scripts/bench_plan.py --blocked     # refusal times and map time per (pose, GC)

For every scene with a path task, the robot and collision model are built once (not timed), then
the plan is run once per seed; the table reports medians (and p95 of the total) of the stage times
that make up `planning_time_s` (feasibility map + search + toppra; imports, the final step-by-step
check, plotting and file output excluded), the success count, the margin objective: the
plan's value and the exact grid optimum (median over seeds), and the load-independent cost: the
joint vectors whose clearance was asked and the certified Ψ scans (map slices), with what
produced Ψ(s) (``grid candidate``: no map was built). With ``--start``, a second table
plans the same scenes from a start configuration (a free motion to the path first) and the
scenes whose task has a start of its own (segments).

`--blocked` times the refusal of blocked scenes (the test's ball-on-the-path scene and the
packaged default scene with Drake's iiwa URDF, issue 15; both with gc (1, 1, 1) fixed) from the
start of `plan_scene` to the NoPlanError, and the feasibility-map time per (pose, GC) of the
default scene's path for the packaged and the Drake URDF.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
from bench.machine import machine_info, print_machine

from planner.app.pipeline import plan_scene, robot_for_scene, with_objective_type
from planner.app.scene import load_scene, packaged_scene_path, packaged_scenes
from planner.errors import PlannerError, SceneError
from planner.planning.search.types import OBJECTIVE_TYPES
from planner.sets.collision import CollisionModel

DRAKE = Path(__file__).resolve().parents[1] / "tests" / "data" / "drake_iiwa14.urdf"


#: Expensive queries of the current plan (`_counting`): joint vectors whose clearance was
#: asked, and certified Ψ scans (one per feasibility-map slice).
COUNTS = {"clearance": 0, "scans": 0}


def _counting() -> None:
    """Count the collision model's expensive queries (load-independent cost, next to times)."""
    if getattr(CollisionModel, "_bench_counting", False):
        return
    clearance_q, collision_free = CollisionModel.clearance_q, CollisionModel.collision_free

    def cq(self: CollisionModel, q: object) -> object:
        COUNTS["clearance"] += int(np.asarray(q).reshape(-1, 7).shape[0])
        return clearance_q(self, q)  # type: ignore[arg-type]

    def cf(self: CollisionModel, *a: object, **k: object) -> object:
        COUNTS["scans"] += 1
        return collision_free(self, *a, **k)  # type: ignore[arg-type]

    CollisionModel.clearance_q = cq  # type: ignore[method-assign,assignment]
    CollisionModel.collision_free = cf  # type: ignore[method-assign,assignment]
    obstacle_q = getattr(CollisionModel, "obstacle_clearance_q", None)
    if obstacle_q is not None:  # the lazy programmes' clearance (self pairs yes/no)

        def oq(self: CollisionModel, q: object) -> object:
            COUNTS["clearance"] += int(np.asarray(q).reshape(-1, 7).shape[0])
            return obstacle_q(self, q)

        CollisionModel.obstacle_clearance_q = oq  # type: ignore[method-assign]
    CollisionModel._bench_counting = True  # type: ignore[attr-defined]


def bench_scene(name: str, seeds: int, objective: str | None = None) -> dict[str, object]:
    """Plan one scene with seeds 0..seeds-1 and collect stage times and query counts."""
    _counting()
    scene = with_objective_type(load_scene(packaged_scene_path(name)), objective)
    robot = robot_for_scene(scene)
    collision = CollisionModel.from_scene(scene, robot)
    rows = []
    failures: list[str] = []
    for seed in range(seeds):
        t0 = time.perf_counter()
        COUNTS.update(clearance=0, scans=0)
        try:
            res = plan_scene(scene, robot=robot, collision=collision, seed=seed)
        except PlannerError as exc:
            failures.append(f"seed {seed}: {exc}")
            continue
        wall = time.perf_counter() - t0
        rows.append({**res.stage_times, "total": res.planning_time_s, "wall": wall,
                     "duration": res.trajectory.duration, "gc": list(res.gc),
                     "value": res.objective.get("value"),
                     "optimum": res.objective.get("optimum"),
                     "clearance": COUNTS["clearance"], "scans": COUNTS["scans"],
                     "psi_planner": res.psi_path.planner_name if res.psi_path else ""})  # fmt: skip
    out: dict[str, object] = {"scene": name, "seeds": seeds, "success": len(rows),
                              "failures": failures}  # fmt: skip
    for key in (
        "map",
        "search",
        "timing",
        "check",
        "total",
        "wall",
        "duration",
        "value",
        "optimum",
        "clearance",
        "scans",
    ):
        vals = np.array([np.nan if r[key] is None else r[key] for r in rows], dtype=float)
        out[key] = float(np.median(vals)) if vals.size else float("nan")
        if key == "total":
            out["total_p95"] = float(np.percentile(vals, 95)) if vals.size else float("nan")
    out["gcs"] = sorted({tuple(r["gc"]) for r in rows})  # type: ignore[arg-type]
    out["psi_planners"] = sorted({str(r["psi_planner"]) for r in rows})
    return out


#: Start configuration given to path scenes that have none (`--start`): the iiwa's usual
#: ready pose, collision-free in every shipped scene.
READY_Q = (0.0, 0.5, 0.0, -1.2, 0.0, 0.9, 0.0)


def bench_scene_with_start(name: str, seeds: int) -> dict[str, object]:
    """Plan one scene from a start configuration (its own `task.start`, else `READY_Q`).

    Reports the median planning time (map + search + goal + free motions + toppra) and the
    part spent on free motions, next to the same scene planned without a start.
    """
    from dataclasses import replace

    scene = load_scene(packaged_scene_path(name))
    task = scene.task
    if task is None:
        return {"scene": name, "skipped": "no task"}
    with_start = task if task.start is not None else replace(task, start=np.array(READY_Q))
    scene_s = replace(scene, task=with_start)
    robot = robot_for_scene(scene)
    collision = CollisionModel.from_scene(scene, robot)
    rows, failures = [], []
    for seed in range(seeds):
        try:
            res = plan_scene(scene_s, robot=robot, collision=collision, seed=seed, plots=False)
        except SceneError as exc:  # the start itself is refused (e.g. in collision): no seed helps
            failures.append(f"start refused: {exc}")
            break
        except PlannerError as exc:
            failures.append(f"seed {seed}: {exc}")
            continue
        st = res.stage_times
        rows.append({"total": res.planning_time_s, "motion": st.get("motion", 0.0),
                     "goal": st.get("goal", 0.0), "duration": res.trajectory.duration,
                     "segments": len(res.segment_names)})  # fmt: skip
    out: dict[str, object] = {
        "scene": name,
        "seeds": seeds,
        "success": len(rows),
        "failures": failures,
        "own_start": task.start is not None,
    }
    for key in ("total", "motion", "goal", "duration"):
        vals = np.array([r[key] for r in rows], dtype=float)
        out[key] = float(np.median(vals)) if vals.size else float("nan")
    return out


def main_start(names: list[str], seeds: int) -> list[dict[str, object]]:
    """`--start`: the planning time of every scene from a start configuration (a table)."""
    print("\n| scene | start | success | total [s] (median) | free motions [s] | reach goals [s] "
          "| trajectory [s] |")  # fmt: skip
    print("|---|---|---|---|---|---|---|")
    results = []
    for name in names:
        r = bench_scene_with_start(name, seeds)
        results.append(r)
        if "skipped" in r:
            continue
        start = "task.start" if r["own_start"] else "ready pose"
        print(
            f"| {name} | {start} | {r['success']}/{r['seeds']} | {r['total']:.3f} | "
            f"{r['motion']:.3f} | {r['goal']:.3f} | {r['duration']:.2f} |",
            flush=True,
        )
        for f in r["failures"]:  # type: ignore[attr-defined]
            print(f"  - {name}: {f}")
    return results


BLOCKED_BALL = """
robot: {urdf: iiwa14, tip: iiwa_link_ee, margin: 0.01}
obstacles:
  - {name: ball, type: sphere, radius: 0.06, pose: {xyz: [0.5, 0.0, 0.4]}}
task:
  path:
    type: line
    from: {xyz: [0.5, -0.25, 0.4], rpy: [3.141592653589793, 0, 0]}
    to: {xyz: [0.5, 0.25, 0.4], rpy: [3.141592653589793, 0, 0]}
  gc: [1, 1, 1]
"""


def _drake_default() -> str:
    text = packaged_scene_path("default").read_text()
    text = text.replace("urdf: iiwa14", f"urdf: {DRAKE}")
    return text.replace("task:\n", "task:\n  gc: [1, 1, 1]\n")


def bench_blocked() -> None:
    """Time to refuse the blocked scenes; map time per (pose, GC), packaged vs Drake URDF."""
    import tempfile

    from planner.planning.maps.feasibility import build_feasibility_map
    from planner.robot.ik import GC

    print(f"# bench_plan: {' '.join(sys.argv)}")
    print_machine(machine_info())
    print("\n| blocked scene | refused in [s] | slices | message |")
    print("|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for name, text in (
            ("ball on the path", BLOCKED_BALL),
            ("default, Drake URDF", _drake_default()),
        ):
            f = Path(tmp) / "s.yaml"
            f.write_text(text)
            scene = load_scene(f)
            robot = robot_for_scene(scene)
            col = CollisionModel.from_scene(scene, robot)
            t0 = time.perf_counter()
            try:
                plan_scene(scene, robot=robot, collision=col)
                msg, n = "PLANNED (not refused)", 0
            except PlannerError as exc:
                msg = str(exc)
                maps = getattr(exc, "maps", {})
                n = sum(m.s.size for m in maps.values())
            print(f"| {name} | {time.perf_counter() - t0:.2f} | {n} | {msg} |", flush=True)
    print("\n| URDF | gc | slices | map [s] | per (pose, GC) [ms] |")
    print("|---|---|---|---|---|")
    scene = load_scene(packaged_scene_path("default"))
    path = scene.task.path.build()  # type: ignore[union-attr]
    for label, text in (("packaged", packaged_scene_path("default").read_text()),
                        ("Drake", _drake_default())):  # fmt: skip
        with tempfile.TemporaryDirectory() as tmp:
            f = Path(tmp) / "s.yaml"
            f.write_text(text)
            sc = load_scene(f)
        robot = robot_for_scene(sc)
        col = CollisionModel.from_scene(sc, robot)
        g = GC(1, 1, 1)
        t0 = time.perf_counter()
        fmap = build_feasibility_map(robot, path, g, col)
        dt = time.perf_counter() - t0
        print(f"| {label} | {tuple(g)} | {fmap.s.size} | {dt:.2f} | "
              f"{1000 * dt / fmap.s.size:.1f} |", flush=True)  # fmt: skip


def main() -> None:
    """Run the benchmark and print a markdown table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--scenes", nargs="*", help="scene names (default: every path scene)")
    ap.add_argument("--json", help="write the numbers to this file")
    ap.add_argument(
        "--start",
        action="store_true",
        help="also plan every scene from a start configuration (its task.start, else "
        "the ready pose), and scenes whose task starts there (pick_place)",
    )
    ap.add_argument("--blocked", action="store_true", help="refusal and map-time benchmark")
    ap.add_argument("--objective", choices=OBJECTIVE_TYPES,
                    help="replace every scene's planner.objective type")  # fmt: skip
    args = ap.parse_args()
    if args.blocked:
        bench_blocked()
        return
    names = args.scenes or [
        n
        for n in packaged_scenes()
        if (t := load_scene(packaged_scene_path(n)).task) is not None and t.path is not None
    ]
    print(f"# bench_plan: {' '.join(sys.argv)}")
    print_machine(machine_info())
    results = []
    print("\n| scene | success | map [s] | search [s] | toppra [s] | total [s] (median) | "
          "total p95 [s] | trajectory [s] | GC used | objective value | optimum | "
          "clearance queries | Ψ scans | Ψ(s) from |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name in names:
        r = bench_scene(name, args.seeds, args.objective)
        results.append(r)
        print(f"| {name} | {r['success']}/{r['seeds']} | {r['map']:.3f} | {r['search']:.3f} | "
              f"{r['timing']:.3f} | {r['total']:.3f} | {r['total_p95']:.3f} | "
              f"{r['duration']:.2f} | {r['gcs']} | {r['value']:.3f} | {r['optimum']:.3f} | "
              f"{r['clearance']:.0f} | {r['scans']:.0f} | {', '.join(r['psi_planners'])} |",
              flush=True)  # fmt: skip
        for f in r["failures"]:  # type: ignore[attr-defined]
            print(f"  - {name}: {f}")
    if args.start:
        task_scenes = [
            n
            for n in packaged_scenes()
            if n not in names and (t := load_scene(packaged_scene_path(n)).task) is not None
            and t.start is not None
        ]  # fmt: skip
        results += main_start([*names, *task_scenes], args.seeds)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(results, fh, indent=2, default=str)


if __name__ == "__main__":
    main()
