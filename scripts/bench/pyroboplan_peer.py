"""The pyroboplan peer: its venv, its worker process, and its two benchmark methods.

pyroboplan 1.3.1 pins Pinocchio 4.0.0, toppra 0.6.3, matplotlib 3.10.9 and Drake, so it gets a
venv of its own (``$PLANNER_BENCH_PYROBOPLAN_VENV``, else
``~/.cache/planner-bench/pyroboplan-venv``; ``pip install pyroboplan==1.3.1``, about 3 minutes
and 1.3 GB once) and a JSON-lines worker (``bench/pyroboplan_worker.py``), as mplib has.

Methods:

``pyroboplan-rrtconnect`` (reach tasks)
    the goal configuration by pyroboplan's ``DifferentialIk`` from the start (collision-checked,
    ``IK_RETRIES`` random restarts, to ``GOAL_TOL``: the goal check is 0.1 mm / 1e-3 rad), then
    ``RRTPlanner`` with RRT-Connect (bidirectional, the suite's time limit, pyroboplan's
    defaults otherwise: ``MAX_CONNECTION``, ``MAX_STEP``). Its ``shortcut_path`` is not used:
    it joins waypoints without checking the segment.
``pyroboplan-cartesian`` (path tasks)
    ``CartesianPlanner`` through path poses at most ``STEP_M`` / ``STEP_RAD`` apart (linear in
    position and slerp in rotation between them, so the tool stays within the chord's sagitta
    of the path), sampled every ``DT`` at constant speed: one differential-IK solve per sample
    from the previous one, collision-checked, no restarts. The start configuration is the one
    mplib-screw starts from (`bench.mplib_runners.screw_start`).

Their times are pyroboplan's calls plus the project's toppra timing of the path they return
(pyroboplan's RRT returns an untimed path; its Cartesian timing is not the project's limits), as
the 7-D baselines' times include it. Both plan among the obstacles grown by the margin
(`bench.mplib_shapes.grown_shapes`: like mplib, pyroboplan's checks are binary). Nothing
pyroboplan returns counts until the project has checked it: a reach path is read by
`bench.mplib_runners.reach_outcome` (starts at the start, in the limits, densified, timed), a
Cartesian path keeps the tool within ``tol_m`` / ``tol_rad`` of the path at every sample, in
order; `bench.metrics.measure` then checks every control step (limits, velocity, acceleration,
clearance by coal with the true margin, self-collision, the goal pose) as for every method.
"""

from __future__ import annotations

import atexit
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from bench.context import Outcome, TaskContext
from bench.mplib_peer import MplibPeer, PeerError
from bench.mplib_runners import (
    SCREW,
    common_checks,
    judge_on_path,
    nearest_s,
    reach_outcome,
    screw_start,
)
from bench.mplib_shapes import grown_shapes
from bench.suite import Suite, suite_error

__all__ = [
    "PYROBOPLAN_RUNNERS",
    "PYROBOPLAN_VERSION",
    "cartesian_poses_s",
    "close_peer",
    "ensure_venv",
    "peer",
]

#: The pyroboplan release the benchmark installs.
PYROBOPLAN_VERSION = "1.3.1"

#: Environment variables: the venv directory, and its interpreter handed to job processes.
VENV_ENV = "PLANNER_BENCH_PYROBOPLAN_VENV"
PYTHON_ENV = "PLANNER_BENCH_PYROBOPLAN_PYTHON"
VENV_NAME = "pyroboplan-venv"

#: The worker script (run by the venv's interpreter; it imports no project code).
WORKER = Path(__file__).resolve().with_name("pyroboplan_worker.py")

#: RRT-Connect's collision-check step along its edges [rad] (pyroboplan's default).
MAX_STEP = 0.05
#: RRT-Connect's largest edge [rad]: pyroboplan's default, unbounded (its extension steps are
#: MAX_STEP long; the suite's OMPL range of 0.5 rad made it fail tabletop_reach in 5 s).
MAX_CONNECTION = float("inf")
#: Random restarts of the goal's differential IK (pyroboplan's default).
IK_RETRIES = 10
#: Differential-IK tolerances [m], [rad]: the goal's (pyroboplan's default 1e-3 m misses the
#: reach check's 0.1 mm) and the Cartesian samples' (the path check allows 1 mm / 0.01 rad).
GOAL_TOL, PATH_TOL = (1e-5, 1e-4), (1e-4, 1e-3)
#: Largest tool travel / rotation between two Cartesian poses [m] / [rad].
STEP_M, STEP_RAD = 0.01, 0.05
#: Cartesian sampling: time step [s] at a constant tool speed [m/s] and turn rate [rad/s].
DT, LINEAR_VELOCITY, ANGULAR_VELOCITY = 0.01, 0.5, 2.5


def ensure_venv(venv: Path | None = None, notice: Callable[[str], None] | None = None) -> Path:
    """Return the pyroboplan venv's interpreter, creating the venv first if it is not ready."""
    from bench.mplib_venv import default_venv, ensure_peer_venv

    venv = Path(venv) if venv is not None else default_venv(VENV_ENV, VENV_NAME)
    return ensure_peer_venv(venv, f"pyroboplan=={PYROBOPLAN_VERSION}", "~3 min and 1.3 GB", notice)


_PEER: list[MplibPeer] = []


def peer() -> MplibPeer:
    """This process's pyroboplan worker, started on first use."""
    if _PEER and _PEER[0].proc.poll() is None:
        return _PEER[0]
    python = os.environ.get(PYTHON_ENV)
    if not python:
        raise PeerError(f"pyroboplan worker: ${PYTHON_ENV} is not set (the venv was not prepared)")
    _PEER[:] = [MplibPeer(python, WORKER, "pyroboplan")]
    return _PEER[0]


def close_peer() -> None:
    """Stop this process's worker, if one runs."""
    while _PEER:
        _PEER.pop().close()


atexit.register(close_peer)


def _with_scene(ctx: TaskContext) -> MplibPeer:
    p = peer()
    if ctx.task.name not in p.scenes:
        robot = ctx.robot
        srdf = robot.urdf_path.with_suffix(".srdf")
        p.request(
            "scene",
            key=ctx.task.name,
            urdf=str(robot.urdf_path),
            srdf=str(srdf) if srdf.is_file() else None,
            tip=robot.tip_frame,
            base=np.asarray(robot.base, dtype=float).tolist(),
            shapes=grown_shapes(ctx.scene.obstacles, ctx.collision.margin),
        )
        p.scenes.add(ctx.task.name)
    return p


def run_rrtconnect(ctx: TaskContext, suite: Suite, seed: int) -> Outcome:
    """pyroboplan's differential IK + RRT-Connect from the task's start to its goal pose."""
    if ctx.q_start is None or ctx.goal is None:
        raise suite_error(f"task {ctx.task.name}", "pyroboplan needs a reach task")
    p = _with_scene(ctx)
    answer = p.request(
        "plan_reach",
        key=ctx.task.name,
        q_start=np.asarray(ctx.q_start, dtype=float).tolist(),
        goal=np.asarray(ctx.goal, dtype=float).tolist(),
        seed=int(seed),
        time_limit=float(suite.time_limit),
        max_step=MAX_STEP,
        max_connection=MAX_CONNECTION,
        ik_retries=IK_RETRIES,
        ik_tol=list(GOAL_TOL),
    )
    t0 = time.perf_counter()
    out = reach_outcome(ctx, answer)
    out.time_s += time.perf_counter() - t0  # pyroboplan does not time its paths: toppra's time
    out.reason = out.reason.replace("mplib", "pyroboplan")
    return out


def cartesian_poses_s(path: Any) -> Any:
    """Path parameters of the Cartesian poses: the fewest equal steps within STEP_M / STEP_RAD."""
    from dataclasses import replace

    from bench.mplib_runners import screw_goals

    return screw_goals(path, replace(SCREW, step_m=STEP_M, step_rad=STEP_RAD))


def run_cartesian(ctx: TaskContext, suite: Suite, seed: int) -> Outcome:
    """pyroboplan's CartesianPlanner along the task's path (see the module docstring)."""

    if ctx.path is None:
        raise suite_error(f"task {ctx.task.name}", "pyroboplan-cartesian needs a path task")
    q_start, why = screw_start(ctx)
    if q_start is None:
        return Outcome(False, reason=why)
    goals_s = cartesian_poses_s(ctx.path)
    p = _with_scene(ctx)
    answer = p.request(
        "plan_cartesian",
        key=ctx.task.name,
        q_start=q_start.tolist(),
        poses=[T.tolist() for T in ctx.path.pose(goals_s)],
        seed=int(seed),
        dt=DT,
        max_linear_velocity=LINEAR_VELOCITY,
        max_angular_velocity=ANGULAR_VELOCITY,
        ik_tol=list(PATH_TOL),
    )
    out = Outcome(False, time_s=float(answer.get("time_s", 0.0)))
    if not answer.get("success"):
        out.reason = f"pyroboplan: {answer.get('status', 'no status')}"
        return out
    try:
        q = np.asarray(answer["path"], dtype=float)
        segment = np.asarray(answer["segment"], dtype=int)
    except (KeyError, TypeError, ValueError):
        q, segment = np.zeros((0, 7)), np.zeros(0, dtype=int)
    ok = q.ndim == 2 and q.shape[1:] == (7,) and segment.shape == (q.shape[0],)
    out.reason = common_checks(ctx, q if ok else None, q_start).replace("mplib", "pyroboplan")
    if out.reason:
        return out
    out.waypoints = int(q.shape[0])
    fk = ctx.robot.fk_batch(q)
    s = np.zeros(q.shape[0])
    for i in range(1, q.shape[0]):
        k = int(np.clip(segment[i], 0, len(goals_s) - 2))
        s[i] = nearest_s(ctx.path, fk[i], float(goals_s[k]), float(goals_s[k + 1]), SCREW)
    t0 = time.perf_counter()  # pyroboplan's own timing is not used: the project's counts
    judged = judge_on_path(ctx, out, q, s, "pyroboplan")
    judged.time_s += time.perf_counter() - t0
    return judged


PYROBOPLAN_RUNNERS = {
    "pyroboplan-cartesian": run_cartesian,
    "pyroboplan-rrtconnect": run_rrtconnect,
}
