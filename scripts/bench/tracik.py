"""The MoveIt-style peer: computeCartesianPath-style greedy path following on TRAC-IK.

MoveIt's ``computeCartesianPath`` with the TRAC-IK kinematics plugin, rebuilt on the PyPI
``pytracik`` bindings (TRAC-IK in C++, KDL chain from the URDF): the tool path is cut into
steps of at most 1 cm of travel and 0.05 rad of turn (`bench.waypoints.waypoint_grid`), each
step's pose is solved by TRAC-IK seeded with the previous step's joints, and the try ends at a
step whose IK fails, whose largest joint change exceeds the jump threshold, or whose
configuration is invalid. Validity is the project's `JointSpaceChecker` (joint limits and the
scene's collision model through its C++ check, `CollisionModel.free_q`), the same checker every
7-D baseline uses; TRAC-IK's joint limits are the URDF's shrunk by the suite's IK limit margin,
as for the numerical IK of the other baselines. As in MoveIt only the steps' configurations are
checked, not the motion between them; the result is timed and verified at every control step by
the benchmark like every other method's. The start at s = 0 is a TRAC-IK solution from a random
seed, retried until one is valid (MoveIt would start from the robot's current state, which these
path tasks do not fix).
"""

from __future__ import annotations

import contextlib
import os
import sys
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from bench.counting import configs_checked
from bench.results import JointPath
from bench.validate import _positive_float, _positive_int
from bench.waypoints import waypoint_grid
from planner.errors import InputError
from planner.planning.motion.joint_motion import JointSpaceChecker

if TYPE_CHECKING:
    from planner.planning.paths.spec import CartesianPath
    from planner.robot.model import Robot

FloatArray = NDArray[np.float64]

__all__ = ["TracIKParams", "tracik_cartesian_path", "tracik_solver"]


@dataclass(frozen=True)
class TracIKParams:
    """Tuning of `tracik_cartesian_path` (defaults used by the benchmarks).

    Attributes:
        step_m, step_rad, n_min, n_max: steps along the path (`waypoint_grid`): 1 cm of tool
            travel or 0.05 rad of tool turn (MoveIt's usual eef_step is 1 cm).
        jump_threshold: a step whose largest joint change exceeds this fails [rad] (MoveIt's
            absolute revolute jump threshold).
        start_attempts: tries, each from a new valid start solution.
        start_max_attempts: TRAC-IK solves (random seeds) allowed for each start solution.
        timeout: TRAC-IK wall-clock budget per solve [s]. TRAC-IK's (and MoveIt's) default is
            5 ms; with Speed a solve returns at its first solution (well under 1 ms for a
            seeded 1 cm step), so the budget only matters for a solve that would otherwise run
            out of time, which on the shared machine (load 7-10) happened on most tasks: 50 ms
            here makes the outcome independent of the load (measured: 3 of 18 runs successful
            at 5 ms with 2 workers, 13 of 18 at 50 ms, no failure left from the budget).
        eps: TRAC-IK Cartesian error tolerance (its default, 1e-6 m / rad per component).
    """

    step_m: float = 0.01
    step_rad: float = 0.05
    n_min: int = 11
    n_max: int = 151
    jump_threshold: float = 0.3
    start_attempts: int = 5
    start_max_attempts: int = 1000
    timeout: float = 0.05
    eps: float = 1e-6

    def __post_init__(self) -> None:
        _positive_float(self.jump_threshold, "jump_threshold")
        _positive_int(self.start_attempts, "start_attempts")
        _positive_int(self.start_max_attempts, "start_max_attempts")
        _positive_float(self.timeout, "timeout")
        _positive_float(self.eps, "eps")


_SOLVERS: dict[tuple[Any, ...], Any] = {}
_SOLVERS_LOCK = threading.Lock()


@contextlib.contextmanager
def _native_stdout_dropped() -> Iterator[None]:
    """Context: what native code writes to file descriptor 1 is dropped (Python's is flushed
    first and restored after)."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 1)
        yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


def tracik_solver(robot: Robot, params: TracIKParams, limit_margin: float) -> Any:
    """The TRAC-IK solver of the robot's chain (URDF root link -> tip frame), SolveType.Speed,
    joint limits shrunk by `limit_margin` [rad]; one per process and setting (building one
    parses the URDF, ~10 ms).

    Raises:
        InputError: the robot's model is not a plain URDF file (e.g. xacro), or TRAC-IK's chain
            does not have the robot's seven joints.
    """
    import pytracik

    urdf = Path(robot.urdf_path)
    if urdf.suffix != ".urdf":
        raise InputError(f"tracik: needs a .urdf file, got {urdf.name}")
    root = str(robot.model.frames[1].name)  # the URDF root link, fixed to the universe
    key = (str(urdf), root, robot.tip_frame, params.timeout, params.eps, float(limit_margin))
    with _SOLVERS_LOCK:
        if key not in _SOLVERS:
            with _native_stdout_dropped():  # KDL: "The root link ... has an inertia ..."
                solver = pytracik.TRAC_IK(
                    root,
                    robot.tip_frame,
                    urdf.read_text(),
                    params.timeout,
                    params.eps,
                    pytracik.SolveType.Speed,
                )
            if pytracik.get_num_joints(solver) != 7:
                raise InputError(f"tracik: the chain {root} -> {robot.tip_frame} is not 7 joints")
            lo = np.asarray(robot.lower, dtype=float) + limit_margin
            hi = np.asarray(robot.upper, dtype=float) - limit_margin
            pytracik.set_joint_limits(solver, lo, hi)
            _SOLVERS[key] = solver
        return _SOLVERS[key]


def _quaternion(R: FloatArray) -> tuple[float, float, float, float]:
    """(x, y, z, w) of the rotation matrix R (3, 3)."""
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(R).as_quat()
    return float(x), float(y), float(z), float(w)


def tracik_cartesian_path(
    robot: Robot,
    checker: JointSpaceChecker,
    path: CartesianPath,
    *,
    rng: np.random.Generator | int,
    params: TracIKParams | None = None,
    limit_margin: float = 0.01,
) -> JointPath:
    """Greedy path following on TRAC-IK (module docstring): seeded IK per step, jump threshold.

    Args:
        robot: the arm.
        checker: validity of configurations (its collision model a
            `bench.counting.CountingCollision`, which counts the collision checks).
        path: the tool path (world frame).
        rng: random generator (or seed) of the start seeds.
        params: `TracIKParams`.
        limit_margin: TRAC-IK keeps the joints this far inside the URDF limits [rad].

    Returns:
        JointPath (method ``tracik``): s = the steps' path parameters, q (M, 7); on failure the
        longest partial path found, `fraction` its share of the path, and the reason of that
        try. ``stats``: tries.
    """
    import pytracik

    t0 = time.perf_counter()
    p = params or TracIKParams()
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    solver = tracik_solver(robot, p, limit_margin)
    s = waypoint_grid(path, p.step_m, p.step_rad, p.n_min, p.n_max)
    root_from_world = np.linalg.inv(np.asarray(robot.base, dtype=float))
    targets = []
    for T in root_from_world @ path.pose(s):  # TRAC-IK solves in the URDF root frame
        targets.append((float(T[0, 3]), float(T[1, 3]), float(T[2, 3]), *_quaternion(T[:3, :3])))
    lo = np.asarray(robot.lower, dtype=float) + limit_margin
    hi = np.asarray(robot.upper, dtype=float) - limit_margin
    n0 = configs_checked(checker)
    solves = 0

    def solve(seed: FloatArray, k: int) -> FloatArray | None:
        nonlocal solves
        solves += 1
        out = pytracik.ik(solver, seed, *targets[k])
        return np.array(out[1:], dtype=float) if out[0] >= 0 else None

    best: tuple[int, list[FloatArray], str] = (-1, [], "")
    tries = 0
    for _ in range(p.start_attempts):
        tries += 1
        q0 = None
        for _ in range(p.start_max_attempts):
            q = solve(gen.uniform(lo, hi), 0)
            if q is not None and checker.valid(q):
                q0 = q
                break
        if q0 is None:
            if best[0] < 0:
                best = (0, [], f"no valid TRAC-IK solution at s = 0 in {p.start_max_attempts}")
            break
        qs = [q0]
        reason = ""
        for k in range(1, len(s)):
            q = solve(qs[-1], k)
            if q is None:
                reason = f"TRAC-IK from the previous step failed at s = {s[k]:.3f}"
                break
            jump = float(np.max(np.abs(q - qs[-1])))
            if jump > p.jump_threshold:
                reason = f"joint jump of {jump:.3f} rad at s = {s[k]:.3f}"
                break
            if not checker.valid(q):
                reason = f"collision at s = {s[k]:.3f}"
                break
            qs.append(q)
        if len(qs) > best[0]:
            best = (len(qs), qs, reason)
        if len(qs) == len(s):
            break
    n_ok, qs, reason = best
    done = n_ok == len(s)
    return JointPath(
        success=done,
        s=s[:n_ok] if n_ok > 0 else np.zeros(0),
        q=np.array(qs, dtype=float).reshape(-1, 7),
        method="tracik",
        time_s=time.perf_counter() - t0,
        ik_solves=solves,
        collision_checks=configs_checked(checker) - n0,
        reason="" if done else reason,
        fraction=max(0, n_ok - 1) / (len(s) - 1),
        stats={"tries": float(tries)},
    )
