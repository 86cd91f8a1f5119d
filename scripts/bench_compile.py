"""Benchmark numba's first-run cost of `planner plan`: compile time and signatures per kernel.

Runs the `planner plan` command in-process (the CLI's `main`, as the console script does) in
fresh child processes:

* **cold**: an empty numba cache (a fresh ``NUMBA_CACHE_DIR``): every kernel the default plan
  reaches is compiled. Per dispatcher (kernels and the ``@njit`` helpers they call): the
  signatures it was compiled for during the run, the compile time spent in it (exclusive of
  the dispatchers it compiled in turn) and inclusive; per numba compiler pass, the exclusive
  time summed over all compiles (where the compile time goes: typing, lowering + LLVM, ...).
* **warm**: the same cache again, a second process: the time each kernel takes to load from
  the on-disk cache (``Dispatcher.compile`` on a cache hit).
* ``--opt 0 1 2 3``: one cold run per ``NUMBA_OPT`` level (numba's default is 3): total compile
  time, then the same plan again in the same process (everything compiled: the run time at
  that level) and a micro-benchmark of the IK / limit-set kernels.

A kernel compiled for several signatures pays several times: the run fails (exit 1) with
``--strict`` if a kernel of the package has more than one.

``--tree`` runs the children from a scratch copy of the package with its ``__pycache__``
removed and no ``NUMBA_CACHE_DIR`` (numba's default in-tree cache), as right after installing.

Run:  python scripts/bench_compile.py [--opt 0 1 2 3] [--repeat 3] [--tree] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

_REPO = Path(__file__).resolve().parents[1]

_CHILD = r"""
import io, json, os, sys, time
w0 = time.perf_counter()
from numba.core import event as ev
from numba.core.dispatcher import Dispatcher

stack = []          # open events: [kind, name, t0, nested (all), nested compiles]
comp = {}           # dispatcher name -> {"excl", "incl", "n"}
passes = {}         # pass name -> exclusive seconds
loads = {}          # dispatcher name -> seconds spent in Dispatcher.compile on a cache hit


def _name(d):
    f = d.py_func
    return f"{f.__module__}.{f.__qualname__}"


class _Listener(ev.Listener):
    def on_start(self, event):
        if event.kind == "numba:compile":
            key = ("compile", _name(event.data["dispatcher"]))
        else:
            key = ("pass", event.data["name"])
        stack.append([key[0], key[1], time.perf_counter(), 0.0, 0.0])

    def on_end(self, event):
        kind, name, t0, nested, nested_compiles = stack.pop()
        incl = time.perf_counter() - t0
        if stack:
            stack[-1][3] += incl
            stack[-1][4] += incl if kind == "compile" else nested_compiles
        if kind == "compile":
            c = comp.setdefault(name, {"excl": 0.0, "incl": 0.0, "n": 0})
            c["n"] += 1
            c["incl"] += incl
            c["excl"] += incl - nested_compiles
        else:
            passes[name] = passes.get(name, 0.0) + incl - nested


ev.register("numba:compile", _Listener())
ev.register("numba:run_pass", _Listener())

_orig_compile = Dispatcher.compile


def _timed_compile(self, sig):
    hits = sum(self._cache_hits.values())
    t0 = time.perf_counter()
    try:
        return _orig_compile(self, sig)
    finally:
        if sum(self._cache_hits.values()) > hits:
            n = _name(self)
            loads[n] = loads.get(n, 0.0) + time.perf_counter() - t0


Dispatcher.compile = _timed_compile

from planner.app.cli import main

argv = json.loads(sys.argv[1])
t0 = time.perf_counter()
code = main(argv, out=io.StringIO(), err=io.StringIO())
first = time.perf_counter() - t0
if code != 0:
    raise SystemExit(f"planner plan exited {code}")
again = []
for _ in range(int(sys.argv[2])):
    t1 = time.perf_counter()
    main(argv, out=io.StringIO(), err=io.StringIO())
    again.append(time.perf_counter() - t1)

micro = {}
if sys.argv[3] == "1":
    import numpy as np
    import planner
    robot = planner.load_robot()
    T = robot.fk(np.full(7, 0.3))
    sm = robot.self_motion(T)
    psi = np.linspace(-3.0, 3.0, 100_000)
    sm.ik(psi, (1, 1, 1)); sm.joint_limit_intervals((1, 1, 1)); robot.ik(T, 0.1, (1, 1, 1))
    def best(f, n):
        out = []
        for _ in range(5):
            t = time.perf_counter()
            for _ in range(n):
                f()
            out.append((time.perf_counter() - t) / n)
        return min(out)
    micro["ik_batch_100k_s"] = best(lambda: sm.ik(psi, (1, 1, 1)), 5)
    micro["joint_limit_intervals_s"] = best(lambda: sm.joint_limit_intervals((1, 1, 1)), 2000)
    micro["ik_one_shot_s"] = best(lambda: robot.ik(T, 0.1, (1, 1, 1)), 20000)
    micro["self_motion_s"] = best(lambda: robot.self_motion(T), 20000)

sigs = {}
for mod_name, mod in list(sys.modules.items()):
    if not mod_name.startswith("planner"):
        continue
    for attr, obj in vars(mod).items():
        if isinstance(obj, Dispatcher) and obj.py_func.__module__ == mod_name:
            sigs[_name(obj)] = [str(s) for s in obj.signatures]
print(json.dumps({
    "total_s": time.perf_counter() - w0, "first_s": first, "again_s": again,
    "compile": comp, "passes": passes, "loads": loads, "signatures": sigs, "micro": micro,
    "opt": os.environ.get("NUMBA_OPT", "3 (default)"),
}))
"""


def run_child(
    env: dict[str, str], argv: list[str], again: int, micro: bool, cwd: Path | None = None
) -> dict[str, Any]:
    """One child process; its JSON result."""
    proc = subprocess.run(
        [sys.executable, "-c", _CHILD, json.dumps(argv), str(again), "1" if micro else "0"],
        capture_output=True,
        text=True,
        env=env,
        cwd=cwd,
        check=False,
    )
    if proc.returncode != 0:
        raise SystemExit(f"child failed ({proc.returncode}):\n{proc.stderr[-3000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])  # type: ignore[no-any-return]


def scratch_tree(tmp: Path) -> Path:
    """A copy of the package without any __pycache__ (numba's in-tree cache included)."""
    dst = tmp / "tree"
    skip = shutil.ignore_patterns("__pycache__")
    shutil.copytree(_REPO / "planner", dst / "planner", ignore=skip)
    for extra in ("urdf", "configs"):
        shutil.copytree(_REPO / extra, dst / extra)
    return dst


def print_cold(res: dict[str, Any], warm: dict[str, Any] | None) -> None:
    """The per-kernel table of a cold run (and the cache loads of the warm run)."""
    comp = res["compile"]
    total = sum(c["excl"] for c in comp.values())
    print(f"cold run: {res['total_s']:.2f} s in the process, the plan command {res['first_s']:.2f}"
          f" s, of it compiling {total:.2f} s ({len(comp)} dispatchers compiled)")  # fmt: skip
    loads = (warm or {}).get("loads", {})
    print(f"\n{'dispatcher':58s} {'sigs':>4s} {'excl s':>7s} {'incl s':>7s} {'load s':>7s}")
    for name, c in sorted(comp.items(), key=lambda kv: -kv[1]["excl"]):
        nsig = len(res["signatures"].get(name, [])) or c["n"]
        ld = f"{loads[name]:7.3f}" if name in loads else "      -"
        short = name.removeprefix("planner.")
        print(f"{short:58s} {nsig:4d} {c['excl']:7.3f} {c['incl']:7.3f} {ld}")
    multi = {k: v for k, v in res["signatures"].items() if len(v) > 1}
    if multi:
        print("\ncompiled for more than one signature:")
        for k, v in multi.items():
            print(f"  {k}:")
            for s in v:
                print(f"      {s}")
    print("\ncompiler passes (exclusive, summed over all compiles):")
    for name, t in sorted(res["passes"].items(), key=lambda kv: -kv[1])[:8]:
        print(f"  {name:40s} {t:6.2f} s")
    if warm is not None:
        print(f"\nwarm run (same cache): {warm['total_s']:.2f} s in the process, the plan command "
              f"{warm['first_s']:.2f} s; cache loads {sum(loads.values()):.3f} s "
              f"({len(loads)} kernels)")  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; print the tables (and write JSON with --json)."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scene", default=None, help="scene file (default: the packaged scene)")
    ap.add_argument("--opt", type=int, nargs="*", default=[], help="NUMBA_OPT levels to compare")
    ap.add_argument("--repeat", type=int, default=3, help="warm plans per --opt level")
    ap.add_argument("--tree", action="store_true", help="scratch copy, in-tree numba cache")
    ap.add_argument("--strict", action="store_true", help="fail if a kernel has >1 signature")
    ap.add_argument("--json", type=Path, help="write the results here")
    args = ap.parse_args(argv)
    plan = ["plan", "--seed", "0", "--json"] + ([args.scene] if args.scene else [])
    print(f"load average at start: {os.getloadavg()}")
    results: dict[str, Any] = {"plan_argv": plan}
    with tempfile.TemporaryDirectory() as tmp_s:
        tmp = Path(tmp_s)
        env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "NUMBA_OPT")}
        cwd = None
        if args.tree:
            tree = scratch_tree(tmp)
            env["PYTHONPATH"] = os.pathsep.join([str(tree), env.get("PYTHONPATH", "")])
            cwd = tree
        else:
            env["NUMBA_CACHE_DIR"] = str(tmp / "cache")
        cold = run_child(env, plan, 0, False, cwd)
        warm = run_child(env, plan, 0, False, cwd)
        results.update(cold=cold, warm=warm)
        print_cold(cold, warm)
        if args.opt:
            print(f"\n{'NUMBA_OPT':>9s} {'compile s':>9s} {'first plan s':>12s} "
                  f"{'warm plan s':>11s} {'IK 100k ms':>10s} {'limits us':>9s} "
                  f"{'one-shot us':>11s}")  # fmt: skip
            results["opt"] = {}
            for level in args.opt:
                e = {**env, "NUMBA_OPT": str(level), "NUMBA_CACHE_DIR": str(tmp / f"o{level}")}
                r = run_child(e, plan, args.repeat, True, cwd)
                results["opt"][level] = r
                ct = sum(c["excl"] for c in r["compile"].values())
                m = r["micro"]
                print(f"{level:9d} {ct:9.2f} {r['first_s']:12.2f} {min(r['again_s']):11.3f} "
                      f"{m['ik_batch_100k_s'] * 1e3:10.2f} "
                      f"{m['joint_limit_intervals_s'] * 1e6:9.2f} "
                      f"{m['ik_one_shot_s'] * 1e6:11.2f}")  # fmt: skip
    print(f"\nload average at the end: {os.getloadavg()}")
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))
    multi = [k for k, v in cold["signatures"].items() if len(v) > 1]
    if args.strict and multi:
        print(f"FAIL: {len(multi)} kernels compiled for more than one signature")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
