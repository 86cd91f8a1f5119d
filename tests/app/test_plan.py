"""Planning along Cartesian paths: every shipped path scene, checked step by step; failures."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
import pytest
import yaml

from planner.app.cli import main
from planner.app.pipeline import PlanResult, plan_scene
from planner.app.scene import Scene, load_scene, packaged_scene_path, packaged_scenes


def _has_path(name: str) -> bool:
    task = load_scene(packaged_scene_path(name)).task
    return task is not None and task.path is not None


PATH_SCENES = [name for name in packaged_scenes() if _has_path(name)]


def brute_force_clearance(scene: Scene, robot, q: np.ndarray) -> np.ndarray:  # type: ignore[no-untyped-def]
    """Min distance robot-obstacles per configuration, with Pinocchio placements and coal."""
    model, gmodel = robot.model, robot.collision_model
    data, gdata = model.createData(), gmodel.createData()
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    obstacles = [(ob.geometry(), ob.coal_transform()) for ob in scene.obstacles]
    out = np.full(len(q), np.inf)
    base = pin.SE3(robot.base[:3, :3], robot.base[:3, 3])
    for k, qk in enumerate(q):
        pin.updateGeometryPlacements(model, data, gmodel, gdata, qk)
        for go, M in zip(gmodel.geometryObjects, gdata.oMg, strict=True):
            W = base * M
            tf = coal.Transform3s(W.rotation, W.translation)
            for shape, otf in obstacles:
                res.clear()
                out[k] = min(out[k], coal.distance(go.geometry, tf, shape, otf, req, res))
    return out


@pytest.fixture(scope="module")
def plans() -> dict[str, tuple[Scene, PlanResult]]:
    out = {}
    for name in PATH_SCENES:
        scene = load_scene(packaged_scene_path(name))
        out[name] = (scene, plan_scene(scene))
    return out


def test_every_path_scene_is_planned(plans: dict[str, tuple[Scene, PlanResult]]) -> None:
    assert {"default", "tabletop", "shelf"} <= set(plans)


@pytest.mark.slow
@pytest.mark.parametrize("name", PATH_SCENES)
def test_trajectory_checked_step_by_step(
    name: str, plans: dict[str, tuple[Scene, PlanResult]]
) -> None:
    scene, res = plans[name]
    robot, traj = res.robot, res.trajectory
    path = scene.task.path.build()  # type: ignore[union-attr]
    # the tool on the path at every control step (Pinocchio FK)
    for k in range(traj.t.size):
        F = robot.fk(traj.q[k])
        P = path.pose(float(traj.s[k]))
        assert np.linalg.norm(F[:3, 3] - P[:3, 3]) < 1e-4
        assert np.linalg.norm(pin.log3(P[:3, :3].T @ F[:3, :3])) < 1e-3
    # limits: positions, velocities, accelerations (1e-6 relative)
    vel = robot.velocity_limits * scene.limits.velocity_scale
    acc = np.asarray(scene.limits.acceleration)
    assert np.all(traj.q >= robot.lower - 1e-9) and np.all(traj.q <= robot.upper + 1e-9)
    assert np.all(np.abs(traj.dq) <= vel * (1 + 1e-6))
    assert np.all(np.abs(traj.ddq) <= acc * (1 + 1e-6))
    # starts and ends at rest, ends at s = 1
    assert np.allclose(traj.dq[0], 0, atol=1e-9) and np.allclose(traj.dq[-1], 0, atol=1e-9)
    assert traj.s[0] == pytest.approx(0.0, abs=1e-9) and traj.s[-1] == pytest.approx(1.0)
    # clearance >= margin at every step, by direct coal queries on the full arm
    clear = brute_force_clearance(scene, robot, traj.q)
    assert np.min(clear) >= scene.robot.margin - 1e-6
    assert res.min_clearance_m == pytest.approx(float(np.min(clear)), abs=1e-6)


def test_cli_plan_writes_design_outputs(tmp_path: Path) -> None:
    out, err = io.StringIO(), io.StringIO()
    code = main(["plan", "--out", str(tmp_path), "--json"], out=out, err=err)
    assert code == 0, err.getvalue()
    summary = json.loads(out.getvalue())
    for key in ("success", "gc", "planning_time_s", "duration_s", "min_clearance_m", "files"):
        assert key in summary
    assert summary["success"] is True and len(summary["gc"]) == 3
    assert json.loads((tmp_path / "summary.json").read_text())["gc"] == summary["gc"]
    with (tmp_path / "trajectory.csv").open() as fh:
        rows = list(csv.reader(fh))
    header = ["t", "s", "psi"] + [f"{p}{i}" for p in ("q", "dq", "ddq") for i in range(1, 8)]
    assert rows[0] == [*header, "segment"]
    data = np.array(rows[1:], dtype=float)
    assert data.shape[1] == 25 and np.all(np.isfinite(data)) and np.all(data[:, -1] == 0)
    assert np.all(np.diff(data[:, 0]) > 0) and np.all(np.abs(data[:, 2]) <= np.pi + 1e-9)
    for kind in ("feasibility_map", "joints"):
        png = Path(summary["files"][kind])
        assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert err.getvalue() == ""


def _scene_with(tmp_path: Path, **changes: object) -> Path:
    data = yaml.safe_load(packaged_scene_path("default").read_text())
    for key, value in changes.items():
        section, _, field = key.partition("__")
        if field:
            data[section][field] = value
        else:
            data[section] = value
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _fail(path: Path) -> tuple[int, str]:
    out, err = io.StringIO(), io.StringIO()
    code = main(["plan", str(path), "--no-plots"], out=out, err=err)
    return code, err.getvalue()


def test_obstacle_on_the_tool_path_exits_3(tmp_path: Path) -> None:
    scene = load_scene(packaged_scene_path("default"))
    path = scene.task.path.build()  # type: ignore[union-attr]
    p = path.position(0.5)
    block = [{"name": "block", "type": "sphere", "radius": 0.04, "pose": {"xyz": p.tolist()}}]
    yaml_path = _scene_with(tmp_path, obstacles=block)
    code, err = _fail(yaml_path)
    assert code == 3 and err.count("\n") == 1
    assert "collision with block" in err
    s = float(err.split("s = ")[1].split(" ")[0])
    # The wrist sphere (r 0.075 m, 0.126 m above the tool point) meets the block plus the margin
    # first: at the path point where |W - block| = 0.075 + 0.04 + 0.02.
    ss = np.linspace(0.0, 0.5, 50001)
    w = path.position(ss) + np.array([0.0, 0.0, 0.126])
    s_hit = ss[np.argmax(np.linalg.norm(w - p, axis=1) < 0.135)]
    assert s == pytest.approx(s_hit, abs=0.01)
    xyz = [float(err.split(f"{k}=")[1].split(" ")[0]) for k in "xyz"]
    np.testing.assert_allclose(xyz, path.position(s), atol=2e-3)


def test_point_out_of_reach_exits_3(tmp_path: Path) -> None:
    line = {
        "type": "line",
        "from": {"xyz": [0.5, 0.0, 0.4], "rpy": [3.141592653589793, 0, 0]},
        "to": {"xyz": [1.3, 0.0, 0.4], "rpy": [3.141592653589793, 0, 0]},
    }
    yaml_path = _scene_with(tmp_path, obstacles=[], task={"path": line})
    code, err = _fail(yaml_path)
    assert code == 3 and "unreachable" in err
    s = float(err.split("s = ")[1].split(" ")[0])
    # the wrist centre leaves the shell |SW| = 0.82 m at x with (x^2 + (0.526 - 0.36)^2) = 0.82^2
    x_out = np.sqrt(0.82**2 - (0.4 + 0.126 - 0.36) ** 2)
    s_out = (x_out - 0.5) / 0.8
    assert s == pytest.approx(s_out, abs=0.03)


def test_joint_limit_gap_for_every_gc_exits_3(tmp_path: Path) -> None:
    # The wrist centre passes within 0.41 m of the shoulder, where |q4| would exceed 120 deg in
    # every configuration: F(s) has a gap for all eight GC in the middle of the path.
    line = {
        "type": "line",
        "from": {"xyz": [0.25, -0.5, 0.2], "rpy": [3.141592653589793, 0, 0]},
        "to": {"xyz": [0.25, 0.5, 0.2], "rpy": [3.141592653589793, 0, 0]},
    }
    yaml_path = _scene_with(tmp_path, obstacles=[], task={"path": line})
    code, err = _fail(yaml_path)
    assert code == 3 and err.count("\n") == 1 and "joint limits" in err
    s = float(err.split("s = ")[1].split(" ")[0])
    d_min = np.sqrt(0.42**2 + 0.40**2 - 2 * 0.42 * 0.40 * np.cos(np.radians(60)))
    y = np.sqrt(d_min**2 - 0.25**2 - (0.2 + 0.126 - 0.36) ** 2)
    assert s == pytest.approx((0.5 - y) / 1.0, abs=0.011)


def test_plan_subprocess_output_is_clean(tmp_path: Path) -> None:
    """No OMPL / nanobind chatter ("leaked instances") on stderr, JSON alone on stdout."""
    import subprocess
    import sys

    proc = subprocess.run(
        [sys.executable, "-m", "planner", "plan", "--out", str(tmp_path), "--json"],
        capture_output=True, text=True, check=False, timeout=300,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    assert json.loads(proc.stdout)["success"] is True


def test_velocity_scale_halves_the_velocity_limits() -> None:
    """limits.velocity_scale 0.5: every joint velocity (finite differences of q, an oracle
    independent of the timing's own dq) stays within half the URDF limits, and the motion is
    slower than at full speed (the scale is used, not ignored)."""
    import dataclasses

    scene = load_scene(packaged_scene_path("paper_fig27"))
    full = plan_scene(scene, seed=3)
    half_scene = dataclasses.replace(
        scene, limits=dataclasses.replace(scene.limits, velocity_scale=0.5)
    )
    half = plan_scene(half_scene, seed=3)
    robot = half.robot
    for result, scale in ((full, 1.0), (half, 0.5)):
        traj = result.trajectory
        dq_fd = np.diff(traj.q, axis=0) / np.diff(traj.t)[:, None]
        assert np.all(np.abs(dq_fd) <= scale * robot.velocity_limits * (1 + 1e-3) + 1e-9)
    peak_half = np.max(np.abs(half.trajectory.dq) / robot.velocity_limits)
    peak_full = np.max(np.abs(full.trajectory.dq) / robot.velocity_limits)
    assert peak_half <= 0.5 + 1e-6
    assert peak_full > 0.5  # at full speed some joint goes faster than half its limit, so ...
    assert half.trajectory.duration > full.trajectory.duration  # ... the half-speed bound binds


def test_a_floor_under_the_base_changes_nothing(tmp_path: Path) -> None:
    """A floor the base stands on (touching the base link) gives the plan without the floor:
    the base link's constant distance to it neither caps the margin objective nor becomes the
    reported clearance; a floor through the base is a scene error naming the pair (exit 2)."""
    data = yaml.safe_load(packaged_scene_path("default").read_text())
    floor = {"name": "floor", "type": "box", "size": [2.0, 2.0, 0.04],
             "pose": {"xyz": [0.3, 0.0, -0.02]}}  # fmt: skip
    plain = tmp_path / "plain.yaml"
    plain.write_text(yaml.safe_dump(data))
    data["obstacles"].append(floor)
    on_floor = tmp_path / "floor.yaml"
    on_floor.write_text(yaml.safe_dump(data))
    out = {}
    for path in (plain, on_floor):
        got = io.StringIO()
        assert main(["plan", str(path), "--json", "--no-plots", "--no-view"], out=got) == 0
        s = json.loads(got.getvalue())
        out[path.stem] = {
            k: v
            for k, v in s.items()
            if k not in ("planning_time_s", "stage_times_s", "segments", "files")
        }
    assert out["floor"] == out["plain"]
    assert out["floor"]["min_clearance_m"] > 0.05  # not the base link's 0 mm to the floor
    floor["pose"]["xyz"][2] = -0.01  # 10 mm up: through the base link
    on_floor.write_text(yaml.safe_dump(data))
    err = io.StringIO()
    assert main(["plan", str(on_floor), "--no-plots", "--no-view"], out=io.StringIO(), err=err) == 2
    assert err.getvalue().count("\n") == 1
    assert (
        "iiwa_link_0, whose collision shape no joint moves, lies 10.0 mm inside obstacle 'floor'"
        in err.getvalue()
    )
