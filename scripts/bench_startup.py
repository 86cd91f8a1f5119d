"""Benchmark the wall time of the `planner plan` command on the packaged default scene.

Runs the command as a user does, in fresh processes, and reports the median wall time, its CPU
time (user + system: what a loaded machine changes least), the planning time the command
reports (``planning_time_s``) and the rest (start-up: imports, scene, robot and collision model;
output: CSV, JSON, plots, 3-D view), plus a breakdown of the start-up in one more process.
``--cold`` runs the first repetition with an empty numba cache (a fresh NUMBA_CACHE_DIR): every
kernel is compiled, as on a first run without a shipped kernel cache.
``--wheel`` builds the wheel as ``pip install .`` does (pip, build isolation: the build hook
compiles the kernels and ships numba's cache), installs it into a scratch venv (this
environment's packages visible, the wheel without dependencies) and times the very first
`planner plan` there and ``--repeat`` more: the first run after installing, JIT included.

``--imports`` measures each library `planner plan` may import, alone: a fresh process imports
numpy, then the library, and reports the wall time of the second import (the median of
``--repeat`` processes), beside whether a `planner plan --no-view` of the scene loads it at
all (its ``sys.modules`` at exit). ``--checkout DIR`` (repeatable) times the same commands with
another checkout's package first on PYTHONPATH, interleaved run by run with this one (before
and after a change, under the same load).

Run:  python scripts/bench_startup.py [--repeat 5] [--cold] [--wheel] [--scene default]
                                      [--imports] [--checkout DIR ...] [--json PATH]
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

#: Libraries timed by --imports: label -> the statement that imports it (after numpy).
IMPORTS = {
    "numpy": "import numpy",
    "yaml": "import yaml",
    "scipy.interpolate": "import scipy.interpolate",
    "pinocchio (with coal)": "import pinocchio",
    "coal": "import coal",
    "numba": "import numba",
    "toppra (import_toppra)": "from planner.planning.timing.toppra_import import import_toppra; "
    "import_toppra()",
    "OMPL": "import ompl.base, ompl.geometric",
    "matplotlib.pyplot": "import matplotlib; matplotlib.use('Agg'); import matplotlib.pyplot",
    "meshcat": "import meshcat",
    "trimesh": "import trimesh",
    "rosbags": "import rosbags.rosbag2",
}

#: Top-level modules whose presence in a `planner plan` process --imports reports.
LOADED = ("numpy", "yaml", "scipy", "pinocchio", "coal", "numba", "toppra", "ompl",
          "matplotlib", "meshcat", "trimesh", "rosbags", "IPython", "PIL")  # fmt: skip

_TIME_IMPORT = """
import sys, time
import numpy
t0 = time.perf_counter()
exec(sys.argv[1])
print(time.perf_counter() - t0)
"""

_LOADED_BY_PLAN = """
import json, os, sys
from planner.app.cli import main
code = main(["plan", *sys.argv[2:]])
print(json.dumps([m for m in json.loads(sys.argv[1]) if m in sys.modules]), file=sys.stderr)
sys.stderr.flush()
os._exit(code)
"""


def run_plan(
    scene: str,
    out: Path | None,
    env: dict[str, str],
    python: str = sys.executable,
    cwd: Path | None = None,
    extra: tuple[str, ...] = (),
) -> dict[str, Any]:
    """One `planner plan` in a fresh process: wall time [s] and the reported planning time."""
    cmd = [python, "-m", "planner", "plan", "--json", "--seed", "0", *extra]
    if scene != "default":
        cmd.insert(4, _scene_path(scene))
    if out is not None:
        cmd += ["--out", str(out)]
    t0, c0 = time.perf_counter(), _children_cpu()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=cwd, check=False)
    wall, cpu = time.perf_counter() - t0, _children_cpu() - c0
    if proc.returncode != 0:
        raise SystemExit(f"planner plan failed (exit {proc.returncode}): {proc.stderr.strip()}")
    summary = json.loads(proc.stdout)
    return {"wall": wall, "cpu": cpu, "planning": float(summary["planning_time_s"])}


def _children_cpu() -> float:
    """CPU seconds (user + system) of the finished child processes so far: less sensitive to
    the machine's load than the wall time."""
    import resource

    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _scene_path(name: str) -> str:
    from planner.app.scene import packaged_scene_path

    return str(packaged_scene_path(name))


def with_checkout(env: dict[str, str], checkout: Path | None) -> dict[str, str]:
    """The environment with ``checkout`` first on PYTHONPATH (None: unchanged)."""
    if checkout is None:
        return env
    path = [str(checkout), env.get("PYTHONPATH", "")]
    return {**env, "PYTHONPATH": os.pathsep.join(p for p in path if p)}


def time_imports(env: dict[str, str], repeat: int, scene: str) -> dict[str, Any]:
    """Each of `IMPORTS` alone (median wall [s] over ``repeat`` fresh processes, after numpy),
    and which of `LOADED` a `planner plan --no-view` of the scene loads."""
    out: dict[str, Any] = {"alone": {}}
    for label, statement in IMPORTS.items():
        code = _TIME_IMPORT if label != "numpy" else _TIME_IMPORT.replace("import numpy\n", "", 1)
        runs = []
        for _ in range(repeat):
            proc = subprocess.run([sys.executable, "-c", code, statement], capture_output=True,
                                  text=True, env=env, check=False)  # fmt: skip
            if proc.returncode != 0:
                runs = []
                break
            runs.append(float(proc.stdout.strip().splitlines()[-1]))
        out["alone"][label] = statistics.median(runs) if runs else None
    args = [json.dumps(LOADED), *([] if scene == "default" else [_scene_path(scene)])]
    proc = subprocess.run([sys.executable, "-c", _LOADED_BY_PLAN, *args, "--no-view", "--json"],
                          capture_output=True, text=True, env=env, check=False)  # fmt: skip
    out["loaded_by_plan_no_view"] = json.loads(proc.stderr.strip().splitlines()[-1])
    return out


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
    ap.add_argument("--imports", action="store_true", help="time each library's import alone")
    ap.add_argument("--checkout", type=Path, action="append", default=[],
                    help="also time this checkout's package (interleaved); repeatable")  # fmt: skip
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
        checkouts: list[Path | None] = [None, *args.checkout]
        names = {c: "this checkout" if c is None else str(c) for c in checkouts}
        variants = (
            ("plan --no-view", None, ("--no-view",)),  # nothing is written without --out
            ("plan --out DIR", Path(tmp) / "out", ()),
        )
        for c in checkouts:
            run_plan(args.scene, None, with_checkout(env, c))  # warm the caches (bytecode, numba)
        for label, out, extra in variants:
            runs: dict[Path | None, list[dict[str, Any]]] = {c: [] for c in checkouts}
            for _ in range(args.repeat):  # interleaved: checkout by checkout, run by run
                for c in checkouts:
                    runs[c].append(run_plan(args.scene, out, with_checkout(env, c), extra=extra))
            for c in checkouts:
                wall = statistics.median(r["wall"] for r in runs[c])
                cpu = statistics.median(r["cpu"] for r in runs[c])
                planning = statistics.median(r["planning"] for r in runs[c])
                key = label if c is None else f"{label} [{c}]"
                results[key] = {"wall": wall, "cpu": cpu, "planning": planning, "runs": runs[c]}
                where = "" if len(checkouts) == 1 else f"  {names[c]}"
                print(
                    f"planner {label:15s} wall {wall:6.2f} s   cpu {cpu:6.2f} s   planning "
                    f"{planning:6.2f} s   rest {wall - planning:5.2f} s   (median of "
                    f"{args.repeat}){where}"
                )
        if args.imports:
            for c in checkouts:
                imports = time_imports(with_checkout(env, c), args.repeat, args.scene)
                results["imports" if c is None else f"imports [{c}]"] = imports
                print(f"\nimports, each alone after numpy (median of {args.repeat}), "
                      f"{names[c]}:")  # fmt: skip
                loaded = set(imports["loaded_by_plan_no_view"])
                for lib, seconds in imports["alone"].items():
                    top = lib.split()[0].split(".")[0].replace("OMPL", "ompl")
                    mark = "loaded" if top in loaded else "not loaded"
                    shown = "not installed" if seconds is None else f"{seconds:5.2f} s"
                    print(f"  {lib:24s} {shown:>13s}   by `planner plan --no-view`: {mark}")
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
