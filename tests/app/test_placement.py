"""`planner place`: the tabletop scene with its robot moved away, a wall, local against Ray.

The moved scene is the shipped tabletop scene seen from a robot standing 1.9 m away, turned by
2 rad (the same as turning and moving the scene away from the robot): its path is out of reach.
The placement region holds the shipped base (x = y = yaw = 0), whose exact margin optimum is
the known-good value; `place` must find at least 0.95 of it, and of a brute-force grid's best.
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from planner.app.cli import main
from planner.app.pipeline import plan_scene
from planner.app.placement import base_pose, dump_scene, evaluate_base, init_placement_worker
from planner.app.scene import load_scene, packaged_scene_path, robot_for_scene
from planner.app.scene.placement import parse_placement
from planner.errors import SceneError

REPO = Path(__file__).resolve().parents[2]
REGION = {"x": [-0.25, 0.35], "y": [-0.3, 0.3], "yaw": [-0.6, 0.6],
          "resolution": {"xy": 0.3, "yaw": 0.6}, "evaluate": 4, "refine": 1}  # fmt: skip


def _moved(tmp: Path, placement: dict[str, Any], extra: list[Any] = ()) -> Path:  # type: ignore[assignment]
    data = yaml.safe_load(packaged_scene_path("tabletop").read_text())
    data["robot"]["base"] = {"xyz": [1.5, 1.2, 0.0], "rpy": [0, 0, 2.0]}
    data["obstacles"].extend(extra)
    data["placement"] = placement
    path = tmp / "moved.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.fixture(scope="module")
def placed(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, Any], float]:
    tmp = tmp_path_factory.mktemp("place")
    scene = _moved(tmp, REGION)
    out = tmp / "out"
    got = io.StringIO()
    code = main(["place", str(scene), "--out", str(out), "--workers", "2", "--no-view",
                 "--no-bag", "--json"], out=got)  # fmt: skip
    assert code == 0
    known = plan_scene(load_scene(packaged_scene_path("tabletop")), plots=False)
    return out, json.loads(got.getvalue()), float(known.objective["optimum"])


# ------------------------------------------------------------------------------ the key
def test_placement_key_is_validated() -> None:
    spec = parse_placement({"x": [0, 1], "y": [0, 0], "yaw": [-math.pi, math.pi]})
    assert spec is not None and spec.full_turn
    assert spec.shape == (11, 1, 16)  # a whole turn at pi/8 without its duplicate end
    with pytest.raises(SceneError, match=r"placement\.x: expected \[lo, hi\] with lo <= hi, got "
                       r"\[2, 1\]"):  # fmt: skip
        parse_placement({"x": [2, 1], "y": [0, 0], "yaw": [0, 0]})
    with pytest.raises(SceneError, match=r"placement\.yaw: required key is missing"):
        parse_placement({"x": [0, 1], "y": [0, 0]})
    with pytest.raises(SceneError, match=r"placement\.resolution: the coarse grid would have"):
        parse_placement({"x": [0, 100], "y": [0, 100], "yaw": [0, 0],
                         "resolution": {"xy": 0.01}})  # fmt: skip
    with pytest.raises(SceneError, match=r"placement\.step: unknown key"):
        parse_placement({"x": [0, 1], "y": [0, 0], "yaw": [0, 0], "step": 1})


# ------------------------------------------------------------------------------ the search
def test_place_finds_a_base_as_good_as_the_shipped_one(
    placed: tuple[Path, dict[str, Any], float],
) -> None:
    out, summary, known = placed
    assert summary["success"] is True
    assert summary["value"] >= 0.95 * known
    # every value reported is a plan's exact optimum: the chosen one is re-planned here
    values = [c for c in summary["candidates"] if c["value"] is not None]
    assert max(c["value"] for c in values) == summary["value"]
    plan = json.loads((out / "summary.json").read_text())
    assert plan["objective"]["optimum"] == pytest.approx(summary["value"], abs=1e-6)
    assert {"placement.png", "scene.yaml", "trajectory.csv"} <= {p.name for p in out.iterdir()}
    placed_scene = yaml.safe_load((out / "scene.yaml").read_text())
    assert "placement" not in placed_scene
    b = summary["base"]
    assert placed_scene["robot"]["base"]["xyz"][:2] == pytest.approx([b["x"], b["y"]])


def test_the_chosen_plan_passes_independent_checks(
    placed: tuple[Path, dict[str, Any], float],
) -> None:
    """A fresh robot at the base of scene.yaml: every control step within the joint limits,
    the tool on the path (FK against the path at the step's s) and clear of the obstacles."""
    from planner.sets.collision import CollisionModel

    out, _, _ = placed
    scene = load_scene(out / "scene.yaml")
    robot = robot_for_scene(scene)
    rows = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    s, q = rows[:, 1], rows[:, 3:10]
    assert robot.within_limits(q, tol=1e-9).all()
    tool = robot.fk_batch(q)
    path = scene.task.path.build()  # type: ignore[union-attr]
    want = path.pose(s)
    assert np.abs(tool[:, :3, 3] - want[:, :3, 3]).max() < 1e-4
    assert np.abs(tool[:, :3, :3] - want[:, :3, :3]).max() < 1e-3
    collision = CollisionModel.from_scene(scene, robot)
    assert collision.all_free_q(q)


@pytest.mark.slow
def test_place_is_within_5_percent_of_a_brute_force_grid(
    placed: tuple[Path, dict[str, Any], float], tmp_path: Path
) -> None:
    """A grid of 4 x 4 x 3 bases over the region, each planned exactly in this process."""
    _, summary, _ = placed
    scene = load_scene(_moved(tmp_path, REGION))
    init_placement_worker(dump_scene(dataclasses.replace(scene)))
    best = -math.inf
    for x in np.linspace(*REGION["x"], 4):
        for y in np.linspace(*REGION["y"], 4):
            for w in np.linspace(*REGION["yaw"], 3):
                got = evaluate_base((0, tuple(base_pose(scene, x, y, w).ravel())))
                if got["value"] is not None:
                    best = max(best, got["value"])
    assert best > 0
    assert summary["value"] >= 0.95 * best


def test_a_wall_leaves_no_base_exit_3(tmp_path: Path) -> None:
    wall = {"name": "wall", "type": "box", "size": [0.4, 1.2, 0.6],
            "pose": {"xyz": [0.5, 0.0, 0.3]}}  # fmt: skip
    region = {"x": [-0.2, -0.1], "y": [0, 0], "yaw": [0, 0], "resolution": {"xy": 0.1},
              "evaluate": 2, "refine": 1}  # fmt: skip
    scene = _moved(tmp_path, region, [wall])
    err = io.StringIO()
    code = main(["place", str(scene), "--out", str(tmp_path / "out"), "--workers", "2"],
                out=io.StringIO(), err=err)  # fmt: skip
    assert code == 3
    assert "placement: no base in the region gives a plan" in err.getvalue()
    assert "wall" in err.getvalue()
    summary = json.loads((tmp_path / "out" / "placement.json").read_text())
    assert summary["success"] is False and summary["counts"]["planned"] == 2
    assert not (tmp_path / "out" / "trajectory.csv").exists()


def test_ray_and_local_agree(tmp_path: Path) -> None:
    import importlib.util

    if importlib.util.find_spec("ray") is None:  # not importorskip: that would import Ray here
        pytest.skip("the cluster extra (pip install '.[cluster]') is required")
    from ray_head import ray_head  # type: ignore[import-not-found]

    from planner.app.placement import place_base

    region = {"x": [-0.1, 0.2], "y": [-0.15, 0.15], "yaw": [0, 0], "resolution": {"xy": 0.3},
              "evaluate": 3, "refine": 0}  # fmt: skip
    scene = load_scene(_moved(tmp_path, region))
    local = place_base(scene, workers=2, plan=False)
    with ray_head(tmp_path / "head.log", str(REPO)) as address:
        on_ray = place_base(scene, ray_address=address, plan=False)
    assert on_ray.executor == f"ray {address}"

    def key(r: Any) -> list[Any]:
        return [(c.x, c.y, c.yaw, c.status, c.value) for c in r.candidates]

    assert key(on_ray) == key(local)
    assert (on_ray.candidate.x, on_ray.candidate.y, on_ray.candidate.value) == (
        local.candidate.x,
        local.candidate.y,
        local.candidate.value,
    )


def test_place_without_a_region_is_bad_input(tmp_path: Path) -> None:
    err = io.StringIO()
    scene = str(packaged_scene_path("tabletop"))
    code = main(["place", scene, "--out", str(tmp_path)], out=io.StringIO(), err=err)
    assert code == 2
    assert err.getvalue().startswith("planner: error: placement: `place` needs a placement")


def test_the_placed_scene_works_from_any_folder(tmp_path: Path) -> None:
    """scene.yaml of a mesh scene: the base set, placement gone, the mesh file made absolute."""
    from planner.app.placement.scene import write_placed_scene

    data = yaml.safe_load(packaged_scene_path("mesh_bin").read_text())
    data["placement"] = {"x": [0, 0.1], "y": [0, 0], "yaw": [0, 0]}
    (tmp_path / "meshes").mkdir()
    src = packaged_scene_path("mesh_bin").parent / "meshes" / "bin.stl"
    (tmp_path / "meshes" / "bin.stl").write_bytes(src.read_bytes())
    (tmp_path / "in.yaml").write_text(yaml.safe_dump(data))
    scene = load_scene(tmp_path / "in.yaml")
    (tmp_path / "out").mkdir()
    write_placed_scene(scene, base_pose(scene, 0.1, -0.2, 0.3), tmp_path / "out" / "scene.yaml")
    placed = load_scene(tmp_path / "out" / "scene.yaml")
    assert placed.placement is None
    assert placed.robot.base[:3, 3] == pytest.approx([0.1, -0.2, 0.0])
    assert math.atan2(placed.robot.base[1, 0], placed.robot.base[0, 0]) == pytest.approx(0.3)
    assert [o.name for o in placed.obstacles] == [o.name for o in scene.obstacles]
