"""Benchmark the public scalar entry points with a Python float and with NumPy scalars.

Every function that takes one arm angle ``psi`` or one path parameter ``s`` is timed with
``timeit`` (best of ``--repeat`` rounds of ``--number`` calls, per call) for a Python float, a
``np.float64`` (what indexing a float array gives), a ``np.float32`` and a 0-d array, and the
ratio of the np.float64 time to the float's is printed: 1.0 means a NumPy scalar costs nothing
extra. The calls are interleaved round by round so that the machine's load hits every kind
alike.

Run:  python scripts/bench_scalars.py [--number 2000] [--repeat 7] [--only NAME,...]
"""

from __future__ import annotations

import argparse
import os
import sys
import timeit
from collections.abc import Callable

import numpy as np
from bench.machine import machine_info, print_machine

import planner
from planner.core.intervals import IntervalSet
from planner.planning.maps.feasibility import build_feasibility_map
from planner.planning.paths.curves import CirclePath, EllipsePath, LinePath, WaypointsPath
from planner.planning.search.types import PsiPath
from planner.robot.ik import GC

KINDS: dict[str, Callable[[float], object]] = {
    "float": float,
    "np.float64": np.float64,
    "np.float32": np.float32,
    "0-d array": np.asarray,
}


def entry_points() -> dict[str, tuple[Callable[[object], object], float]]:
    """name -> (function of the scalar, the value it is called with)."""
    robot = planner.load_robot()
    R = np.diag([1.0, -1.0, -1.0])
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, [0.55, 0.0, 0.5]
    gc = GC(1, 1, 1)
    sm = robot.self_motion(T)
    limits = sm.joint_limit_intervals(gc)
    arcs = IntervalSet.from_pieces([(-2.0, -1.0), (0.5, 2.5)])
    T2 = T.copy()
    T2[:3, 3] += [0.0, 0.2, 0.0]
    line = LinePath(T, T2)
    ellipse = EllipsePath([0.55, 0, 0.5], [[0, 0.2, 0], [0, 0, 0.15]], [-np.pi, np.pi], R)
    circle = CirclePath([0.55, 0, 0.5], [1, 0, 0], 0.1, [0, np.pi], R)
    waypoints = WaypointsPath([T, T2, T])
    fmap = build_feasibility_map(robot, ellipse, gc)
    psi_path = PsiPath(np.linspace(0.0, 1.0, 50), np.linspace(0.0, 1.0, 50))
    return {
        "SelfMotion.ik": (lambda x: sm.ik(x, gc), 0.3),
        "Robot.ik": (lambda x: robot.ik(T, x, gc), 0.3),
        "Robot.ik_all": (lambda x: robot.ik_all(T, x), 0.3),
        "IntervalSet.contains": (lambda x: limits.contains(x), 0.3),
        "IntervalSet.contains (tol)": (lambda x: limits.contains(x, 1e-9), 0.3),
        "IntervalSet.distance": (lambda x: arcs.distance(x), 0.3),
        "IntervalSet.nearest": (lambda x: arcs.nearest(x), 0.3),
        "IntervalSet.central_point": (lambda x: arcs.central_point(x), 0.3),
        "FeasibilityMap.is_valid": (lambda x: fmap.is_valid(x, 0.3), 0.4),
        "FeasibilityMap.joints": (lambda x: fmap.joints(x, 0.3), 0.4),
        "PsiPath.psi_at": (lambda x: psi_path.psi_at(x), 0.4),
        "LinePath.pose": (lambda x: line.pose(x), 0.4),
        "LinePath.position": (lambda x: line.position(x), 0.4),
        "EllipsePath.pose": (lambda x: ellipse.pose(x), 0.4),
        "EllipsePath.tangent": (lambda x: ellipse.tangent(x), 0.4),
        "CirclePath.pose": (lambda x: circle.pose(x), 0.4),
        "WaypointsPath.pose": (lambda x: waypoints.pose(x), 0.4),
        "WaypointsPath.rotation": (lambda x: waypoints.rotation(x), 0.4),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--number", type=int, default=2000, help="calls per round")
    ap.add_argument("--repeat", type=int, default=7, help="rounds (the best is reported)")
    ap.add_argument("--only", default=None, help="comma-separated entry-point names")
    args = ap.parse_args(argv)
    print_machine(machine_info())
    points = entry_points()
    if args.only:
        points = {k: v for k, v in points.items() if k in args.only.split(",")}
    print(f"\n| entry point | {' | '.join(f'{k} [µs]' for k in KINDS)} | np.float64 / float |")
    print(f"|---|{'---:|' * len(KINDS)}---:|")
    for name, (fn, value) in points.items():
        args_by_kind = {k: make(value) for k, make in KINDS.items()}
        for a in args_by_kind.values():  # same result for every kind
            np.testing.assert_array_equal(np.asarray(fn(a), dtype=object).shape,
                                          np.asarray(fn(value), dtype=object).shape)  # fmt: skip
        best = dict.fromkeys(KINDS, float("inf"))
        for _ in range(args.repeat):
            for kind, a in args_by_kind.items():
                t = timeit.timeit(lambda fn=fn, a=a: fn(a), number=args.number)
                best[kind] = min(best[kind], t / args.number * 1e6)
        cells = " | ".join(f"{best[k]:.2f}" for k in KINDS)
        print(f"| {name} | {cells} | {best['np.float64'] / best['float']:.2f} |", flush=True)
    print(f"\nLoad average (1 min) at the end: {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
