"""Scaling of `planner batch`: scenes per second against workers, on local processes and Ray.

Each run plans the same list of scenes (the shipped scenes, repeated) through
`planner.app.batch.run_batch` without plots; its wall time counts the workers' start (spawn,
imports, models) as a user sees it. The Ray runs use a local head started here with as many CPUs
as workers (``ray.init`` in a subprocess on 127.0.0.1, stopped at the end); the head's own
start-up is reported apart, as a cluster would already be running.

Run:
    python scripts/bench_batch.py [--repeat N] [--workers 1,2] [--no-ray] [--out DIR]
    (``--repeat 1`` for a run of a few minutes on a loaded 2-core machine)

Prints a Markdown table (also written to DIR/bench_batch.md) and DIR/bench_batch.json.
Exit status: 0 done (differing plans are reported), 2 bad input (or Ray missing without
--no-ray), 1 a bug.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import pickle
import subprocess
import sys
import textwrap
import time
from pathlib import Path
from typing import Any

from planner.app.batch import run_batch
from planner.app.batch.jobs import SceneJob, SceneRow, Status
from planner.errors import PlannerError

REPO = Path(__file__).resolve().parents[1]
SCENES = sorted((REPO / "configs" / "scenes").glob("*.yaml"))

_HEAD = textwrap.dedent(
    """
    import json, logging, sys
    import ray
    ray.init(address="local", num_cpus=int(sys.argv[1]), include_dashboard=False,
             _node_ip_address="127.0.0.1", logging_level=logging.ERROR, log_to_driver=False)
    print(json.dumps({"address": ray._private.worker._global_node.gcs_address}), flush=True)
    sys.stdin.read()
    ray.shutdown()
    """
)


class RayHead:
    """A local Ray head with `cpus` CPUs in a subprocess (context manager; stopped on exit)."""

    def __init__(self, cpus: int) -> None:
        self.cpus = cpus
        self.start_s = float("nan")
        self.address = ""
        self._proc: subprocess.Popen[str] | None = None

    def __enter__(self) -> RayHead:
        t0 = time.perf_counter()
        # Ray turns 127.0.0.1 into the machine's routable address unless told it is not a
        # cluster node (read when Ray is imported: main() sets it for the driver too).
        os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
        env = dict(os.environ, RAY_USAGE_STATS_ENABLED="0")
        self._proc = subprocess.Popen(
            [sys.executable, "-c", _HEAD, str(self.cpus)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            env=env,
            text=True,
        )
        assert self._proc.stdout is not None
        line = self._proc.stdout.readline()
        if not line:
            raise PlannerError(f"the Ray head did not start (exit code {self._proc.wait(60)})")
        self.address = json.loads(line)["address"]
        self.start_s = time.perf_counter() - t0
        return self

    def __exit__(self, *exc: object) -> None:
        if self._proc is not None and self._proc.stdin is not None:
            self._proc.stdin.close()
            try:
                self._proc.wait(60)
            except subprocess.TimeoutExpired:
                self._proc.kill()
                self._proc.wait(10)


def _run(scenes: list[Path], out: Path, **kw: Any) -> dict[str, Any]:
    res = run_batch(scenes, out, plots=False, **kw)
    planned = [r for r in res.rows if r.status is Status.PLANNED]
    if len(planned) != len(res.rows):
        bad = [(r.folder, r.reason) for r in res.rows if not r.success]
        raise PlannerError(f"bench_batch: some scenes were not planned: {bad}")
    return {
        "scenes": len(res.rows),
        "wall_s": res.wall_time_s,
        "scenes_per_s": len(res.rows) / res.wall_time_s,
        "planning_s": sum(r.planning_time_s or 0.0 for r in planned),
        "rows": [(r.folder, r.gc, r.duration_s) for r in res.rows],
    }


def _serialised_bytes(scenes: list[Path]) -> tuple[int, int]:
    """Pickled size of one job (driver -> worker) and of one results row (worker -> driver)."""
    job = SceneJob(0, str(scenes[0]), str(scenes[0]), "/tmp/out/x", None, False)
    row = SceneRow(str(scenes[0]), "x", Status.PLANNED, (1, 1, 1), 1.0, 1.0, 0.01, None, "")
    return len(pickle.dumps(job)), len(pickle.dumps(row))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="bench_batch.py", description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=int, default=2, help="copies of each scene (default 2)")
    p.add_argument("--workers", default="1,2", help="comma-separated worker counts")
    p.add_argument("--no-ray", action="store_true", help="local processes only")
    p.add_argument("--out", type=Path, default=Path("out/bench_batch"), help="output folder")
    args = p.parse_args(argv)
    logging.getLogger("toppra").setLevel(logging.ERROR)
    try:
        counts = [int(w) for w in args.workers.split(",")]
        if args.repeat < 1 or min(counts) < 1:
            raise ValueError
    except ValueError:
        print("bench_batch: --repeat and --workers: expected positive integers", file=sys.stderr)
        return 2
    if not args.no_ray:
        os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")  # loopback only
        try:
            import ray  # noqa: F401
        except ImportError:
            print(
                "bench_batch: Ray is missing: pip install '.[cluster]' (or --no-ray)",
                file=sys.stderr,
            )
            return 2
    scenes = [s for s in SCENES for _ in range(args.repeat)]
    load_before = os.getloadavg()[0]
    results: list[dict[str, Any]] = []
    for w in counts:
        r = _run(scenes, args.out / f"local-{w}", workers=w)
        results.append(dict(r, executor="local processes", workers=w, start_s=None))
        print(f"local, {w} workers: {r['scenes_per_s']:.3f} scenes/s", file=sys.stderr)
    if not args.no_ray:
        for w in counts:
            with RayHead(w) as head:
                r = _run(scenes, args.out / f"ray-{w}", ray_address=head.address)
            results.append(dict(r, executor="Ray (local head)", workers=w, start_s=head.start_s))
            print(f"ray, {w} workers: {r['scenes_per_s']:.3f} scenes/s", file=sys.stderr)
    load_after = os.getloadavg()[0]
    reference = results[0]["rows"]
    differing = sorted(
        {a[0] for r in results for a, b in zip(r["rows"], reference, strict=True) if a != b}
    )
    same = not differing
    job_b, row_b = _serialised_bytes(scenes)
    lines = [
        "| executor | workers | scenes | wall [s] | scenes/s | speed-up | Σ planning [s] "
        "| head start [s] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    base = {r["executor"]: r["scenes_per_s"] for r in results if r["workers"] == counts[0]}
    for r in results:
        start = "" if r["start_s"] is None else f"{r['start_s']:.1f}"
        lines.append(
            f"| {r['executor']} | {r['workers']} | {r['scenes']} | {r['wall_s']:.1f} "
            f"| {r['scenes_per_s']:.3f} | {r['scenes_per_s'] / base[r['executor']]:.2f} "
            f"| {r['planning_s']:.1f} | {start} |"
        )
    lines += [
        "",
        "Same gc and trajectory duration per scene on every run: "
        + (
            "yes."
            if same
            else f"no, for {', '.join(differing)} (a search that ran out of its "
            "time limit on one run finds another plan)."
        ),
        f"Load average (1 min) {load_before:.1f} before, {load_after:.1f} after"
        f" ({os.cpu_count()} CPUs).",
        f"Serialised per scene: {job_b} B job out, {row_b} B row back (pickle).",
    ]
    table = "\n".join(lines)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "bench_batch.md").write_text(table + "\n")
    for r in results:
        r.pop("rows")
    payload = {
        "results": results,
        "differing_scenes": differing,
        "load_average": [load_before, load_after],
        "job_bytes": job_b,
        "row_bytes": row_b,
    }
    (args.out / "bench_batch.json").write_text(json.dumps(payload, indent=2) + "\n")
    print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
