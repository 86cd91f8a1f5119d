"""Tasks planned by `planner.planning.task.plan.plan_task`, each checked independently.

Scenes are small (a table and one obstacle, short lines) so that each plan takes a second or
two; the checks are those of `task_checks.check_plan` (Pinocchio FK, coal brute force, finite
differences).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import planner
from planner.app.pipeline import PlanResult, plan_scene
from planner.app.scene import Scene, parse_scene
from planner.errors import InputError, NoPlanError, SceneError
from planner.planning.task.spec import GoalSegment, JointsSegment, PathSegment, TaskSpec
from planner.planning.timing.trajectory import Trajectory, concatenate
from tests.planning.task.task_checks import check_plan

PI = 3.141592653589793
START = [0.0, 0.5, 0.0, -1.2, 0.0, 0.9, 0.0]
DOWN = [PI, 0.0, 0.0]
TABLE = {"name": "table", "type": "box", "size": [0.8, 1.2, 0.04], "pose": {"xyz": [0.7, 0, -0.02]}}
POST = {"name": "post", "type": "cylinder", "radius": 0.05, "length": 0.6,
        "pose": {"xyz": [0.35, 0.35, 0.3]}}  # fmt: skip
LINE = {
    "type": "line",
    "from": {"xyz": [0.5, -0.25, 0.35], "rpy": DOWN},
    "to": {"xyz": [0.5, 0.25, 0.35], "rpy": DOWN},
}


def scene(task: dict, obstacles: list | None = None) -> Scene:
    data = {
        "robot": {"margin": 0.02},
        "obstacles": [TABLE, POST] if obstacles is None else obstacles,
        "task": task,
        "planner": {"seed": 0},
    }
    return parse_scene(data, ".")


def above_line_start(psi: float) -> list[float]:
    """A start in GC (1, 1, 1) at arm angle psi, the tool 0.1 m above the line's first pose."""
    from planner.core.poses import pose_from_xyz_rpy
    from planner.robot.model import load_robot

    T = pose_from_xyz_rpy([0.5, -0.25, 0.45], DOWN)
    return [float(v) for v in load_robot().ik(T, psi, (1, 1, 1))]


@pytest.fixture(scope="module")
def start_path() -> tuple[Scene, PlanResult]:
    sc = scene({"start": {"q": above_line_start(1.2)}, "path": LINE})
    return sc, plan_scene(sc, plots=False)


@pytest.fixture(scope="module")
def reach() -> tuple[Scene, PlanResult]:
    sc = scene({"start": {"q": START}, "goal": {"xyz": [0.55, 0.45, 0.25], "rpy": DOWN}})
    return sc, plan_scene(sc, plots=False)


@pytest.fixture(scope="module")
def sequence() -> tuple[Scene, PlanResult]:
    back = {"type": "line", "from": {"xyz": [0.55, 0.2, 0.45], "rpy": DOWN},
            "to": {"xyz": [0.55, -0.2, 0.45], "rpy": DOWN}}  # fmt: skip
    sc = scene(
        {
            "start": {"q": START},
            "segments": [
                {"name": "approach", "goal": LINE["from"]},
                {"path": LINE},
                {"path": back},
                {"name": "home", "joints": START},
            ],
        }
    )
    return sc, plan_scene(sc, plots=False)


def test_start_then_path(start_path: tuple[Scene, PlanResult]) -> None:
    sc, res = start_path
    check_plan(sc, res)
    parts = [p.kind for p in res.task.pieces]
    assert parts == ["free", "path"]  # the start is not on the path: a free motion first
    assert res.segment_names == ("path",)
    # the free motion's s is its progress 0 -> 1, then the path's s 0 -> 1
    free = res.task.pieces[0].trajectory
    assert free.s[0] == 0.0 and free.s[-1] == 1.0 and np.all(np.diff(free.s) >= 0)


def test_start_prefers_its_configuration(start_path: tuple[Scene, PlanResult]) -> None:
    """The path is followed in the start's GC, from the start's arm angle, when it can be."""
    sc, res = start_path
    assert sc.task is not None and sc.task.start is not None
    psi_start, g_start = res.robot.arm_angle(sc.task.start)
    fol = res.task.pieces[1].follow
    assert g_start == (1, 1, 1) and psi_start == pytest.approx(1.2, abs=1e-12)
    assert fol.gc == g_start and list(fol.tried) == [g_start]
    assert float(fol.psi_path.psi_at(0.0)) == pytest.approx(psi_start, abs=1e-9)


def test_start_on_the_path_follows_it_directly() -> None:
    """A start at the path's first pose, at a feasible arm angle: no free motion, exact join."""
    from planner.core.poses import pose_from_xyz_rpy
    from planner.robot.model import load_robot

    q0 = load_robot().ik(pose_from_xyz_rpy([0.5, -0.25, 0.35], DOWN), 1.2, (1, 1, 1))
    sc = scene({"start": {"q": q0.tolist()}, "gc": [1, 1, 1], "path": LINE})
    res = plan_scene(sc, plots=False)
    assert [p.kind for p in res.task.pieces] == ["path"]
    check_plan(sc, res)
    assert float(res.psi_path.psi_at(0.0)) == pytest.approx(1.2, abs=1e-9)


def test_reach(reach: tuple[Scene, PlanResult]) -> None:
    sc, res = reach
    check_plan(sc, res)
    assert [p.kind for p in res.task.pieces] == ["free"]
    assert res.psi_path is None and res.fmap is None
    assert res.planner_name == "RRTConnect" and res.summary()["planner"] == "RRTConnect"
    summary = res.summary()
    assert (
        summary["segments"][0]["kind"] == "goal" and summary["segments"][0]["goal_error_m"] < 1e-9
    )
    # the goal configuration is in the start's GC (feasible there)
    g_start = res.robot.arm_angle(np.asarray(START))[1]
    assert res.task.segments[0].gc == g_start
    # the psi column is the arm angle of q
    psi = res.robot.arm_angle(res.trajectory.q)[0]
    np.testing.assert_allclose(res.psi_wrapped(), (psi + PI) % (2 * PI) - PI, atol=1e-12)


def test_segments(sequence: tuple[Scene, PlanResult]) -> None:
    sc, res = sequence
    check_plan(sc, res)
    names = res.segment_names
    assert names == ("approach", "path 1", "path 2", "home")
    kinds = [(p.segment, p.kind) for p in res.task.pieces]
    # the approach ends where path 1 starts (planned first): no free motion inside path 1;
    # path 2 starts elsewhere: a free motion to it first
    assert kinds == [(0, "free"), (1, "path"), (2, "free"), (2, "path"), (3, "free")]
    seg = res.segment
    assert sorted(set(seg.tolist())) == [0, 1, 2, 3]
    np.testing.assert_array_equal(res.segment_index, seg)  # the name the 3-D view reads
    bounds = res.segment_bounds()
    assert bounds[0][0] == 0.0 and bounds[-1][1] == res.trajectory.duration
    for (_, a), (b, _) in itertools.pairwise(bounds):
        assert a == b


def test_path_without_start_is_unchanged() -> None:
    """Without a start the plan is today's: one path piece, trajectory with its spline."""
    sc = scene({"path": LINE})
    res = plan_scene(sc, plots=False)
    assert [p.kind for p in res.task.pieces] == ["path"]
    assert res.trajectory is res.task.pieces[0].trajectory and res.trajectory.path is not None
    assert np.all(res.segment == 0)
    check_plan(sc, res)


@pytest.mark.parametrize(
    ("task", "field", "words"),
    [
        ({"start": {"q": [0, 0.5, 0, -2.2, 0, 0.9, 0]}, "path": LINE}, "task.start.q[3]",
         "joint 4"),
        ({"goal": LINE["from"]}, "task.start", "required"),
        ({"segments": [{"joints": START}]}, "task.start", "required"),
        ({"start": {"q": START}, "segments": [{"joints": [0, 0, 0, 2.5, 0, 0, 0]}]},
         "task.segments[0].joints[3]", "outside its limits"),
    ],
)  # fmt: skip
def test_bad_tasks_name_the_field(task: dict, field: str, words: str) -> None:
    with pytest.raises(SceneError) as info:
        plan_scene(scene(task), plots=False)
    assert info.value.field == field and words in str(info.value)
    assert info.value.exit_code == 2 and "\n" not in str(info.value)


def test_start_in_collision_names_the_pair() -> None:
    # a sphere around the elbow of the start configuration
    from planner.app.pipeline import robot_for_scene

    sc0 = scene({"start": {"q": START}, "path": LINE})
    robot = robot_for_scene(sc0)
    elbow = robot.link_placements(np.asarray(START))[4][:3, 3]
    ball = {"name": "ball", "type": "sphere", "radius": 0.05, "pose": {"xyz": elbow.tolist()}}
    with pytest.raises(SceneError) as info:
        plan_scene(scene({"start": {"q": START}, "path": LINE}, [TABLE, ball]), plots=False)
    assert info.value.field == "task.start.q" and "ball" in str(info.value)
    assert "in collision" in str(info.value)


def test_failing_segment_is_named_with_s() -> None:
    """A path blocked half-way: exit 3 naming the segment and s."""
    mid = [0.5, 0.0, 0.35]
    block = {"name": "block", "type": "sphere", "radius": 0.04, "pose": {"xyz": mid}}
    sc = scene(
        {
            "start": {"q": START},
            "gc": [1, 1, 1],  # one feasibility map, not eight
            "segments": [{"joints": START}, {"name": "carry", "path": LINE}],
        },
        [TABLE, block],
    )
    with pytest.raises(NoPlanError) as info:
        plan_scene(sc, plots=False)
    msg = str(info.value)
    assert info.value.segment == 1 and msg.startswith("segment 1 (carry) fails at s = ")
    s = float(msg.split("s = ")[1].split(",")[0])
    assert s == pytest.approx(info.value.s, abs=1e-3) and 0.1 < s < 0.5
    assert "block" in msg and "\n" not in msg


def test_goal_out_of_reach_exits_3() -> None:
    sc = scene({"start": {"q": START}, "goal": {"xyz": [1.4, 0.0, 0.4], "rpy": DOWN}})
    with pytest.raises(NoPlanError) as info:
        plan_scene(sc, plots=False)
    assert info.value.exit_code == 3 and info.value.segment == 0
    msg = str(info.value)
    assert msg.startswith("segment 0 (reach) fails in its goal configuration: no reach goal")
    assert "s = " not in msg  # no path parameter on a reach
    np.testing.assert_allclose(info.value.pose[:3, 3], [1.4, 0.0, 0.4])  # the failing pose
    # by how much: the wrist centre, d_wt above the tool pointing down, beyond |SW| <= reach
    robot = planner.load_robot()
    g = robot.geometry
    wrist = np.array([1.4, 0.0, 0.4 + g.d_wt])
    beyond = 1000 * (np.linalg.norm(wrist - [0, 0, g.d_bs]) - (g.d_se + g.d_ew))
    assert f"unreachable (the wrist centre lies {beyond:.1f} mm beyond" in msg, msg


def test_segment_names_default_per_kind() -> None:
    T = np.eye(4)
    spec = TaskSpec(
        segments=(
            GoalSegment(T),
            GoalSegment(T, "grasp"),
            JointsSegment(np.zeros(7)),
            GoalSegment(T),
        )
    )
    assert [s.name for s in spec.segment_list()] == ["reach 1", "grasp", "joints 1", "reach 3"]
    assert spec.kind == "segments" and TaskSpec(goal=T).segment_list()[0].name == "reach"
    assert isinstance(TaskSpec(path=scene({"path": LINE}).task.path).segment_list()[0],
                      PathSegment)  # fmt: skip


def _traj(q0: float, q1: float, n: int, dt: float = 0.01) -> Trajectory:
    t = np.arange(n) * dt
    q = np.linspace(q0, q1, n)[:, None] * np.ones(7)
    dq = np.zeros((n, 7))
    return Trajectory(t, np.linspace(0, 1, n), q, dq, dq.copy(), dt)


def test_concatenate_joins_at_rest() -> None:
    a, b = _traj(0.0, 1.0, 5), _traj(1.0, 0.5, 4)
    joined, part = concatenate([a, b])
    assert joined.t.size == 5 + 4 - 1 and part.tolist() == [0] * 5 + [1] * 3
    np.testing.assert_allclose(joined.t, np.arange(8) * 0.01, atol=1e-15)
    np.testing.assert_array_equal(joined.q[4], a.q[-1])
    np.testing.assert_array_equal(joined.q[-1], b.q[-1])
    assert joined.path is None and joined.duration == pytest.approx(0.07)
    assert concatenate([a])[0] is a
    with pytest.raises(InputError, match="does not start where"):
        concatenate([a, _traj(0.9, 0.5, 4)])
    with pytest.raises(InputError, match="at least one"):
        concatenate([])


class _HalfSpace:
    """A stand-in checker: valid where q1 <= 0.5 rad (resolution 0.02 rad)."""

    resolution = 0.02

    def valid_batch(self, q: np.ndarray) -> np.ndarray:
        return np.asarray(q)[:, 0] <= 0.5

    def why_invalid(self, q: np.ndarray) -> str:
        return "q1 > 0.5"


def test_free_motion_spline_is_checked_between_its_knots() -> None:
    """A polyline with a corner on the boundary is valid; the spline through it overshoots the
    corner, and the check between knots sees it (dense sampling of the spline is the oracle)."""
    from planner.planning.motion.free_motion import _spline_valid
    from planner.planning.motion.joint_motion import densify_joint_path
    from planner.planning.timing.parameterize import joint_spline

    corner = np.zeros((3, 7))
    corner[1:, 0] = 0.5
    corner[2, 1] = 0.5  # along q1 to the boundary, then along q2 on it
    s, q = densify_joint_path(corner, 0.05)
    assert np.all(_HalfSpace().valid_batch(q))
    overshoot = float(np.max(joint_spline(s, q)(np.linspace(0, 1, 20001))[:, 0])) - 0.5
    ok, why = _spline_valid(_HalfSpace(), s, q)
    assert overshoot > 1e-6 and not ok and why == "q1 > 0.5"
    straight = np.zeros((2, 7))
    straight[1, 0] = 0.5
    assert _spline_valid(_HalfSpace(), *densify_joint_path(straight, 0.05)) == (True, "")
