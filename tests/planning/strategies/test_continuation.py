"""The feasible objective's continuation: plans checked against dense coal distances, Pinocchio
FK and the dΨ/ds bound; the fallback to the maps; the start arcs on the circle."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from planner.app.pipeline import robot_for_scene
from planner.app.scene import load_scene, packaged_scene_path
from planner.errors import InputError
from planner.planning.maps.blocking import BlockedPathError
from planner.planning.objectives.objective import Objective
from planner.planning.search.types import SearchSettings
from planner.planning.strategies.feasible import continuation
from planner.planning.strategies.feasible.continuation import _start_cells, continue_path
from planner.planning.strategies.follow import follow_path
from planner.robot.ik import GC
from planner.sets.collision import CollisionModel

FEASIBLE = Objective(type="feasible")
SETTINGS = SearchSettings(s_resolution=0.01)  # the scenes' resolution


def _setup(name: str):  # type: ignore[no-untyped-def]
    scene = load_scene(packaged_scene_path(name))
    robot = robot_for_scene(scene)
    return scene, robot, CollisionModel.from_scene(scene, robot), scene.task.path.build()


def _check_plan(robot, col, path, gc, psi_path, n=2001):  # type: ignore[no-untyped-def]
    """Independent checks of a Ψ(s): dense exact IK, coal distances pair by pair, FK."""
    s = np.linspace(0.0, 1.0, n)
    q = robot.ik_batch(path.pose(s), psi_path.psi_at(s), gc)
    assert np.all(q >= robot.lower - 1e-12) and np.all(q <= robot.upper + 1e-12)
    cl = col.clearance_q(q)  # coal distances (Python, per pair), not the C++ yes/no check
    assert cl.obstacle_distance.min() >= col.margin - 1e-6, cl.obstacle_distance.min()
    assert cl.self_distance.min() >= col.self_margin - 1e-6
    T = robot.fk_batch(q)  # Pinocchio
    assert np.abs(T - path.pose(s)).max() < 1e-9
    ds, dpsi = np.diff(psi_path.s), np.diff(psi_path.psi)
    assert np.all(ds > 0.0)
    assert np.all(np.abs(dpsi) <= SETTINGS.max_dpsi_ds * ds * (1 + 1e-9) + 1e-12)


@pytest.mark.parametrize("name", ["default", "tabletop", "shelf", "paper_fig27", "mesh_bin"])
def test_feasible_objective_plans_every_shipped_path_by_continuation(name: str) -> None:
    _, robot, col, path = _setup(name)
    fol = follow_path(robot, col, path, SETTINGS, objective=FEASIBLE)
    assert fol.psi_path.planner_name == "continuation"
    assert fol.maps == {}  # no feasibility map with collisions was needed
    assert math.isnan(fol.objective_value)  # no distance query spent on a margin value
    _check_plan(robot, col, path, fol.gc, fol.psi_path)
    # the joint path handed to timing is the exact IK along Ψ(s)
    q = robot.ik_batch(path.pose(fol.s), fol.psi_path.psi_at(fol.s), fol.gc)
    assert np.abs(q - fol.q).max() < 1e-12


def test_continuation_keeps_the_start_and_its_buffer() -> None:
    _, robot, col, path = _setup("default")
    gc = GC(1, 1, 1)
    free = continue_path(robot, col, path, gc, SETTINGS, FEASIBLE)
    assert free.psi_path is not None
    start = float(free.psi_path.psi[0]) + 0.05
    got = continue_path(robot, col, path, gc, SETTINGS, FEASIBLE, start_psi=start)
    assert got.psi_path is not None and got.psi_path.psi[0] == start
    _check_plan(robot, col, path, gc, got.psi_path)
    # every state the stepping took keeps the buffer beyond the margin (coal distances)
    p = got.psi_path
    q = robot.ik_batch(path.pose(p.s), p.psi, gc)
    cl = col.clearance_q(q)
    assert cl.obstacle_distance.min() >= col.margin + continuation.BUFFER - 1e-5


def test_a_dead_end_falls_back_to_the_maps(monkeypatch: pytest.MonkeyPatch) -> None:
    # the fig. 27 line ends in a passage of 0.6 mm clearance: with a 1 mm buffer in both
    # passes the stepping stops there and the maps plan it (the length objective's search)
    _, robot, col, path = _setup("paper_fig27")
    gc = GC(1, 1, -1)
    wide = 1e-3
    with_buffer = continue_path(robot, col, path, gc, SETTINGS, FEASIBLE, buffer=wide)
    assert with_buffer.psi_path is None and with_buffer.furthest_s > 0.9
    assert with_buffer.reason is continuation.Stop.COLLISION and with_buffer.reason.collision_bound
    assert continue_path(robot, col, path, gc, SETTINGS, FEASIBLE).psi_path is not None
    orig = continuation.continue_path

    def buffered_only(*a, **k):  # type: ignore[no-untyped-def]
        k["buffer"] = wide
        return orig(*a, **k)

    monkeypatch.setattr(continuation, "continue_path", buffered_only)
    fol = follow_path(robot, col, path, SETTINGS, gcs=(gc,), objective=FEASIBLE)
    assert fol.psi_path.planner_name != "continuation" and fol.maps  # the maps planned
    assert fol.tried[gc].startswith("continuation stopped at s = ")
    _check_plan(robot, col, path, gc, fol.psi_path)


def test_a_blocked_path_is_refused_as_by_the_other_objectives(tmp_path: Path) -> None:
    scene_text = {
        "robot": {"urdf": "iiwa14", "tip": "iiwa_link_ee", "margin": 0.01},
        "obstacles": [{"name": "ball", "type": "sphere", "radius": 0.06,
                       "pose": {"xyz": [0.5, 0.0, 0.4]}}],
        "task": {"path": {"type": "line",
                          "from": {"xyz": [0.5, -0.25, 0.4], "rpy": [math.pi, 0, 0]},
                          "to": {"xyz": [0.5, 0.25, 0.4], "rpy": [math.pi, 0, 0]}},
                 "gc": [1, 1, 1]},
    }  # fmt: skip
    f = tmp_path / "ball.yaml"
    f.write_text(yaml.safe_dump(scene_text))
    scene = load_scene(f)
    robot = robot_for_scene(scene)
    col = CollisionModel.from_scene(scene, robot)
    path = scene.task.path.build()
    with pytest.raises(BlockedPathError, match="no plan") as exc:
        follow_path(robot, col, path, SETTINGS, gcs=(GC(1, 1, 1),), objective=FEASIBLE)
    with pytest.raises(BlockedPathError) as ref:
        follow_path(robot, col, path, SETTINGS, gcs=(GC(1, 1, 1),),
                    objective=Objective(type="length"))  # fmt: skip
    assert str(exc.value) == str(ref.value)


def test_start_cells_are_the_middles_of_the_longest_best_runs_on_the_circle() -> None:
    score = np.ones(12)
    free = np.zeros(12, dtype=bool)
    free[[10, 11, 0, 1, 2]] = True  # a run of 5 across the seam
    free[[5, 6]] = True  # a run of 2
    assert _start_cells(score, free, 3) == [0, 5]
    score[0] = 0.5  # a worse score splits the long run: [10, 11] and [1, 2] remain best
    assert _start_cells(score, free, 1) in ([10], [1], [5])
    assert len(_start_cells(score, free, 3)) == 3
    assert _start_cells(score, np.zeros(12, dtype=bool), 3) == []
    assert _start_cells(np.arange(12.0), np.ones(12, dtype=bool), 3) == [11]  # all free


def test_objective_types_and_scene_field() -> None:
    from planner.app.pipeline import with_objective_type

    assert Objective(type="feasible").type == "feasible"
    with pytest.raises(InputError, match="margin, length, feasible"):
        Objective(type="fast")
    scene = load_scene(packaged_scene_path("tabletop"))
    got = with_objective_type(scene, "feasible")
    assert got.planner.objective == ("feasible", *scene.planner.objective[1:])
    assert with_objective_type(scene, None) is scene
    with pytest.raises(InputError, match="margin, length, feasible"):
        with_objective_type(scene, "fast")


def test_scene_with_the_feasible_objective_plans_from_the_command_line(tmp_path: Path) -> None:
    import io
    import json

    from planner.app.cli import main

    text = packaged_scene_path("tabletop").read_text()
    assert "planner:\n" in text
    f = tmp_path / "feasible.yaml"
    f.write_text(text.replace("planner:\n", "planner:\n  objective: {type: feasible}\n", 1))
    out, err = io.StringIO(), io.StringIO()
    code = main(["plan", str(f), "--out", str(tmp_path / "o"), "--json"], out=out, err=err)
    assert code == 0, err.getvalue()
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["planner"] == "continuation"
    assert summary["objective"] == {"type": "feasible", "value": None, "optimum": None}
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("planner:\n", "planner:\n  objective: {type: fast}\n", 1))
    err = io.StringIO()
    assert main(["plan", str(bad)], out=io.StringIO(), err=err) == 2
    line = err.getvalue().strip()
    assert "planner.objective.type" in line and "margin, length, feasible" in line
    assert len(line.splitlines()) == 1


def test_step_score_is_the_objective_joint_term_capped_and_thresholded(iiwa) -> None:  # type: ignore[no-untyped-def]
    from planner.planning.objectives.objective import joint_margins, with_joint_margin

    _, urdf_robot, col, path = _setup("default")
    robot = with_joint_margin(urdf_robot, 0.03)
    obj = Objective(type="feasible", joint_scale=0.2)
    f = continuation._Follower(robot, col, path, GC(1, 1, 1), SETTINGS, obj)
    rng = np.random.default_rng(7)
    q = rng.uniform(robot.lower - 0.1, robot.upper + 0.1, size=(500, 7))
    q[::50] = np.nan  # unreachable rows
    ref = joint_margins(robot, q, obj)
    want = np.where(ref >= f.threshold, np.minimum(ref, 1.0), -np.inf)
    got = f._score(q)
    assert np.array_equal(np.isneginf(got), np.isneginf(want))
    fin = np.isfinite(want)
    assert fin.sum() > 50 and np.allclose(got[fin], want[fin], rtol=0, atol=1e-15)


@pytest.mark.parametrize("name", ["default", "shelf"])
def test_the_stepped_polyline_passes_the_motion_check_it_was_built_under(name: str) -> None:
    # finish() returns the stepped polyline unchecked when its smoothing fails: every motion
    # of it must pass the search's motion check (same resolution, margin >= the buffer's)
    from dataclasses import replace

    from planner.planning.search.motion_check import MotionChecker
    from planner.planning.strategies.margin.candidate import MarginOracle

    _, robot, col, path = _setup(name)
    raw = replace(SETTINGS, simplify=False)
    for gc in GC.all():
        c = continue_path(robot, col, path, gc, raw, FEASIBLE)
        if c.psi_path is None:
            continue
        thr = continuation.BUFFER / FEASIBLE.clearance_scale
        checker = MotionChecker(MarginOracle(robot, col, path, gc, FEASIBLE, thr), raw)
        assert checker.path_ok(c.psi_path.s, c.psi_path.psi), gc
        _check_plan(robot, col, path, gc, c.psi_path)


def test_timing_knots_are_the_steps_only_when_their_spline_stays_on_the_path() -> None:
    from types import SimpleNamespace

    from planner.core.poses import pose_error
    from planner.planning.search.types import PsiPath
    from planner.planning.strategies.feasible.plan import KNOT_TOL_M, timing_knots
    from planner.planning.timing.joint_path import joint_path
    from planner.planning.timing.parameterize import joint_spline

    _, robot, col, path = _setup("default")
    gc = GC(1, 1, 1)
    c = continue_path(robot, col, path, gc, SETTINGS, FEASIBLE)
    s_d, q_d = joint_path(robot, path, gc, c.psi_path)
    s_k, q_k = timing_knots(robot, col, path, gc, c.psi_path, s_d, q_d)
    assert np.array_equal(s_k, c.psi_path.s) and s_k.size < s_d.size  # the steps
    fine = np.linspace(0.0, 1.0, 4001)  # what the timing will follow, checked independently
    q_f = joint_spline(s_k, q_k)(fine)
    pe, _ = pose_error(robot.fk_batch(q_f), path.pose(fine))
    assert pe.max() <= 1.5 * KNOT_TOL_M
    assert col.clearance_q(q_f).obstacle_distance.min() >= col.margin - 1e-6
    # five vertices: the spline through them leaves the path, the dense samples are timed
    # (no obstacles: Ψ straight between them crosses the post)
    s5 = np.linspace(0.0, 1.0, 5)
    sparse = PsiPath(s5, c.psi_path.psi_at(s5), "test")
    s_d5, q_d5 = joint_path(robot, path, gc, sparse)
    q5 = robot.ik_batch(path.pose(s5), sparse.psi, gc)
    assert pose_error(robot.fk_batch(joint_spline(s5, q5)(s_d5)), path.pose(s_d5))[0].max() > 1e-3
    got = timing_knots(robot, None, path, gc, sparse, s_d5, q_d5)
    assert got is not None and got[0] is s_d5
    # dense samples that collide: no knots
    hit = SimpleNamespace(first_collision_q=lambda q: 0)
    assert timing_knots(robot, hit, path, gc, c.psi_path, s_d, q_d) is None
    assert timing_knots(robot, col, path, gc, c.psi_path, s_d, q_d, rows=False)[0] is s_d


class _Tighter:
    """The robot with one joint's upper limit lowered (a stand-in for `timing_knots`)."""

    def __init__(self, robot, joint: int, upper: float) -> None:  # type: ignore[no-untyped-def]
        self.robot, self.joint, self.upper = robot, joint, upper

    def __getattr__(self, name: str):  # type: ignore[no-untyped-def]
        return getattr(self.robot, name)

    def within_limits(self, q):  # type: ignore[no-untyped-def]
        q = np.asarray(q, dtype=float)
        return self.robot.within_limits(q) & (q[..., self.joint] <= self.upper)


def test_timing_knots_whose_spline_leaves_a_joint_limit_are_not_used() -> None:
    """Test gap: the spline through the steps overshoots the knots between them; with a limit
    between the knots' largest value and the spline's, the knots (inside the limit, on the path,
    collision-free) must give way to the dense samples."""
    from planner.planning.strategies.feasible.plan import timing_knots
    from planner.planning.timing.joint_path import joint_path
    from planner.planning.timing.parameterize import joint_spline

    _, robot, col, path = _setup("default")
    gc = GC(1, 1, 1)
    c = continue_path(robot, col, path, gc, SETTINGS, FEASIBLE)
    s_d, q_d = joint_path(robot, path, gc, c.psi_path)
    s_k, q_k = timing_knots(robot, col, path, gc, c.psi_path, s_d, q_d)
    assert np.array_equal(s_k, c.psi_path.s)  # the knots, with the real limits
    q_sp = joint_spline(s_k, q_k)(s_d)
    over = q_sp.max(axis=0) - q_k.max(axis=0)
    j = int(np.argmax(over))
    assert over[j] > 1e-9  # the premise: the spline peaks above every knot of joint j
    tight = _Tighter(robot, j, float(q_k[:, j].max() + 0.5 * over[j]))
    assert bool(np.all(tight.within_limits(q_k)))
    got = timing_knots(tight, col, path, gc, c.psi_path, s_d, q_d)
    assert got is not None and got[0] is s_d and got[1] is q_d


class _BandWall:
    """A collision stand-in: configurations whose arm angle lies in (lo, hi) collide."""

    margin = 0.0
    self_margin = 0.0

    def __init__(self, robot, lo: float, hi: float) -> None:  # type: ignore[no-untyped-def]
        self.robot, self.lo, self.hi = robot, lo, hi

    def free_q(self, q, margin=None):  # type: ignore[no-untyped-def]
        psi, _ = self.robot.arm_angle(np.atleast_2d(q))
        return ~((psi > self.lo) & (psi < self.hi))


def test_a_long_move_is_refused_when_a_state_inside_it_collides() -> None:
    # a move of 3 psi_resolution whose two ends are free but whose inner states lie in a wall
    _, robot, col, path = _setup("default")
    gc = GC(1, 1, 1)
    c = continue_path(robot, col, path, gc, SETTINGS, FEASIBLE)
    k = 20
    p0 = float(c.psi_path.psi[k - 1])
    step = 3 * continuation.SUB  # candidates are psi_resolution / SUB apart
    wall = _BandWall(robot, p0 + 0.005, p0 + 0.025)  # holds the states 0.01 and 0.02 in
    f = continuation._Follower(robot, wall, path, gc, SETTINGS, FEASIBLE, buffer=0.0)
    cand = p0 + f.h * f.offs
    q = f._joints(k, cand)
    across = int(np.flatnonzero(f.offs == step)[0])
    back = int(np.flatnonzero(f.offs == -step)[0])
    assert np.isfinite(f._score(q[[across, back]])).all()  # within the limits
    assert wall.free_q(q[[across]])[0] and wall.free_q(q[[back]])[0]  # both ends free
    assert f._first_free(k, p0, cand, q, np.array([across]), f.offs) is None
    assert f._first_free(k, p0, cand, q, np.array([across, back]), f.offs) == back


def test_smoothing_keeps_a_given_start_and_the_bound() -> None:
    _, robot, _, path = _setup("default")
    gc = GC(1, 1, 1)
    f = continuation._Follower(robot, None, path, gc, SETTINGS, FEASIBLE)
    c = continue_path(robot, None, path, gc, SETTINGS, FEASIBLE)
    assert c.psi_path is not None
    k = np.arange(f.s.size)
    psi = np.array(c.psi_path.psi) + 0.04 * np.clip(1.0 - k / 12.0, 0.0, None)  # moves at once
    assert f.checker.path_ok(f.s, psi)
    fixed = f.finish(psi, True, True)
    assert fixed.psi[0] == psi[0] and not np.array_equal(fixed.psi, psi)  # smoothed, start kept
    free = f.finish(psi, False, True)
    assert free.psi[0] != psi[0]  # without a given start the average moves it
    raw = f.finish(psi, True, False)
    assert np.array_equal(raw.psi, psi)


def test_only_stops_a_buffer_can_cause_are_tried_again_without_it(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from planner.planning.strategies.feasible import plan as follow_continuation
    from planner.planning.strategies.feasible.continuation import Continuation, Stop
    from planner.planning.strategies.problem import PathProblem

    assert not Stop.LIMITS.collision_bound and not Stop.UNREACHABLE.collision_bound
    assert Stop.COLLISION.collision_bound and Stop.START.collision_bound
    _, robot, col, path = _setup("default")
    a, b = GC(1, 1, 1), GC(-1, -1, -1)
    stops = {a: Stop.LIMITS, b: Stop.COLLISION}
    calls: list[tuple[GC, float]] = []

    def fake(robot, collision, path, gc, settings, objective, **kw):  # type: ignore[no-untyped-def]
        calls.append((gc, kw["buffer"]))
        return Continuation(gc, None, 0.5, stops[gc], 0)

    monkeypatch.setattr(continuation, "continue_path", fake)
    problem = PathProblem(robot, col, path, SETTINGS, gcs=(a, b), objective=FEASIBLE)
    got, tried = follow_continuation.by_continuation(problem)
    assert got is None
    assert calls == [(a, continuation.BUFFER), (b, continuation.BUFFER), (b, 0.0)]
    assert tried[a].endswith(Stop.LIMITS.value) and "without the clearance buffer" in tried[b]
