"""Running the benchmark jobs here or on `planner.app.batch.runner` (processes or Ray)."""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

from bench.runners import failed_row, init_worker, run_job
from bench.suite import Suite
from planner.app.batch.runner import ItemOutcome, run_items

#: The folder holding the `bench` package: Ray workers need it on their path.
SCRIPTS = str(Path(__file__).resolve().parents[1])


class Progress:
    """A one-line progress bar on stderr (plain lines every 10 % when not a terminal)."""

    def __init__(self, total: int, enabled: bool = True):
        self.total = total
        self.done = 0
        self.t0 = time.perf_counter()
        self.enabled = enabled
        self.tty = sys.stderr.isatty()
        self._last_decile = -1

    def update(self, label: str) -> None:
        self.done += 1
        if not self.enabled:
            return
        el = time.perf_counter() - self.t0
        eta = el / self.done * (self.total - self.done)
        frac = self.done / self.total
        if self.tty:
            bar = "#" * int(30 * frac) + "." * (30 - int(30 * frac))
            sys.stderr.write(
                f"\r[{bar}] {self.done}/{self.total} {el:5.0f} s, eta {eta:4.0f} s  "
                f"{label[:40]:<40}"
            )
            if self.done == self.total:
                sys.stderr.write("\n")
        elif int(10 * frac) > self._last_decile:
            self._last_decile = int(10 * frac)
            sys.stderr.write(f"{100 * frac:3.0f} % ({self.done}/{self.total}) {el:.0f} s\n")
        sys.stderr.flush()


def run_jobs(
    suite: Suite,
    jobs: list[tuple[str, str, int]],
    workers: int,
    progress: bool = True,
    verbose: bool = False,
    ray_address: str | None = None,
) -> list[dict[str, Any]]:
    """Run the jobs in this process (workers = 1), in `workers` worker processes, or on Ray.

    A job whose worker dies is a failed row with the reason; the other jobs' rows are kept.

    Raises:
        PlannerError: a bad Ray address, Ray missing or not reachable.
    """
    bar = Progress(len(jobs), progress)
    rows: list[dict[str, Any]] = []
    if workers <= 1 and ray_address is None:
        init_worker(suite, verbose)
        for job in jobs:
            rows.append(run_job(job))
            bar.update(f"{job[1]} {job[0]} seed {job[2]}")
        return rows

    def done(o: ItemOutcome) -> None:
        job = jobs[o.index]
        bar.update(f"{job[1]} {job[0]} seed {job[2]}")

    outcomes = run_items(
        run_job,
        jobs,
        workers=min(workers, len(jobs)),
        ray_address=ray_address,
        initializer=init_worker,
        initargs=(suite, verbose),
        on_done=done,
        pythonpath=[SCRIPTS],
    )
    for o in outcomes:
        rows.append(o.value if o.error is None else failed_row(suite, jobs[o.index], o.error))
    return rows
