"""Benchmark the wall time of the `planner plan` command on the packaged default scene.

Runs the command as a user does, in fresh processes, and reports the median wall time, the
planning time the command reports (``planning_time_s``) and the rest (start-up: imports, scene,
robot and collision model; output: CSV, JSON, plots, 3-D view), plus a breakdown of the start-up
in one more process. ``--cold`` runs the first repetition with an empty numba cache (a fresh
NUMBA_CACHE_DIR): every kernel is compiled, as on a first run without a shipped kernel cache.
``--wheel`` builds the wheel as ``pip install .`` does (pip, build isolation: the build hook
compiles the kernels and ships numba's cache), installs it into a scratch venv (this
environment's packages visible, the wheel without dependencies) and times the very first
`planner plan` there and ``--repeat`` more: the first run after installing, JIT included.

Run:  python scripts/bench_startup.py [--repeat 5] [--cold] [--wheel] [--scene default]
                                      [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from bench.machine import machine_info, print_machine
from bench.scratch_venv import overlay_venv

_PHASES = r"""
import json, sys, time
w0 = time.perf_counter(); c0 = time.process_time(); marks = []
def mark(name): marks.append((name, time.perf_counter() - w0, time.process_time() - c0))
import planner.app.cli; mark("import the CLI")
from planner.app import pipeline; mark("import the pipeline")
from planner.app.scene import load_scene, packaged_scene_path, robot_for_scene
scene = load_scene(packaged_scene_path(sys.argv[1])); mark("read the scene")
robot = robot_for_scene(scene); mark("load the robot")
from planner.sets.collision import CollisionModel
collision = CollisionModel.from_scene(scene, robot); mark("build the collision model")
from planner.planning.timing.toppra_import import import_toppra
import_toppra(); mark("import toppra")
import ompl.base, ompl.geometric; mark("import OMPL")
print(json.dumps(marks))
"""


_REPO = Path(__file__).resolve().parents[1]


def run_plan(
    scene: str,
    out: Path | None,
    env: dict[str, str],
    python: str = sys.executable,
    cwd: Path | None = None,
) -> dict[str, Any]:
    """One `planner plan` in a fresh process: wall time [s] and the reported planning time."""
    cmd = [python, "-m", "planner", "plan", "--json", "--seed", "0"]
    if scene != "default":
        cmd.insert(4, _scene_path(scene))
    if out is not None:
        cmd += ["--out", str(out)]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=cwd, check=False)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"planner plan failed (exit {proc.returncode}): {proc.stderr.strip()}")
    summary = json.loads(proc.stdout)
    return {"wall": wall, "planning": float(summary["planning_time_s"])}


def _scene_path(name: str) -> str:
    from planner.app.scene import packaged_scene_path

    return str(packaged_scene_path(name))


def install_wheel(tmp: Path, repo: Path = _REPO) -> tuple[str, dict[str, float]]:
    """Build the wheel (pip, as `pip install .`) and install it into a scratch venv; returns
    the venv's python and the seconds [s] each step took."""
    clean = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    clean = {k: v for k, v in clean.items() if not k.startswith("NUMBA_")}
    times = {}
    t0 = time.perf_counter()
    wheels = tmp / "wheels"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(wheels),
                    str(repo)], env=clean, check=True, capture_output=True)  # fmt: skip
    times["build the wheel"] = time.perf_counter() - t0
    (wheel,) = wheels.glob("planner-*.whl")
    t0 = time.perf_counter()
    venv = tmp / "venv"
    python = str(overlay_venv(venv))  # sees this interpreter's packages (venv, system, conda)
    # --ignore-installed: a planner of the same version in the outer environment (visible
    # through the overlay) would otherwise count as installed and be used instead
    subprocess.run([python, "-m", "pip", "install", "-q", "--no-deps", "--ignore-installed",
                    str(wheel)], env=clean, check=True, capture_output=True)  # fmt: skip
    times["install it"] = time.perf_counter() - t0
    probe = [python, "-c", "import planner; print(planner.__file__)"]
    got = subprocess.run(probe, env=clean, cwd=tmp, check=True, capture_output=True, text=True)
    where = got.stdout.strip()
    if not where.startswith(str(venv)):
        raise RuntimeError(f"the scratch venv imports planner from {where}, not the wheel")
    return python, times


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; print the table (and write JSON with --json)."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=5, help="runs per variant (median reported)")
    ap.add_argument("--scene", default="default", help="packaged scene name")
    ap.add_argument("--cold", action="store_true", help="first run with an empty numba cache")
    ap.add_argument("--wheel", action="store_true", help="first runs after installing the wheel")
    ap.add_argument("--repo", type=Path, default=_REPO, help="checkout whose wheel --wheel builds")
    ap.add_argument("--json", type=Path, help="write the results here")
    args = ap.parse_args(argv)
    info = machine_info()
    print_machine(info)
    env = dict(os.environ)
    results: dict[str, Any] = {"machine": info, "scene": args.scene}
    with tempfile.TemporaryDirectory() as tmp:
        if args.cold:
            cold_env = {**env, "NUMBA_CACHE_DIR": str(Path(tmp) / "numba-cache")}
            results["cold"] = run_plan(args.scene, Path(tmp) / "cold", cold_env)
            print(f"first run, empty numba cache: wall {results['cold']['wall']:.2f} s "
                  f"(planning {results['cold']['planning']:.2f} s)")  # fmt: skip
        if args.wheel:
            python, steps = install_wheel(Path(tmp), args.repo)
            venv_env = {k: v for k, v in env.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
            venv_env = {k: v for k, v in venv_env.items() if not k.startswith("NUMBA_")}
            work = Path(tmp) / "elsewhere"  # not the checkout: the venv's planner is imported
            work.mkdir()
            runs = [run_plan(args.scene, None, venv_env, python, work)]
            runs += [run_plan(args.scene, None, venv_env, python, work) for _ in range(args.repeat)]
            results["wheel"] = {"steps": steps, "first": runs[0], "again": runs[1:]}
            for step, seconds in steps.items():
                print(f"wheel: {step:16s} {seconds:6.1f} s")
            again = statistics.median(r["wall"] for r in runs[1:]) if args.repeat else math.nan
            print(f"first run after installing the wheel: wall {runs[0]['wall']:.2f} s "
                  f"(planning {runs[0]['planning']:.2f} s); then {again:.2f} s "
                  f"(median of {args.repeat})")  # fmt: skip
        run_plan(args.scene, None, env)  # warm the caches (bytecode, numba, disk)
        for label, out in (("plan", None), ("plan --out DIR", Path(tmp) / "out")):
            runs = [run_plan(args.scene, out, env) for _ in range(args.repeat)]
            wall = statistics.median(r["wall"] for r in runs)
            planning = statistics.median(r["planning"] for r in runs)
            results[label] = {"wall": wall, "planning": planning, "runs": runs}
            print(f"planner {label:15s} wall {wall:6.2f} s   planning {planning:6.2f} s   "
                  f"rest {wall - planning:5.2f} s   (median of {args.repeat})")  # fmt: skip
        proc = subprocess.run([sys.executable, "-c", _PHASES, args.scene], capture_output=True,
                              text=True, env=env, check=True)  # fmt: skip
    marks = json.loads(proc.stdout)
    results["startup"] = marks
    print("\nstart-up, one process (cumulative):")
    for name, wall, cpu in marks:
        print(f"  {name:28s} wall {wall:5.2f} s   cpu {cpu:5.2f} s")
    print(f"\nLoad average (1 min) at the end: {os.getloadavg()[0]:.2f}")
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
