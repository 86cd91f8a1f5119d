"""The ROS 2 outputs: trajectory_bag/ (rosbag2, MCAP) and trajectory.yaml equal trajectory.csv."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from planner.app.cli import main
from planner.app.outputs.ros_bag import MSGTYPE, TOPIC, duration_parts, read_bag


def read_csv(path: Path) -> dict[str, np.ndarray]:
    with path.open() as fh:
        rows = list(csv.reader(fh))
    data = np.array([[float(v) for v in r] for r in rows[1:]])
    return {name: data[:, i] for i, name in enumerate(rows[0])}


def block(cols: dict[str, np.ndarray], prefix: str) -> np.ndarray:
    return np.column_stack([cols[f"{prefix}{i}"] for i in range(1, 8)])


@pytest.fixture(scope="module")
def planned(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("bag")
    code = main(["plan", "--out", str(out), "--no-view", "--no-plots", "--quiet"],
                out=io.StringIO(), err=io.StringIO())  # fmt: skip
    assert code == 0
    return out


def test_bag_read_back_equals_the_csv(planned: Path) -> None:
    cols = read_csv(planned / "trajectory.csv")
    bag = planned / "trajectory_bag"
    assert sorted(p.name for p in bag.iterdir()) == ["metadata.yaml", "trajectory_bag.mcap"]
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["storage_identifier"] == "mcap"
    messages = read_bag(bag)
    assert len(messages) == 1
    topic, _, msg = messages[0]
    assert topic == TOPIC and msg.__msgtype__ == MSGTYPE
    assert list(msg.joint_names) == [f"iiwa_joint_{i}" for i in range(1, 8)]
    assert len(msg.points) == cols["t"].size
    pos = np.array([p.positions for p in msg.points])
    vel = np.array([p.velocities for p in msg.points])
    acc = np.array([p.accelerations for p in msg.points])
    ns = np.array([p.time_from_start.sec * 10**9 + p.time_from_start.nanosec for p in msg.points])
    np.testing.assert_allclose(pos, block(cols, "q"), rtol=0, atol=1e-12)
    np.testing.assert_allclose(vel, block(cols, "dq"), rtol=0, atol=1e-12)
    np.testing.assert_allclose(acc, block(cols, "ddq"), rtol=0, atol=1e-12)
    assert np.max(np.abs(ns - np.round(cols["t"] * 1e9))) <= 1
    assert all(p.time_from_start.nanosec < 10**9 for p in msg.points)
    summary = json.loads((planned / "summary.json").read_text())
    assert summary["files"]["bag"] == str(bag)


def test_yaml_is_the_same_message(planned: Path) -> None:
    cols = read_csv(planned / "trajectory.csv")
    msg = yaml.safe_load((planned / "trajectory.yaml").read_text())
    assert msg["header"] == {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""}
    assert msg["joint_names"] == [f"iiwa_joint_{i}" for i in range(1, 8)]
    pts = msg["points"]
    assert len(pts) == cols["t"].size
    np.testing.assert_array_equal(np.array([p["positions"] for p in pts]), block(cols, "q"))
    np.testing.assert_array_equal(np.array([p["accelerations"] for p in pts]), block(cols, "ddq"))
    assert all(p["effort"] == [] for p in pts)
    ns = np.array([p["time_from_start"]["sec"] * 10**9 + p["time_from_start"]["nanosec"]
                   for p in pts])  # fmt: skip
    assert np.max(np.abs(ns - np.round(cols["t"] * 1e9))) <= 1


def test_duration_parts() -> None:
    assert duration_parts(0.0) == (0, 0)
    assert duration_parts(2.01) == (2, 10_000_000)
    assert duration_parts(1.9999999999) == (2, 0)


def test_no_bag_and_a_rerun_replaces_the_bag(tmp_path: Path) -> None:
    args = ["plan", "--out", str(tmp_path), "--no-view", "--no-plots", "--quiet"]
    assert main(args, out=io.StringIO(), err=io.StringIO()) == 0
    first = (tmp_path / "trajectory_bag" / "metadata.yaml").read_text()
    assert main(args, out=io.StringIO(), err=io.StringIO()) == 0  # the old bag replaced
    assert (tmp_path / "trajectory_bag" / "metadata.yaml").read_text() != first
    assert main([*args, "--no-bag"], out=io.StringIO(), err=io.StringIO()) == 0
    assert not (tmp_path / "trajectory_bag").exists()
    assert not (tmp_path / "trajectory.yaml").exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".planner-tmp-")]


def test_a_foreign_trajectory_bag_folder_is_refused(tmp_path: Path) -> None:
    (tmp_path / "trajectory_bag").mkdir()
    (tmp_path / "trajectory_bag" / "notes.txt").write_text("mine")
    err = io.StringIO()
    code = main(["plan", "--out", str(tmp_path), "--no-view", "--no-plots", "--quiet"],
                out=io.StringIO(), err=err)  # fmt: skip
    assert code == 2
    assert "notes.txt" in err.getvalue()
    assert (tmp_path / "trajectory_bag" / "notes.txt").exists()


def test_atomic_directory_is_removed_on_failure(tmp_path: Path) -> None:
    from planner.app.outputs.atomic import AtomicFiles

    with pytest.raises(RuntimeError), AtomicFiles(tmp_path) as files:
        d = files.directory("bag")
        d.mkdir()
        (d / "x.mcap").write_text("x")
        raise RuntimeError("stop")
    assert list(tmp_path.iterdir()) == []
    with AtomicFiles(tmp_path) as files:
        d = files.directory("bag")
        d.mkdir()
        (d / "x.mcap").write_text("x")
        files.path("summary.json").write_text("{}")
        files.commit()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bag", "summary.json"]
    assert (tmp_path / "bag" / "x.mcap").read_text() == "x"


def test_batch_writes_the_bag_unless_no_bag(tmp_path: Path) -> None:
    from planner.app.scene import packaged_scene_path

    scene = str(packaged_scene_path("tabletop"))
    for flag, present in (([], True), (["--no-bag"], False)):
        out = tmp_path / ("bag" if present else "nobag")
        argv = ["batch", scene, "--out", str(out), "--workers", "1", "--no-plots", "--quiet"]
        assert main([*argv, *flag], out=io.StringIO(), err=io.StringIO()) == 0
        (folder,) = [p for p in out.iterdir() if p.is_dir()]
        assert (folder / "trajectory_bag" / "metadata.yaml").exists() is present
        assert (folder / "trajectory.yaml").exists() is present
