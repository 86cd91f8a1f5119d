"""Compile (or load from numba's on-disk cache) the package's kernels for the product's types.

`compile_all` calls every numba kernel that `planner plan` and the IK / limit-set API reach,
once, with the argument types the product passes (one specialisation each: the tests check
that a default plan afterwards compiles nothing new). Run it where the first-run compile is
better paid up front, e.g. a container build step::

    python -m planner.app.kernels

The wheel build does the same (``hatch_build.py``) and ships the cache it writes. Not covered:
the scan kernels of `planner.sets.collision.scan.kernels`, used only by robot models with geometry
on a general carrier (never by the packaged iiwa), and the point-cloud distance kernel of
`planner.sets.collision.cloud.kernels` (scenes with ``pointcloud`` obstacles); they compile on
first use.
"""

from __future__ import annotations

import argparse
import logging
import sys
import time

import numpy as np

log = logging.getLogger(__name__)


def compile_all() -> dict[str, float]:
    """Compile or load every kernel group; returns the seconds [s] each group took.

    Groups: ``ik_limits`` (`planner.robot.self_motion.compile_kernels`: the IK and the
    joint-limit sets), ``programme`` (`planner.planning.strategies.margin.lazy_dp.dp_solve`: the
    bottleneck
    programme's forward pass and read-back), ``corridor`` (`CorridorArrays.contains`),
    ``margin`` (the margin objective's joint term, bounds, placements and witness bounds),
    ``broad`` (the collision broad phase, `planner.sets.collision.broad.kernels.decided_rows`).
    """
    from planner.robot.self_motion import compile_kernels

    out = {"ik_limits": compile_kernels()}
    t0 = time.perf_counter()
    from planner.planning.strategies.margin.lazy_dp import dp_solve

    dp_solve(np.arange(12.0).reshape(3, 4), 1, -1)
    out["programme"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    from planner.core.intervals import IntervalSet
    from planner.planning.maps.corridor_arrays import CorridorArrays

    full = IntervalSet([(-np.pi, np.pi)])
    corridor = CorridorArrays.build(np.array([0.0, 1.0]), [full, full], 1.0)
    corridor.contains(np.array([0.5]), np.array([0.0]), 1e-9)
    out["corridor"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    _compile_margin_kernels()
    out["margin"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    _compile_broad_kernels()
    out["broad"] = time.perf_counter() - t0
    for name, seconds in out.items():
        log.info("kernels %s: %.2f s", name, seconds)
    return out


def _ro(a: np.ndarray) -> np.ndarray:
    """a, read-only (as the robot's limits and a chain's arrays are)."""
    a.setflags(write=False)
    return a


def _compile_margin_kernels() -> None:
    """The margin objective's kernels (joint term, sorted bounds, chain placements, witness
    tightening) on tiny inputs of the product's types (numpy and numba only: no coal)."""
    from planner.planning.objectives.kernels import joint_term
    from planner.planning.strategies.margin.witness_kernels import tighten
    from planner.sets.collision.bound_kernels import sorted_bounds
    from planner.sets.collision.chain_kernels import chain_placements

    i1 = np.zeros(1, dtype=np.int64)
    joint_term(np.zeros((2, 7)), _ro(np.full(7, -1.0)), _ro(np.ones(7)), 0.0, 0.1)
    sorted_bounds(np.zeros((2, 3, 3)), i1, i1, np.zeros((1, 3)), np.ones((1, 3)), np.ones(1),
                  i1 + 1, i1, i1 + 1, np.ones(1), 2)  # fmt: skip
    base = _ro(np.hstack([np.eye(3), np.zeros((3, 1))]))
    placements = _ro(np.repeat(np.eye(4)[None, :3], 7, axis=0))
    axes = _ro(np.tile([0.0, 0.0, 1.0], (7, 1)))
    chain_placements(base, placements, axes, np.zeros((2, 7)), i1, np.eye(4)[None].copy())
    k_n, n = 3, 4
    tighten(np.zeros((k_n * n, 7)), np.zeros((k_n, n)), np.zeros((k_n, n), dtype=bool),
            i1, i1, i1, np.zeros((1, 3)), np.ones((1, 3)), 1, 1, 0.0, 0.02, 1e-6,
            np.zeros((k_n * n, 8, 3, 4)), np.zeros(k_n * n, dtype=bool),
            base, placements, axes)  # fmt: skip


def _compile_broad_kernels() -> None:
    """The broad phase of the yes/no collision checks on a tiny input of the product's types
    (a chain's arrays read-only, the tables writable)."""
    from planner.sets.collision.broad.kernels import decided_rows

    base = _ro(np.hstack([np.eye(3), np.zeros((3, 1))]))
    placements = _ro(np.repeat(np.eye(4)[None, :3], 7, axis=0))
    axes = _ro(np.tile([0.0, 0.0, 1.0], (7, 1)))
    i1, i2 = np.zeros(1, dtype=np.int64), np.array([0, 1], dtype=np.int64)
    decided_rows(base, placements, axes, np.zeros((2, 7)), i1, np.zeros((1, 3)), np.ones(1),
                 i1, i1 + 1, i1, np.eye(4)[None].copy(), i1, np.zeros((1, 5)), np.ones(1),
                 i2 * 0, np.zeros((1, 15)), i2 * 0, i2 * 0, 1, 0.0, 0.0)  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    """``python -m planner.app.kernels [--quiet]``: compile every kernel, print the seconds."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quiet", action="store_true", help="print nothing")
    args = ap.parse_args(argv)
    times = compile_all()
    if not args.quiet:
        for name, seconds in times.items():
            print(f"{name:10s} {seconds:6.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
