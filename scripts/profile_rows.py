"""Profile the rows of issue 26's speed table with py-spy: where the time of each plan goes.

Each row runs in a process of its own under ``py-spy record`` (sampling, no instrumentation:
the timings are those of a normal run). A row builds its scene, robot and collision model,
plans once to warm up (numba kernels loaded, caches filled), then plans again and again for
``--seconds``; only that steady state is sampled (py-spy starts at the warm-up's end, by pid).
The start-up row samples a whole `planner plan --no-view` process instead. The samples are
folded per function (file and name, every line of it together) into two tables per row:

- own: the samples whose innermost Python frame is the function (its own code, and the C/C++
  it calls directly: coal, Pinocchio, numba kernels, OMPL appear as their Python caller);
- cumulative: the samples with the function anywhere on the stack (each sample counted once);
- own time by package: the own samples summed per package (``planner/sets/collision``,
  ``planner/planning/strategies``, ... for the project; numpy, scipy, toppra, importlib ...).

Rows: default_margin, tabletop_margin, fig27_margin (the scene's margin objective);
default_feasible, tabletop_feasible, fig27_feasible (``objective: feasible``); reach (the
shipped tabletop_reach scene: start configuration -> goal pose among obstacles);
drake_blocked (the default ellipse with Drake's iiwa URDF and gc (1, 1, 1): refused, planned
once, not warmed up); startup (`planner plan --no-view --json` in a fresh process).

Run:  python scripts/profile_rows.py [ROW ...] [--seconds 8] [--rate 200] [--top 15]
                                     [--markdown PATH] [--raw-dir DIR]
      python scripts/profile_rows.py --run ROW --seconds S   # one row, in this process (what
                                                              # py-spy samples)

Needs py-spy (``pip install py-spy``) and permission to ptrace the child (root, or
kernel.yama.ptrace_scope = 0).
"""

from __future__ import annotations

import argparse
import collections
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

_REPO = Path(__file__).resolve().parents[1]
DRAKE = _REPO / "tests" / "data" / "drake_iiwa14.urdf"

#: row -> (packaged scene, objective override or None)
PLAN_ROWS = {
    "default_margin": ("default", None),
    "tabletop_margin": ("tabletop", None),
    "fig27_margin": ("paper_fig27", None),
    "default_feasible": ("default", "feasible"),
    "tabletop_feasible": ("tabletop", "feasible"),
    "fig27_feasible": ("paper_fig27", "feasible"),
    "reach": ("tabletop_reach", None),
}
ROWS = [*PLAN_ROWS, "drake_blocked", "startup"]

_FRAME = re.compile(r"^(?P<name>.*?) \((?P<file>.*?)(?::\d+)?\)$")


def _scene(row: str):  # -> Scene (imported lazily)
    from planner.app.pipeline import with_objective_type
    from planner.app.scene import load_scene, packaged_scene_path

    if row == "drake_blocked":
        text = packaged_scene_path("default").read_text()
        text = text.replace("urdf: iiwa14", f"urdf: {DRAKE}")
        text = text.replace("task:\n", "task:\n  gc: [1, 1, 1]\n")
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "drake_default.yaml"
            path.write_text(text)
            return load_scene(path)
    name, objective = PLAN_ROWS[row]
    return with_objective_type(load_scene(packaged_scene_path(name)), objective)


def run_row(row: str, seconds: float, ready: Path | None = None) -> int:
    """Plan the row's scene repeatedly for ``seconds`` after one warm-up plan; returns the count.

    ``ready`` (a file) is written after the warm-up: the profiler starts sampling then.
    """
    from planner.app.pipeline import plan_scene, robot_for_scene
    from planner.errors import NoPlanError
    from planner.sets.collision import CollisionModel

    scene = _scene(row)
    robot = robot_for_scene(scene)
    collision = CollisionModel.from_scene(scene, robot)

    def once() -> None:
        try:
            plan_scene(scene, robot=robot, collision=collision, plots=False, bag=False)
        except NoPlanError:
            if row != "drake_blocked":
                raise

    if row != "drake_blocked":
        once()  # warm-up: not sampled
    if ready is not None:
        ready.write_text("ready")
        time.sleep(0.3)  # let py-spy attach
    n, t0 = 0, time.perf_counter()
    while True:
        once()
        n += 1
        if row == "drake_blocked" or time.perf_counter() - t0 >= seconds:
            break
    print(f"{row}: {n} plans in {time.perf_counter() - t0:.2f} s", file=sys.stderr)
    return n


def fold(raw: str) -> tuple[collections.Counter[str], collections.Counter[str], int]:
    """(own, cumulative, total) sample counts per function from py-spy's raw (collapsed) output."""
    own: collections.Counter[str] = collections.Counter()
    cum: collections.Counter[str] = collections.Counter()
    total = 0
    for line in raw.splitlines():
        stack, _, count = line.rpartition(" ")
        if not stack or not count.isdigit():
            continue
        n = int(count)
        frames = [_short(f) for f in stack.split(";")]
        frames = [f for f in frames if f]
        if not frames:
            continue
        total += n
        own[frames[-1]] += n
        for f in set(frames):
            cum[f] += n
    return own, cum, total


def _short(frame: str) -> str:
    """``name (path:line)`` -> ``path-inside-its-package:name``."""
    m = _FRAME.match(frame.strip())
    if m is None:
        return frame.strip()
    file = m["file"]
    for marker in ("/site-packages/", str(_REPO) + "/", "/lib/python3"):
        if marker in file:
            file = file.split(marker, 1)[1]
            break
    if (
        file.startswith("process ")
        or m["name"].startswith("process ")
        or file.endswith("profile_rows.py")
    ):
        return ""  # py-spy's process root frame, this script's harness
    return f"{file}:{m['name']}"


def by_package(own: collections.Counter[str]) -> collections.Counter[str]:
    """Own time per package: ``planner/<layer>[/<sub-package>]`` for the project, else the
    top-level package (``numpy``, ``scipy``, ``toppra``, ``<frozen importlib...>`` ...)."""
    out: collections.Counter[str] = collections.Counter()
    for name, n in own.items():
        file = name.rsplit(":", 1)[0]
        parts = file.split("/")
        key = "/".join(parts[:-1][:3]) if parts[0] == "planner" and len(parts) > 1 else parts[0]
        out[key.removesuffix(".py")] += n
    return out


def table(
    counter: collections.Counter[str], total: int, top: int, skip_all: bool = False
) -> list[str]:
    """Markdown rows: share, samples and function, largest first (``skip_all``: without the
    functions on 99 % of the samples or more, named in one line after the table)."""
    lines = ["| share | samples | function |", "|---:|---:|---|"]
    always = [name for name, n in counter.items() if n >= 0.99 * total] if skip_all else []
    for name, n in [(k, v) for k, v in counter.most_common() if k not in always][:top]:
        lines.append(f"| {100 * n / total:.1f} % | {n} | `{name}` |")
    if always:
        lines += [
            "",
            "On 99 % of the samples or more (left out above): "
            + ", ".join(f"`{a}`" for a in always),
        ]
    return lines


def profile(row: str, seconds: float, rate: int, raw_dir: Path) -> tuple[str, float]:
    """Sample one row with py-spy; returns the raw output and the wall time sampled."""
    py_spy = shutil.which("py-spy") or str(Path(sys.executable).with_name("py-spy"))
    raw_path = raw_dir / f"{row}.txt"
    path = [str(_REPO), os.environ.get("PYTHONPATH", "")]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in path if p))
    if row == "startup":
        cmd = [py_spy, "record", "--format", "raw", "--rate", str(rate), "-o", str(raw_path),
               "--", sys.executable, "-m", "planner", "plan", "--no-view", "--json"]  # fmt: skip
        subprocess.run(cmd, env=env, check=False, capture_output=True)  # warm the caches
        t0 = time.perf_counter()
        subprocess.run(cmd, env=env, check=True, capture_output=True)
        return raw_path.read_text(), time.perf_counter() - t0
    ready = raw_dir / f"{row}.ready"
    ready.unlink(missing_ok=True)
    child = subprocess.Popen(
        [sys.executable, __file__, "--run", row, "--seconds", str(seconds), "--ready", str(ready)],
        env=env,
    )
    while not ready.exists():
        if child.poll() is not None:
            raise SystemExit(f"{row}: the row's process ended before its warm-up finished")
        time.sleep(0.05)
    t0 = time.perf_counter()
    spy = subprocess.run(
        [
            py_spy,
            "record",
            "--format",
            "raw",
            "--rate",
            str(rate),
            "-o",
            str(raw_path),
            "--pid",
            str(child.pid),
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    wall = time.perf_counter() - t0
    if child.wait() != 0 or not raw_path.exists():
        raise SystemExit(f"{row}: failed ({spy.stderr.strip()[-300:]})")
    return raw_path.read_text(), wall


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("rows", nargs="*", help=f"rows (default all): {', '.join(ROWS)}")
    ap.add_argument("--seconds", type=float, default=8.0, help="steady-state time sampled per row")
    ap.add_argument("--rate", type=int, default=200, help="py-spy samples per second")
    ap.add_argument("--top", type=int, default=15, help="functions per table")
    ap.add_argument("--markdown", type=Path, help="append the tables to this file")
    ap.add_argument("--raw-dir", type=Path, help="keep py-spy's raw output here")
    ap.add_argument("--run", metavar="ROW", help=argparse.SUPPRESS)
    ap.add_argument("--ready", type=Path, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.run:
        run_row(args.run, args.seconds, args.ready)
        return 0
    rows = args.rows or ROWS
    bad = [r for r in rows if r not in ROWS]
    if bad:
        ap.error(f"unknown rows {bad}; choose from {ROWS}")
    out: list[str] = [
        f"Profiled {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; command: "
        f"`python scripts/profile_rows.py {' '.join(argv if argv is not None else sys.argv[1:])}`",
        "",
    ]
    with tempfile.TemporaryDirectory() as tmp:
        raw_dir = args.raw_dir or Path(tmp)
        raw_dir.mkdir(parents=True, exist_ok=True)
        for row in rows:
            load0 = os.getloadavg()[0]
            raw, wall = profile(row, args.seconds, args.rate, raw_dir)
            own, cum, total = fold(raw)
            load1 = os.getloadavg()[0]
            out += [f"### {row}", "",
                    f"{total} samples over {wall:.1f} s wall at {args.rate} Hz; load average "
                    f"(1 min) {load0:.2f} before, {load1:.2f} after.", "",
                    "Own time:", "", *table(own, total, args.top), "",
                    "Cumulative:", "", *table(cum, total, args.top, skip_all=True), "",
                    "Own time by package:", "", *table(by_package(own), total, 10), ""]  # fmt: skip
            print("\n".join(out[-(2 * args.top + 30) :]), flush=True)
    if args.markdown:
        with open(args.markdown, "a") as f:
            f.write("\n".join(out) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
