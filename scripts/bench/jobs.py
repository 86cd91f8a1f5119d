"""Running the benchmark jobs: in this process or in spawned worker processes, with progress."""

from __future__ import annotations

import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

from bench.runners import init_worker, run_job
from bench.suite import Suite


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
) -> list[dict[str, Any]]:
    """Run the jobs in this process (workers = 1) or in `workers` spawned processes."""
    bar = Progress(len(jobs), progress)
    rows: list[dict[str, Any]] = []
    if workers <= 1:
        init_worker(suite, verbose)
        for job in jobs:
            rows.append(run_job(job))
            bar.update(f"{job[1]} {job[0]} seed {job[2]}")
        return rows
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")  # one core per worker
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(
        max_workers=workers, mp_context=ctx, initializer=init_worker, initargs=(suite, verbose)
    ) as pool:
        futures = {pool.submit(run_job, job): job for job in jobs}
        for fut in as_completed(futures):
            job = futures[fut]
            rows.append(fut.result())
            bar.update(f"{job[1]} {job[0]} seed {job[2]}")
    return rows
