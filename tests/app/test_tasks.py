"""Whole tasks through `planner plan`: the shipped task scene, its outputs, bad tasks."""

from __future__ import annotations

import csv
import io
import itertools
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from planner.app.cli import main
from planner.app.outputs import CSV_HEADER
from planner.app.pipeline import PlanResult, plan_scene, robot_for_scene
from planner.app.scene import (
    Scene,
    load_scene,
    packaged_scene_path,
    packaged_scenes,
    parse_scene,
)
from planner.errors import SceneError
from planner.planning.task.spec import GoalSegment, JointsSegment, PathSegment
from tests.planning.task.task_checks import check_plan

TASK_SCENES = ("pick_place", "tabletop_reach")


@pytest.fixture(scope="module")
def pick_place(tmp_path_factory: pytest.TempPathFactory) -> tuple[Scene, PlanResult, Path]:
    out = tmp_path_factory.mktemp("pick_place")
    scene = load_scene(packaged_scene_path("pick_place"))
    return scene, plan_scene(scene, out_dir=out), out


def test_shipped_task_scene_is_planned_and_checked(
    pick_place: tuple[Scene, PlanResult, Path],
) -> None:
    scene, res, _ = pick_place
    check_plan(scene, res)
    assert res.segment_names == ("approach", "carry", "home")
    # the approach ends where the carry path starts: the path is followed from there directly
    assert [(p.segment, p.kind) for p in res.task.pieces] == [(0, "free"), (1, "path"), (2, "free")]
    assert scene.task is not None and scene.task.start is not None
    np.testing.assert_array_equal(res.trajectory.q[-1], scene.task.start)  # home = start


def test_shipped_reach_scene_is_planned_and_checked() -> None:
    scene = load_scene(packaged_scene_path("tabletop_reach"))
    res = plan_scene(scene, plots=False)
    check_plan(scene, res)
    assert [p.kind for p in res.task.pieces] == ["free"] and res.segment_names == ("reach",)
    assert "tool at its goal(s) within" in res.report()


def test_every_shipped_task_scene_is_tested() -> None:
    names = [
        n for n in packaged_scenes() if load_scene(packaged_scene_path(n)).task.start is not None
    ]
    assert sorted(names) == sorted(TASK_SCENES)


def test_outputs_of_a_task(pick_place: tuple[Scene, PlanResult, Path]) -> None:
    _, res, out = pick_place
    with (out / "trajectory.csv").open() as fh:
        rows = list(csv.reader(fh))
    assert tuple(rows[0]) == CSV_HEADER and rows[0][-1] == "segment"
    data = np.array(rows[1:], dtype=float)
    assert data.shape == (res.trajectory.t.size, 25)
    seg = data[:, -1].astype(int)
    np.testing.assert_array_equal(seg, res.segment)
    assert set(seg.tolist()) == {0, 1, 2} and np.all(np.diff(seg) >= 0)
    np.testing.assert_allclose(data[:, 3:10], res.trajectory.q, atol=1e-8)
    # psi is the arm angle of q on every row, s in [0, 1]
    psi = res.robot.arm_angle(data[:, 3:10])[0]
    dpsi = (data[:, 2] - psi + np.pi) % (2 * np.pi) - np.pi
    assert np.max(np.abs(dpsi)) < 1e-6 and np.all((data[:, 1] >= 0) & (data[:, 1] <= 1))
    summary = json.loads((out / "summary.json").read_text())
    for key in ("success", "gc", "planning_time_s", "duration_s", "min_clearance_m", "files"):
        assert key in summary
    entries = summary["segments"]
    assert [e["name"] for e in entries] == ["approach", "carry", "home"]
    assert [e["kind"] for e in entries] == ["goal", "path", "joints"]
    assert entries[0]["t_start_s"] == 0.0
    assert entries[-1]["t_end_s"] == pytest.approx(summary["duration_s"], abs=1e-6)
    for a, b in itertools.pairwise(entries):
        assert a["t_end_s"] == b["t_start_s"]
    assert entries[0]["goal_error_m"] < 1e-4 and entries[1]["max_path_error_m"] < 1e-4
    assert sum(e["samples"] for e in entries) == summary["samples"]
    assert Path(summary["files"]["joints"]).read_bytes()[:4] == b"\x89PNG"
    assert Path(summary["files"]["feasibility_map"]).is_file()


def _write(tmp_path: Path, task: dict[str, Any], obstacles: list[Any] | None = None) -> Path:
    data = yaml.safe_load(packaged_scene_path("pick_place").read_text())
    data["task"] = task
    if obstacles is not None:
        data["obstacles"] = obstacles
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _run(path: Path) -> tuple[int, str]:
    out, err = io.StringIO(), io.StringIO()
    code = main(["plan", str(path), "--no-plots"], out=out, err=err)
    return code, err.getvalue()


START = [0.0, 0.5, 0.0, -1.2, 0.0, 0.9, 0.0]
HOME = {"joints": START}
FAR = {"xyz": [1.5, 0, 0.4]}  # the wrist centre (0.126 m below the tool) 682.5 mm out of reach
GOAL = {"goal": {"xyz": [0.5, -0.3, 0.3], "rpy": [3.141592653589793, 0, 0]}}


@pytest.mark.parametrize(
    ("task", "code", "words"),
    [
        ({"start": {"q": [0, 0.5, 0, -2.5, 0, 0.9, 0]}, "segments": [HOME]}, 2,
         "task.start.q[3]: joint 4"),
        ({"start": {"q": [0, 0.5, 0]}, "segments": [HOME]}, 2,
         "task.start.q: expected a list of 7 numbers, got 3 items"),
        ({"start": {"q": START}, "segments": []}, 2, "task.segments: expected at least one"),
        ({"start": {"q": START}, "segments": [GOAL, {"joints": [0, 0.5, 0, -1.2, 0, 0.9]}]}, 2,
         "task.segments[1].joints: expected a list of 7 numbers, got 6 items"),
        ({"start": {"q": START}, "segments": [{**GOAL, **HOME}]}, 2,
         "task.segments[0]: give exactly one of 'goal'"),
        ({"start": {"q": START}, "segments": [{"jionts": START}]}, 2,
         "task.segments[0].jionts: unknown key"),
        ({"segments": [GOAL]}, 2, "task.start: required"),
        ({"start": {"q": START}, "segments": [HOME, {"name": "far", "goal": FAR}]}, 3,
         "segment 1 (far) fails in its goal configuration: no reach goal"),
        ({"start": {"q": START}, "goal": FAR}, 3,
         "segment 0 (reach) fails in its goal configuration: no reach goal (tool at x=1.500 "
         "y=0.000 z=0.400 m): no feasible arm angle in any of the 8 configurations tried: "
         "unreachable (the wrist centre lies 682.5 mm beyond the reachable shell)"),
    ],
)  # fmt: skip
def test_bad_tasks_exit_with_one_line(
    tmp_path: Path, task: dict[str, Any], code: int, words: str
) -> None:
    got, err = _run(_write(tmp_path, task))
    assert got == code and err.count("\n") == 1, err
    assert words in err


def test_start_in_collision_exits_2_naming_the_pair(tmp_path: Path) -> None:
    scene = load_scene(packaged_scene_path("pick_place"))
    elbow = robot_for_scene(scene).link_placements(np.asarray(START))[4][:3, 3]
    ball = {"name": "ball", "type": "sphere", "radius": 0.05, "pose": {"xyz": elbow.tolist()}}
    got, err = _run(_write(tmp_path, {"start": {"q": START}, "segments": [GOAL]}, [ball]))
    assert got == 2 and err.count("\n") == 1
    assert "task.start.q: in collision: " in err and "ball" in err


def test_task_yaml_is_parsed_into_segments() -> None:
    line = {"type": "line", "from": {"xyz": [0.5, 0, 0.3]}, "to": {"xyz": [0.5, 0.2, 0.3]}}
    task = {
        "start": {"q": START},
        "gc": [1, 1, 1],
        "segments": [GOAL, {"path": line, "name": "weld"}, {"path": line}, HOME],
    }
    spec = parse_scene({"task": task}, ".").task
    assert spec is not None and spec.kind == "segments" and spec.gc == (1, 1, 1)
    np.testing.assert_array_equal(spec.start, START)
    segs = spec.segment_list()
    assert [type(s) for s in segs] == [GoalSegment, PathSegment, PathSegment, JointsSegment]
    assert [s.name for s in segs] == ["reach 1", "weld", "path 2", "joints 1"]
    with pytest.raises(SceneError, match=r"task.segments\[1\].name: duplicate segment name"):
        parse_scene({"task": {"segments": [{**HOME, "name": "a"}, {**HOME, "name": "a"}]}}, ".")
    with pytest.raises(SceneError, match="not all three"):
        parse_scene({"task": {"goal": GOAL["goal"], "path": line, "segments": [HOME]}}, ".")


def _pose(y: float) -> dict[str, list[float]]:
    return {"xyz": [0.5, y, 0.3], "rpy": [3.141592653589793, 0, 0]}


def test_each_path_of_a_task_has_its_own_map_plot(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Test gap: two paths (segments 1 and 3, so a path's index among the paths is not its
    segment): each map file is drawn from its own path's map and Ψ(s) (the map's path starts at
    that segment's first pose; Ψ(0) is, to 1e-4 rad, the arm angle where the trajectory enters
    the segment)."""
    from planner.app.outputs import plots

    drawn: dict[str, Any] = {}
    real = plots.plot_feasibility_map

    def record(fmap: Any, out: Path, **kw: Any) -> Path:
        drawn[Path(out).name] = (fmap, kw["psi_path"])  # a temporary name: .planner-tmp-STEM-*
        return real(fmap, out, **kw)

    monkeypatch.setattr(plots, "plot_feasibility_map", record)
    first = {"type": "line", "from": _pose(-0.3), "to": _pose(-0.1)}
    second = {"type": "line", "from": _pose(0.1), "to": _pose(0.3)}
    segments = [{"goal": _pose(-0.3)}, {"path": first}, {"goal": _pose(0.1)}, {"path": second}]
    task = {"start": {"q": START}, "segments": segments}
    scene = load_scene(_write(tmp_path, task))
    out = tmp_path / "out"
    res = plan_scene(scene, out_dir=out)
    assert [(p.segment, p.kind) for p in res.task.pieces if p.kind == "path"] == [
        (1, "path"), (3, "path")]  # fmt: skip
    assert {k for k in res.files if k.startswith("feasibility_map")} == {
        "feasibility_map", "feasibility_map_3"}  # fmt: skip
    assert (out / "feasibility_map.png").is_file() and (out / "feasibility_map_3.png").is_file()
    assert len(drawn) == 2
    for stem, segment, y0 in (("feasibility_map", 1, -0.3), ("feasibility_map_3", 3, 0.1)):
        ((fmap, psi_path),) = [v for k, v in drawn.items() if f"-{stem}-" in k]
        np.testing.assert_allclose(fmap.path.pose(0.0)[:3, 3], [0.5, y0, 0.3], atol=1e-12)
        k = int(np.flatnonzero(res.segment == segment)[0])
        psi = res.robot.arm_angle(res.trajectory.q[k])[0]
        d = (float(psi_path.psi_at(np.array([0.0]))[0]) - psi + np.pi) % (2 * np.pi) - np.pi
        assert abs(d) < 1e-4, (stem, d)
