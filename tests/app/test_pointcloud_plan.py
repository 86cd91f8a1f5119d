"""The default ellipse against a scan of its obstacles: it plans and keeps the margin to every
point (distances from the URDF's collision shapes, brute force), where the plan without them
would pass inside the cloud."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh
import yaml

from planner.app.pipeline import plan_scene
from planner.app.scene import load_scene, packaged_scene_path, robot_for_scene
from planner.sets.collision.geometry import classify_geometry
from tests.sets.collision.cloud_oracle import min_point_distance

N_POINTS = 60_000


def surface_points(scene_path: Path, n: int, seed: int) -> np.ndarray:
    """n points (world frame) sampled evenly by area on the surfaces of a scene's obstacles."""
    meshes = []
    for o in load_scene(scene_path).obstacles:
        if o.type == "box":
            m = trimesh.creation.box(o.size)
        elif o.type == "cylinder":
            m = trimesh.creation.cylinder(o.radius, o.length, sections=128)
        else:
            m = trimesh.creation.icosphere(5, o.radius)
        m.apply_transform(o.pose)
        meshes.append(m)
    pts, _ = trimesh.sample.sample_surface(trimesh.util.concatenate(meshes), n, seed=seed)
    return np.asarray(pts, dtype=float)


@pytest.fixture(scope="module")
def clouds(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, np.ndarray]:
    d = tmp_path_factory.mktemp("cloud")
    default = packaged_scene_path("default")
    pts = surface_points(default, N_POINTS, seed=0)
    np.save(d / "scan.npy", np.vstack([pts, [[np.nan, 0, 0]]]))
    data = yaml.safe_load(default.read_text())
    data["obstacles"] = [{"name": "scan", "type": "pointcloud", "file": "scan.npy",
                          "resolution": 0.01}]  # fmt: skip
    (d / "cloud.yaml").write_text(yaml.safe_dump(data))
    data["obstacles"] = []
    (d / "bare.yaml").write_text(yaml.safe_dump(data))
    return d / "cloud.yaml", d / "bare.yaml", pts


def test_default_ellipse_plans_around_its_scan_keeping_the_margin(clouds) -> None:
    cloud, bare, pts = clouds
    scene = load_scene(cloud)
    assert scene.obstacle("scan").cloud_counts == (N_POINTS + 1, 1)
    robot = robot_for_scene(scene)
    static = frozenset(g.index for g in classify_geometry(robot) if g.carrier == 0)
    margin = scene.robot.margin
    assert margin == pytest.approx(0.02)
    result = plan_scene(scene, seed=0)
    counts = result.summary()["point_clouds"]["scan"]
    assert counts["points"] == N_POINTS + 1 and counts["non_finite_dropped"] == 1
    assert 0 < counts["voxels"] < N_POINTS
    d = min_point_distance(robot, result.trajectory.q, pts, static)
    assert d.min() >= margin, d.min()
    # the same path planned without obstacles passes inside the cloud: the check can fail
    q_bare = plan_scene(load_scene(bare), seed=0).trajectory.q
    assert min_point_distance(robot, q_bare, pts, static).min() < 0.0


class _Node:
    """A stand-in for a meshcat visualizer: records set_object calls by path."""

    def __init__(self, calls: dict[str, object], path: str = "") -> None:
        self.calls, self.path = calls, path

    def __getitem__(self, key: str) -> _Node:
        return _Node(self.calls, f"{self.path}/{key}")

    def set_object(self, obj: object, *_: object) -> None:
        self.calls[self.path] = obj


def test_view_draws_the_cloud_subsampled() -> None:
    import meshcat.geometry as mg

    from planner.app.outputs.view_cloud import MAX_VIEW_POINTS, draw_cloud
    from planner.core.poses import pose_from_xyz_rpy
    from planner.sets.obstacles import Obstacle
    from planner.sets.voxels import voxel_centres

    rng = np.random.default_rng(0)
    pts = voxel_centres(rng.uniform(0, 1, (300_000, 3)), 0.01)
    assert len(pts) > MAX_VIEW_POINTS
    T = pose_from_xyz_rpy([1, 2, 3], [0, 0, 0.5])
    ob = Obstacle("scan", "pointcloud", pose=T, resolution=0.01, points=pts)
    calls: dict[str, object] = {}
    draw_cloud(_Node(calls), ob, (1.0, 0.0, 0.0, 1.0))
    obj = calls["/obstacles/scan"]
    assert isinstance(obj, mg.Points)
    drawn = np.asarray(obj.geometry.position, dtype=float).T
    assert drawn.shape == (MAX_VIEW_POINTS, 3)
    world = pts @ T[:3, :3].T + T[:3, 3]
    lo, hi = world.min(axis=0), world.max(axis=0)
    assert np.all(drawn >= lo - 1e-5) and np.all(drawn <= hi + 1e-5)


def test_a_cloud_that_blocks_the_path_is_named(tmp_path: Path) -> None:
    import os
    import subprocess
    import sys

    rng = np.random.default_rng(3)
    blob = rng.uniform(-0.12, 0.12, (40_000, 3)) + [0.55, 0.0, 0.5]  # around the ellipse centre
    ring = 0.2 * np.c_[0 * blob[:, 0], np.cos(blob[:, 0] * 26), np.sin(blob[:, 0] * 26)]
    np.save(tmp_path / "blob.npy", np.vstack([blob, ring + [0.55, 0, 0.5]]))
    data = yaml.safe_load(packaged_scene_path("default").read_text())
    data["obstacles"] = [{"name": "blob", "type": "pointcloud", "file": "blob.npy"}]
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(data))
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2])}
    run = subprocess.run(
        [sys.executable, "-m", "planner", "plan", str(tmp_path / "s.yaml"), "--out",
         str(tmp_path / "o")],
        capture_output=True, text=True, env=env, timeout=600,
    )  # fmt: skip
    assert run.returncode == 3, run.stderr
    assert "blob" in run.stderr, run.stderr
    assert (tmp_path / "o" / "feasibility_map.png").is_file()
