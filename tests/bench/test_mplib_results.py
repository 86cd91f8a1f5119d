"""bench.mplib_runners: the project's checks of mplib's answers (no mplib needed).

The answers are made here: good ones from the project's exact IK, bad ones from them by one
deliberate fault each (through an obstacle, inside the margin, off the goal, off the path,
outside the limits, ...). A good answer must pass the same checks as every other method
(`bench.metrics.measure`: limits, clearance by coal with the true margin, the goal pose), and
each bad one must be rejected with a reason naming its fault.
"""

from __future__ import annotations

import functools
import itertools
from dataclasses import replace
from typing import Any

import numpy as np
import pytest
from bench.counting import CountingCollision
from bench.metrics import measure
from bench.mplib_runners import (
    SCREW,
    reach_outcome,
    scene_request,
    screw_goals,
    screw_outcome,
    screw_start,
)
from bench.runners import Outcome, TaskContext, task_context
from bench.suite import load_suite
from bench_scenes import REPO

from planner.core.poses import pose_error
from planner.planning.motion.reach import reach_goal

SUITE = REPO / "configs" / "benchmarks" / "default.yaml"


@functools.cache
def _ctx(name: str) -> TaskContext:
    suite = load_suite(SUITE)
    ctx = task_context(next(t for t in suite.tasks if t.name == name))
    return replace(ctx, collision=CountingCollision(ctx.collision))


def _judge(ctx: TaskContext, out: Outcome) -> Outcome:
    """What run_job does after a runner: the common trajectory checks."""
    if out.success:
        measure(ctx, out)
    return out


def _reach_answer(path: Any, **kw: Any) -> dict[str, Any]:
    return dict(
        ok=True,
        success=True,
        status="Success",
        time_s=0.01,
        path=np.asarray(path).tolist(),
        ik_solves=20,
        collision_checks=3,
        **kw,
    )


def _reach_path(ctx: TaskContext) -> np.ndarray:
    """Start -> the exact goal in the start's configuration, through 4 interpolated points."""
    g = reach_goal(ctx.robot, ctx.collision, ctx.goal, q_start=ctx.q_start)
    return np.linspace(ctx.q_start, g.q, 6)


def test_good_reach_answer_is_accepted_and_measured() -> None:
    ctx = _ctx("free_reach")
    out = _judge(ctx, reach_outcome(ctx, _reach_answer(_reach_path(ctx))))
    assert out.success, out.reason
    assert out.ik_solves == 20 and out.collision_checks == 3 and out.goal_adjustments == 23
    pe, re = pose_error(ctx.robot.fk(out.traj.q[-1]), ctx.goal)
    assert pe < 1e-4 and re < 1e-3
    assert out.traj.duration > 0


def _colliding(ctx: TaskContext, lo: float, hi: float) -> np.ndarray:
    """A configuration whose obstacle distance (coal) is in [lo, hi) m, by seeded sampling."""
    rng = np.random.default_rng(0)
    robot = ctx.robot
    for _ in range(200):
        q = rng.uniform(robot.lower, robot.upper, size=(64, 7))
        d = ctx.collision.clearance_q(q).obstacle_distance
        hit = np.flatnonzero((d >= lo) & (d < hi))
        if hit.size:
            return q[hit[0]]
    raise AssertionError("no such configuration sampled")


@pytest.mark.parametrize(
    ("fault", "reason"),
    [
        ("status", "mplib: IK Failed"),
        ("shape", "not an (M, 7) array"),
        ("nan", "not an (M, 7) array"),
        ("start", "does not start at the start configuration"),
        ("limits", "outside the joint limits"),
        ("still", "does not move"),
        ("goal", "does not end at the goal pose"),
        ("obstacle", "trajectory check: obstacle clearance"),
        ("margin", "trajectory check: obstacle clearance"),
    ],
)
def test_bad_reach_answers_are_rejected(fault: str, reason: str) -> None:
    ctx = _ctx("free_reach")  # the good answer's path (test above), then one fault
    path = _reach_path(ctx)
    answer = _reach_answer(path)
    if fault == "status":
        answer.update(success=False, status="IK Failed! Cannot find valid solution.", path=[])
    elif fault == "shape":
        answer["path"] = path[:, :6].tolist()
    elif fault == "nan":
        path[2, 3] = np.nan
        answer["path"] = path.tolist()
    elif fault == "start":
        answer["path"] = (path + 0.01).tolist()
    elif fault == "limits":
        path[3, 1] = ctx.robot.upper[1] + 1e-3  # mplib's own limit check allows 1e-3 more
        answer["path"] = path.tolist()
    elif fault == "still":
        answer["path"] = [path[0].tolist()] * 3
    elif fault == "goal":
        path[-1, 6] += 0.01
        answer["path"] = path.tolist()
    elif fault == "obstacle":  # through a configuration inside an obstacle
        answer["path"] = [path[0].tolist(), _colliding(ctx, -1.0, 0.0).tolist(), *path[1:].tolist()]
    elif fault == "margin":  # clear of the obstacles, but closer than the scene's margin
        margin = ctx.collision.margin
        q_near = _colliding(ctx, 0.2 * margin, 0.8 * margin)
        answer["path"] = [path[0].tolist(), q_near.tolist(), *path[1:].tolist()]
    out = _judge(ctx, reach_outcome(ctx, answer))
    assert not out.success
    assert reason in out.reason, out.reason


# ----------------------------------------------------------------------------- screw answers


def _screw_answer(ctx: TaskContext, per_segment: int = 3) -> tuple[dict[str, Any], np.ndarray]:
    """An exact answer on free_line: the start's arm angle and configuration held along s."""
    q0, why = screw_start(ctx)
    assert q0 is not None, why
    T0 = ctx.path.pose(np.array([0.0]))[0]
    g = reach_goal(ctx.robot, ctx.collision, T0)
    assert np.allclose(g.q, q0)
    goals = screw_goals(ctx.path)
    s = [0.0]
    for a, b in itertools.pairwise(goals):
        s += list(np.linspace(a, b, per_segment + 1)[1:])
    s_arr = np.array(s)
    q = np.array([ctx.robot.ik(T, g.psi, g.gc) for T in ctx.path.pose(s_arr)])
    assert np.max(np.abs(np.diff(q, axis=0))) < 0.1  # one continuous IK branch
    answer = dict(
        ok=True,
        success=True,
        status="Success",
        time_s=0.02,
        path=q.tolist(),
        reached=len(goals) - 1,
        segments=[per_segment] * (len(goals) - 1),
        ik_solves=0,
        collision_checks=len(s) - 1,
    )
    return answer, goals


def test_screw_goals_keep_the_steps() -> None:
    ctx = _ctx("free_line")
    goals = screw_goals(ctx.path)
    assert goals[0] == 0.0 and goals[-1] == 1.0 and np.all(np.diff(goals) > 0)
    fine = np.linspace(0, 1, 20001)
    T = ctx.path.pose(fine)
    pe, re = pose_error(T[1:], T[:-1])
    travel, turn = np.concatenate([[0], np.cumsum(pe)]), np.concatenate([[0], np.cumsum(re)])
    at = np.searchsorted(fine, goals)
    assert np.max(np.diff(travel[at])) <= SCREW.step_m * 1.001
    assert np.max(np.diff(turn[at])) <= SCREW.step_rad * 1.001
    fewer = np.linspace(0, 1, len(goals) - 1)  # one goal fewer breaks a limit
    at = np.searchsorted(fine, fewer)
    assert np.max(np.diff(travel[at])) > SCREW.step_m or np.max(np.diff(turn[at])) > SCREW.step_rad


def test_good_screw_answer_is_accepted_and_measured() -> None:
    ctx = _ctx("free_line")
    answer, goals = _screw_answer(ctx)
    q0 = np.asarray(answer["path"][0])
    out = _judge(ctx, screw_outcome(ctx, answer, q0, goals))
    assert out.success, out.reason
    assert out.fraction == 1.0 and out.waypoints == len(answer["path"])
    # timed along the path parameter: the tool is on the path at every control step's s
    pe, _ = pose_error(ctx.robot.fk_batch(out.traj.q), ctx.path.pose(np.clip(out.traj.s, 0, 1)))
    assert np.max(pe) < 2e-3


@pytest.mark.parametrize(
    ("fault", "reason"),
    [
        ("status", "mplib: screw plan failed on the screw toward s = "),
        ("off", "off the path at waypoint 4 "),
        ("short", "(set below)"),
        ("segments", "segments do not match"),
        ("backward", "does not move forward"),
        ("start", "does not start at the start configuration"),
    ],
)
def test_bad_screw_answers_are_rejected(fault: str, reason: str) -> None:
    ctx = _ctx("free_line")
    answer, goals = _screw_answer(ctx)
    q = np.asarray(answer["path"])
    q0 = q[0].copy()
    if fault == "status":
        answer.update(success=False, status="screw plan failed", reached=2)
    elif fault == "off":  # the wrist turns 0.05 rad at one waypoint: the tool leaves the path
        q[4, 6] += 0.05
    elif fault == "short":  # claims success, but the last screw never left its start
        q[-3:] = q[-4]
        reason = f"off the path at waypoint {q.shape[0] - 1} "
    elif fault == "segments":
        answer["segments"] = answer["segments"][:-1]
    elif fault == "backward":  # two waypoints of one segment swapped
        q[[4, 5]] = q[[5, 4]]
    elif fault == "start":
        q0 = q0 + 0.01
    answer["path"] = q.tolist()
    out = _judge(ctx, screw_outcome(ctx, answer, q0, goals))
    assert not out.success
    assert reason in out.reason, out.reason
    if fault == "status":
        assert out.fraction == pytest.approx(goals[2])


def test_scene_request_is_json_and_names_the_robot() -> None:
    import json

    ctx = _ctx("tabletop_reach")
    req = json.loads(json.dumps(scene_request(ctx)))
    assert req["urdf"].endswith("iiwa14.urdf") and req["srdf"].endswith("iiwa14.srdf")
    assert req["move_group"] == "iiwa_link_ee"
    assert {s["name"] for s in req["shapes"]} == {o.name for o in ctx.scene.obstacles}
    table = [s["size"] for s in req["shapes"] if s["name"] == "table" and s["type"] == "box"]
    assert np.allclose(table, [[1.04, 1.4, 0.04], [1.0, 1.44, 0.04], [1.0, 1.4, 0.08]])
