"""follow_path: refusal of the Drake scenario of issue 15, the time-limit message."""

from __future__ import annotations

import io
import json
import re
from pathlib import Path

import numpy as np
import pytest

from planner.app.pipeline import robot_for_scene
from planner.app.scene import load_scene, packaged_scene_path
from planner.errors import NoPlanError
from planner.planning.search.types import SearchSettings
from planner.planning.strategies import corridor as corridor_search
from planner.planning.strategies.follow import follow_path
from planner.planning.strategies.margin import candidate
from planner.robot.ik import GC
from planner.sets.collision import CollisionModel

ROOT = Path(__file__).resolve().parents[3]
DRAKE = ROOT / "tests" / "data" / "drake_iiwa14.urdf"


@pytest.mark.slow  # the map of Drake's URDF takes the general collision path (~20 s here)
def test_drake_default_scene_is_refused_with_the_reason(tmp_path: Path) -> None:
    from planner.app.cli import main

    text = packaged_scene_path("default").read_text()
    text = text.replace("urdf: iiwa14", f"urdf: {DRAKE}")
    text = text.replace("task:\n", "task:\n  gc: [1, 1, 1]\n")
    scene_file = tmp_path / "drake.yaml"
    scene_file.write_text(text)
    out, err = io.StringIO(), io.StringIO()
    code = main(["plan", str(scene_file), "--out", str(tmp_path / "o")], out=out, err=err)
    assert code == 3
    line = err.getvalue().strip()
    m = re.search(
        r"at s = ([0-9.]+) \(tool at [^)]*\) the arm angles reachable from the start run out", line
    )
    assert m is not None, line
    assert 0.47 <= float(m.group(1)) <= 0.50  # issue 15: the band closes near s = 0.49
    # Issue 15 read the band that continues as opening at s = 0.42 (Ψ 0.65); the refined sweep
    # shows that band is cut from s = 1 by a 0.3 rad gap near s = 0.76 (the coarse grid's
    # 0.5 rad growth per step jumped it), and the band that does continue opens at s = 0.735.
    m2 = re.search(r"continue start at s = ([0-9.]+) at Ψ ([-0-9.]+)", line)
    assert m2 is not None, line
    assert 0.72 <= float(m2.group(1)) <= 0.75 and -0.3 <= float(m2.group(2)) <= -0.1
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["success"] is False and summary["configurations"]["1,1,1"]["joined"] is False
    # independent check of the named cause at the blocking pose: true placements, coal
    scene = load_scene(scene_file)
    robot = robot_for_scene(scene)
    col = CollisionModel.from_scene(scene, robot)
    T = scene.task.path.build().pose(summary["s"])
    q = robot.ik(T, summary["psi"], GC(1, 1, 1))
    cl = col.clearance_q(q[None])
    assert not cl.free[0]
    assert summary["blocker"].replace("self-collision ", "").split(" / ") == list(cl.pair[0]) or (
        summary["blocker"] == f"collision with {cl.pair[0][1]} ({cl.pair[0][0]})"
    )


def test_time_limit_says_so(monkeypatch: pytest.MonkeyPatch) -> None:
    def no_path(*args: object, **kwargs: object) -> None:
        raise NoPlanError("search: no path found", s=1.0, reason="no path found")

    monkeypatch.setattr(corridor_search, "search_corridor", no_path)
    monkeypatch.setattr(candidate, "check_candidate", lambda *a, **k: None)  # no shortcut
    scene = load_scene(ROOT / "configs" / "scenes" / "paper_fig27.yaml")
    robot = robot_for_scene(scene)
    col = CollisionModel.from_scene(scene, robot)
    settings = SearchSettings(time_limit=5.0)
    with pytest.raises(NoPlanError) as info:
        follow_path(robot, col, scene.task.path.build(), settings, gcs=(GC(1, 1, -1),))
    msg = str(info.value)
    assert "no path found within the 5 s time limit" in msg
    assert "cannot be followed" not in msg and info.value.reason == "time limit"
    assert np.isnan(info.value.s)
