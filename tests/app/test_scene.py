"""Tests for app.scene (YAML schema -> Scene) and core.data (packaged data lookup)."""

from __future__ import annotations

import dataclasses
import math
import re
import textwrap
from pathlib import Path

import coal
import numpy as np
import pytest
import trimesh

import planner.core.data as pdata
from planner.app.scene import (
    DEFAULT_ACCELERATION,
    KNOWN_PLANNERS,
    Scene,
    load_scene,
    packaged_scene_path,
    packaged_scenes,
    parse_scene,
)
from planner.core.poses import pose_from_xyz_rpy, quat_to_matrix, rpy_to_matrix
from planner.errors import PlannerError, SceneError
from planner.planning.paths.spec import CirclePath, EllipsePath, LinePath, PathSpec, WaypointsPath
from planner.sets.obstacles import Obstacle

DESIGN_EXAMPLE = """
robot:
  urdf: iiwa14               # packaged model name, or a path relative to this file
  tip: iiwa_link_ee
  base: {xyz: [0, 0, 0], rpy: [0, 0, 0]}
  margin: 0.02
obstacles:
  - {name: table, type: box, size: [1.0, 0.8, 0.04], pose: {xyz: [0.6, 0, -0.02]}}
  - {name: post, type: cylinder, radius: 0.05, length: 0.8, pose: {xyz: [0.4, -0.3, 0.4]}}
  - {name: ball, type: sphere, radius: 0.08, pose: {xyz: [0.5, 0.3, 0.6]}}
  - {name: bar, type: capsule, radius: 0.03, length: 0.5, pose: {xyz: [0, 0, 1], rpy: [1.57, 0, 0]}}
  - {name: bin, type: mesh, file: meshes/bin.stl, scale: 1.0, pose: {xyz: [0.5, 0, 0]}}
task:
  path:
    type: ellipse
    center: [0.55, 0.0, 0.5]
    axes: [[0, 0.2, 0], [0, 0, 0.15]]
    angles: [-3.141592653589793, 3.141592653589793]
    orientation: {rpy: [3.141592653589793, 0, 0]}
  gc: [1, 1, 1]
  start_psi: 0.0
planner:
  time_limit: 5.0
  algorithm: RRTConnect
  seed: 0
limits:
  velocity_scale: 1.0
  acceleration: [8.57, 8.57, 8.74, 11.36, 12.23, 15.72, 15.72]
"""

MINIMAL = "task: {goal: {xyz: [0.5, 0.0, 0.5]}}\n"


def write(tmp_path: Path, text: str, name: str = "scene.yaml") -> Path:
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def write_mesh(tmp_path: Path, extents: tuple[float, float, float] = (0.2, 0.3, 0.4)) -> Path:
    (tmp_path / "meshes").mkdir(exist_ok=True)
    p = tmp_path / "meshes" / "bin.stl"
    trimesh.creation.box(extents=extents).export(p)
    return p


def distance(obs: Obstacle, point: list[float]) -> float:
    """coal distance from the obstacle to a tiny sphere at a world point (+ its radius)."""
    probe, r = coal.Sphere(1e-4), 1e-4
    tf = coal.Transform3s(np.eye(3), np.asarray(point, dtype=float))
    d = coal.distance(
        obs.geometry(),
        obs.coal_transform(),
        probe,
        tf,
        coal.DistanceRequest(),
        coal.DistanceResult(),
    )
    return float(d) + r


def test_design_example_loads(tmp_path: Path) -> None:
    write_mesh(tmp_path)
    scene = load_scene(write(tmp_path, DESIGN_EXAMPLE))
    assert isinstance(scene, Scene)
    assert scene.source == (tmp_path / "scene.yaml").resolve()
    r = scene.robot
    assert r.urdf == "iiwa14" and r.is_packaged
    assert r.tip == "iiwa_link_ee"
    np.testing.assert_array_equal(r.base, np.eye(4))
    assert r.margin == 0.02
    assert r.allowed_collision_pairs is None and r.self_collision is True
    assert [o.name for o in scene.obstacles] == ["table", "post", "ball", "bar", "bin"]
    assert [o.type for o in scene.obstacles] == ["box", "cylinder", "sphere", "capsule", "mesh"]
    table = scene.obstacle("table")
    assert table.size == (1.0, 0.8, 0.04)
    np.testing.assert_array_equal(table.placement[:3, 3], [0.6, 0, -0.02])
    bar = scene.obstacle("bar")
    np.testing.assert_allclose(bar.pose[:3, :3], rpy_to_matrix([1.57, 0, 0]), atol=1e-15)
    mesh = scene.obstacle("bin")
    assert mesh.file == (tmp_path / "meshes" / "bin.stl").resolve()
    assert mesh.scale == (1.0, 1.0, 1.0)
    task = scene.task
    assert task is not None and task.kind == "path" and task.goal is None
    assert task.gc == (1, 1, 1) and task.start_psi == 0.0
    assert isinstance(task.path, PathSpec) and task.path.type == "ellipse"
    path = task.path.build()
    assert isinstance(path, EllipsePath)
    np.testing.assert_allclose(path.position(0.0), [0.55, -0.2, 0.0 + 0.5], atol=1e-12)
    np.testing.assert_allclose(path.orientation, rpy_to_matrix([math.pi, 0, 0]), atol=1e-15)
    assert scene.planner.algorithm == "RRTConnect" and scene.planner.seed == 0
    assert scene.limits.acceleration == DEFAULT_ACCELERATION
    with pytest.raises(SceneError, match="no obstacle named 'nope'"):
        scene.obstacle("nope")


def test_defaults(tmp_path: Path) -> None:
    scene = load_scene(write(tmp_path, MINIMAL))
    assert scene.robot.urdf == "iiwa14" and scene.robot.tip is None and scene.robot.margin == 0.0
    np.testing.assert_array_equal(scene.robot.base, np.eye(4))
    assert scene.obstacles == ()
    assert scene.task is not None and scene.task.kind == "goal" and scene.task.path is None
    assert scene.task.gc is None and scene.task.start_psi is None
    np.testing.assert_array_equal(scene.task.goal, pose_from_xyz_rpy([0.5, 0, 0.5], [0, 0, 0]))
    p, lim = scene.planner, scene.limits
    assert (p.time_limit, p.algorithm, p.seed, p.max_dpsi_ds, p.s_resolution) == (
        5.0,
        "RRTConnect",
        0,
        20.0,
        0.01,
    )
    assert (lim.velocity_scale, lim.control_rate) == (1.0, 100.0)
    assert lim.acceleration == (8.57, 8.57, 8.74, 11.36, 12.23, 15.72, 15.72)
    # no task at all, null sections count as omitted
    empty = parse_scene({"obstacles": None, "planner": None, "robot": None}, tmp_path)
    assert empty.task is None and empty.obstacles == () and empty.source is None


def test_extensions_and_pose_forms(tmp_path: Path) -> None:
    text = """
    robot:
      base: {xyz: [0.1, 0.2, 0.3], quat: [0, 0, 2, 0]}   # normalised: 180 deg about z
      allowed_collision_pairs: [[link_1, link_3], [link_5, link_7]]
      self_collision: false
    task:
      path: {type: line, from: {xyz: [0.5, 0, 0.3]}, to: {xyz: [0.5, 0.2, 0.3], rpy: [0, 0, 1]}}
      start_psi: 3.14159265359        # a hair above pi: clipped
    planner: {max_dpsi_ds: 5, s_resolution: 2e-3, seed: 7, algorithm: PRM, time_limit: 1e1}
    limits: {control_rate: 250, velocity_scale: 0.5}
    """
    scene = load_scene(write(tmp_path, text))
    np.testing.assert_allclose(scene.robot.base[:3, :3], np.diag([-1.0, -1.0, 1.0]), atol=1e-15)
    np.testing.assert_array_equal(scene.robot.base[:3, 3], [0.1, 0.2, 0.3])
    assert scene.robot.allowed_collision_pairs == (("link_1", "link_3"), ("link_5", "link_7"))
    assert scene.robot.self_collision is False
    assert scene.task is not None and scene.task.path is not None
    line = scene.task.path.build()
    assert isinstance(line, LinePath)
    assert abs(line.length - 0.2) < 1e-15
    assert scene.task.start_psi == math.pi
    p = scene.planner
    assert (p.max_dpsi_ds, p.s_resolution, p.seed, p.algorithm, p.time_limit) == (
        5.0,
        0.002,
        7,
        "PRM",
        10.0,
    )
    assert isinstance(p.seed, int)
    assert (scene.limits.control_rate, scene.limits.velocity_scale) == (250.0, 0.5)


def test_all_path_types_parse(tmp_path: Path) -> None:
    circle = """
    task:
      path: {type: circle, center: [0.5, 0, 0.4], normal: [1, 0, 0], radius: 0.1,
             angles: [0, 3.0], orientation: {quat: [1, 0, 0, 0]}}
    """
    c = load_scene(write(tmp_path, circle)).task
    assert c is not None and c.path is not None
    cp = c.path.build()
    assert isinstance(cp, CirclePath)
    assert cp.angles == (0.0, 3.0) and cp.radius == 0.1
    np.testing.assert_allclose(cp.orientation, quat_to_matrix([1, 0, 0, 0]), atol=1e-15)
    wp = """
    task:
      path:
        type: waypoints
        poses:
          - {xyz: [0.5, 0, 0.5]}
          - {xyz: [0.5, 0.1, 0.5], rpy: [0, 0, 0.2]}
          - {xyz: [0.6, 0.1, 0.5]}
    """
    w = load_scene(write(tmp_path, wp)).task
    assert w is not None and w.path is not None
    path = w.path.build()
    assert isinstance(path, WaypointsPath) and path.poses.shape == (3, 4, 4)
    assert abs(path.length - 0.2) < 1e-15


def test_obstacle_geometry_dimensions(tmp_path: Path) -> None:
    write_mesh(tmp_path, (0.2, 0.3, 0.4))
    text = """
    obstacles:
      - {name: b, type: box, size: [1.0, 0.8, 0.04], pose: {xyz: [0.6, 0, -0.02]}}
      - {name: c, type: cylinder, radius: 0.05, length: 0.8, pose: {xyz: [0.4, -0.3, 0.4]}}
      - {name: s, type: sphere, radius: 0.08, pose: {xyz: [0.5, 0.3, 0.6]}}
      - {name: k, type: capsule, radius: 0.03, length: 0.5, pose: {rpy: [1.5707963267948966, 0, 0]}}
      - {name: m, type: mesh, file: meshes/bin.stl, scale: [2, 1, 0.5], pose: {xyz: [1, 1, 1]}}
      - {name: m1, type: mesh, file: meshes/bin.stl, scale: 3}
    """
    scene = load_scene(write(tmp_path, text))
    b, c, s, k, m, m1 = scene.obstacles
    assert isinstance(b.geometry(), coal.Box)
    np.testing.assert_allclose(b.geometry().halfSide, [0.5, 0.4, 0.02])
    assert abs(distance(b, [0.6, 0.0, 0.5]) - 0.5) < 1e-6  # top face at z = 0
    assert abs(distance(b, [1.6, 0.0, -0.02]) - 0.5) < 1e-6  # side face at x = 1.1
    assert isinstance(c.geometry(), coal.Cylinder)
    assert abs(distance(c, [0.4, -0.3, 1.0]) - 0.2) < 1e-6  # along local z: top at 0.8
    assert abs(distance(c, [0.6, -0.3, 0.4]) - 0.15) < 1e-6
    assert isinstance(s.geometry(), coal.Sphere)
    assert abs(distance(s, [0.5, 0.3, 1.0]) - 0.32) < 1e-6
    assert isinstance(k.geometry(), coal.Capsule)
    # capsule axis rotated from z to -y; cylinder part 0.5 long, so it reaches 0.25 + 0.03
    assert abs(distance(k, [0.0, -1.0, 0.0]) - (1.0 - 0.28)) < 1e-6
    assert abs(distance(k, [0.0, 0.0, 1.0]) - 0.97) < 1e-6
    geo = m.geometry()
    assert isinstance(geo, coal.BVHModelOBBRSS) and geo.num_tris == 12
    np.testing.assert_allclose(np.ptp(m.vertices, axis=0), [0.4, 0.3, 0.2], atol=1e-12)
    assert abs(distance(m, [1.0, 1.0, 2.0]) - 0.9) < 1e-6  # half height 0.1 after scaling
    assert abs(distance(m, [2.0, 1.0, 1.0]) - 0.8) < 1e-6  # half width 0.2
    np.testing.assert_allclose(np.ptp(m1.vertices, axis=0), [0.6, 0.9, 1.2], atol=1e-12)
    tf = b.coal_transform()
    np.testing.assert_allclose(tf.getTranslation(), [0.6, 0, -0.02])
    np.testing.assert_allclose(tf.getRotation(), np.eye(3))


def test_frozen(tmp_path: Path) -> None:
    scene = load_scene(write(tmp_path, MINIMAL))
    with pytest.raises(dataclasses.FrozenInstanceError):
        scene.robot = None  # type: ignore[misc,assignment]
    with pytest.raises(dataclasses.FrozenInstanceError):
        scene.planner.seed = 3  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        scene.robot.base[0, 0] = 2.0


ERROR_CASES = [
    # (yaml, field, message pattern)
    ("robot: {urdf: iiwa14, tpi: x}", "robot.tpi", "unknown key (expected one of: urdf, tip,"),
    ("robbot: {}", "robbot", "unknown key (expected one of: robot, obstacles, task,"),
    ("robot: {margin: -0.1}", "robot.margin", "must be >= 0, got -0.1"),
    ("robot: {margin: abc}", "robot.margin", "expected a number, got 'abc'"),
    ("robot: {margin: true}", "robot.margin", "expected a number, got true"),
    ("robot: {margin: .nan}", "robot.margin", "must be finite, got nan"),
    ("robot: {margin: .inf}", "robot.margin", "must be finite, got inf"),
    ("robot: {urdf: models/arm.urdf}", "robot.urdf", "file not found: "),
    ("robot: {urdf: 3}", "robot.urdf", "expected a non-empty string, got 3"),
    ("robot: {base: {xyz: [0, 0]}}", "robot.base.xyz", "expected a list of 3 numbers, got 2 items"),
    ("robot: {base: {xyz: [0, 0, x]}}", "robot.base.xyz[2]", "expected a number, got 'x'"),
    ("robot: {base: {rpy: [0, 0, 0], quat: [0, 0, 0, 1]}}", "robot.base", "either rpy or quat"),
    ("robot: {base: {quat: [0, 0, 0, 0]}}", "robot.base.quat", "quaternion has zero norm"),
    ("robot: {base: {xzy: [0, 0, 0]}}", "robot.base.xzy", "unknown key (expected one of: xyz,"),
    ("robot: {base: [0, 0, 0]}", "robot.base", "expected a mapping, got [0, 0, 0]"),
    ("robot: {self_collision: 1}", "robot.self_collision", "expected true or false, got 1"),
    (
        "robot: {allowed_collision_pairs: [[a, b, c]]}",
        "robot.allowed_collision_pairs[0]",
        "expected a list of 2 link names, got 3 items",
    ),
    (
        "robot: {allowed_collision_pairs: [[a, a]]}",
        "robot.allowed_collision_pairs[0]",
        "paired with itself",
    ),
    ("obstacles: {name: a}", "obstacles", "expected a list of obstacles, got a mapping"),
    ("obstacles: [{type: sphere, radius: 0.1}]", "obstacles[0].name", "required key is missing"),
    ("obstacles: [{name: a, radius: 0.1}]", "obstacles[0].type", "required key is missing"),
    ("obstacles: [{name: a, type: cone}]", "obstacles[0].type", "unknown obstacle type 'cone'"),
    (
        "obstacles: [{name: a, type: sphere, radius: 0.1}, {name: b, type: box, size: [1, 1, 1]},"
        " {name: c, type: sphere, radius: -0.1}]",
        "obstacles[2].radius",
        "must be >= 1e-06, got -0.1",
    ),
    (
        "obstacles: [{name: a, type: sphere, radius: 0.1, size: [1, 1, 1]}]",
        "obstacles[0].size",
        "unknown key (expected one of: name, type, pose, radius)",
    ),
    ("obstacles: [{name: a, type: cylinder, radius: 0.1}]", "obstacles[0].length", "required"),
    ("obstacles: [{name: a, type: box, size: [1, 0, 1]}]", "obstacles[0].size[1]", ">= 1e-06"),
    ("obstacles: [{name: a, type: box, size: [1, 1]}]", "obstacles[0].size", "got 2 items"),
    (
        "obstacles: [{name: a, type: capsule, radius: 0.1, length: 0}]",
        "obstacles[0].length",
        ">= 1e",
    ),
    ("obstacles: [{name: a, type: mesh, file: nope.stl}]", "obstacles[0].file", "file not found"),
    (
        "obstacles: [{name: a, type: sphere, radius: 1}, {name: a, type: sphere, radius: 2}]",
        "obstacles[1].name",
        "duplicate obstacle name 'a' (also obstacles[0])",
    ),
    ("task: {}", "task", "exactly one of 'path'"),
    (
        "task: {goal: {}, path: {type: line, from: {}, to: {xyz: [1, 0, 0]}}}",
        "task",
        "not both",
    ),
    ("task: {goal: {}, gc: [1, 1]}", "task.gc", "expected a list of 3 signs"),
    ("task: {goal: {}, gc: [1, 0, 1]}", "task.gc[1]", "must be 1 or -1, got 0"),
    ("task: {goal: {}, gc: [1, true, 1]}", "task.gc[1]", "expected a number, got true"),
    ("task: {goal: {}, start_psi: 4}", "task.start_psi", r"must be in [-pi, pi], got 4"),
    ("task: {goal: {}, gcc: [1, 1, 1]}", "task.gcc", "unknown key"),
    (
        "task: {path: {tpye: ellipse, center: [0, 0, 0]}}",
        "task.path.tpye",
        "unknown key (expected one of: type, from, to, center,",
    ),
    ("task: {path: {type: spiral}}", "task.path.type", "unknown path type 'spiral'"),
    (
        "task: {path: {type: ellipse, center: [0, 0, 0], axes: [[1, 0, 0]]}}",
        "task.path.axes",
        "expected two 3-vectors [u, v], got 1 item",
    ),
    (
        "task: {path: {type: ellipse, center: [0, 0, 0], axes: [[1, 0, 0], [0, 1]]}}",
        "task.path.axes[1]",
        "expected a list of 3 numbers, got 2 items",
    ),
    (
        "task: {path: {type: ellipse, center: [0, 0, 0], axes: [[1, 0, 0], [-2, 0, 0]]}}",
        "task.path.axes",
        "must not be parallel",
    ),
    (
        "task: {path: {type: ellipse, center: [0, 0, 0], axes: [[1, 0, 0], [0, 1, 0]],"
        " angles: [1, 1]}}",
        "task.path.angles",
        "must differ",
    ),
    (
        "task: {path: {type: ellipse, center: [0, 0, 0], axes: [[1, 0, 0], [0, 1, 0]],"
        " orientation: {xyz: [0, 0, 0]}}}",
        "task.path.orientation.xyz",
        "unknown key (expected one of: rpy, quat)",
    ),
    (
        "task: {path: {type: circle, center: [0, 0, 0], normal: [0, 0, 1], radius: 0}}",
        "task.path.radius",
        "must be > 0, got 0",
    ),
    (
        "task: {path: {type: circle, center: [0, 0, 0], normal: [0, 0, 0], radius: 1}}",
        "task.path.normal",
        "must be nonzero",
    ),
    ("task: {path: {type: circle, center: [0, 0, 0], radius: 1}}", "task.path.normal", "required"),
    ("task: {path: {type: waypoints, poses: [{}]}}", "task.path.poses", "at least 2 poses"),
    (
        "task: {path: {type: waypoints, poses: [{}, {xyz: [1, 0, 0]}, {xyz: [1, 0, 0]}]}}",
        "task.path.poses[2]",
        "same pose as poses[1]",
    ),
    (
        "task: {path: {type: line, from: {xyz: [1, 0, 0]}, to: {xyz: [1, 0, 0]}}}",
        "task.path.to",
        "must differ from 'from'",
    ),
    ("planner: {time_limit: 0}", "planner.time_limit", "must be > 0, got 0"),
    ("planner: {algorithm: RRTConect}", "planner.algorithm", "unknown planner 'RRTConect'"),
    ("planner: {seed: 1.5}", "planner.seed", "expected an integer, got 1.5"),
    ("planner: {seed: -1}", "planner.seed", "must be >= 0, got -1"),
    ("planner: {max_dpsi_ds: 0}", "planner.max_dpsi_ds", "must be > 0"),
    ("planner: {s_resolution: 2}", "planner.s_resolution", "must be <= 1, got 2"),
    ("limits: {velocity_scale: 1.5}", "limits.velocity_scale", "must be <= 1, got 1.5"),
    ("limits: {velocity_scale: 0}", "limits.velocity_scale", "must be >= 0.001, got 0"),
    ("limits: {acceleration: [1, 2, 3]}", "limits.acceleration", "expected a list of 7 numbers"),
    (
        "limits: {acceleration: [1, 2, 3, 4, 5, 6, -7]}",
        "limits.acceleration[6]",
        "must be >= 0.001, got -7",
    ),
    ("limits: {control_rate: 0}", "limits.control_rate", "must be >= 1"),
    # bounds on values that would allocate or compute without limit (the bound is named)
    ("planner: {time_limit: 1e300}", "planner.time_limit", "must be <= 3600, got 1e+300"),
    ("planner: {s_resolution: 1e-12}", "planner.s_resolution", "must be >= 0.0001, got 1e-12"),
    ("planner: {seed: 4294967296}", "planner.seed", "must be <= 4294967295"),
    ("planner: {max_dpsi_ds: 1e9}", "planner.max_dpsi_ds", "must be <= 10000"),
    ("limits: {velocity_scale: 1e-9}", "limits.velocity_scale", "must be >= 0.001, got 1e-09"),
    ("limits: {control_rate: 1e9}", "limits.control_rate", "must be <= 10000, got 1e+09"),
    (
        "limits: {acceleration: [1, 2, 3, 4, 5, 6, 1e6]}",
        "limits.acceleration[6]",
        "must be <= 1000, got 1e+06",
    ),
    ("robot: {margin: 5}", "robot.margin", "must be <= 1, got 5"),
    ("robot: {base: {xyz: [0, 2e4, 0]}}", "robot.base.xyz[1]", "must be <= 10000, got 20000"),
    (
        "obstacles: [{name: a, type: sphere, radius: 1, pose: {xyz: [-1e300, 0, 0]}}]",
        "obstacles[0].pose.xyz[0]",
        "must be >= -10000, got -1e+300",
    ),
    ("obstacles: [{name: a, type: sphere, radius: 1e5}]", "obstacles[0].radius", "<= 10000"),
    (
        "obstacles: [{name: a, type: box, size: [1, 1e300, 1]}]",
        "obstacles[0].size[1]",
        "must be <= 10000",
    ),
    # YAML 1.1 forms are text in a scene (YAML 1.2 core schema), so refused as numbers
    ("limits: {control_rate: 1:30}", "limits.control_rate", "expected a number, got '1:30'"),
    ("planner: {time_limit: 1_000}", "planner.time_limit", "expected a number, got '1_000'"),
    ("planner: {seed: yes}", "planner.seed", "expected an integer, got 'yes'"),
    ("robot: {self_collision: on}", "robot.self_collision", "expected true or false, got 'on'"),
    # path parameters that overflow or lose all precision
    (
        "task: {path: {type: ellipse, center: [0.5, 0, 0.5], axes: [[0.1, 0, 0], [0, 0.1, 0]], "
        "angles: [0, 1e308]}}",
        "task.path.angles",
        "must be within +-1000",
    ),
    (
        "task: {path: {type: circle, center: [0.5, 0, 0.5], normal: [0, 0, 1], radius: 0.1, "
        "angles: [0, 20]}}",
        "task.path.angles",
        "must span at most 4 pi (two turns), got 20 rad",
    ),
    (
        "task: {path: {type: ellipse, center: [1e5, 0, 0.5], axes: [[0.1, 0, 0], [0, 0.1, 0]]}}",
        "task.path.center",
        "must be within +-10000",
    ),
    (
        "task: {path: {type: line, from: {xyz: [0, 0, 2e4]}, to: {xyz: [0, 0, 1]}}}",
        "task.path.from.xyz[2]",
        "must be <= 10000",
    ),
]


@pytest.mark.parametrize(("text", "field", "message"), ERROR_CASES)
def test_errors_name_the_field(tmp_path: Path, text: str, field: str, message: str) -> None:
    with pytest.raises(SceneError, match=re.escape(message)) as info:
        load_scene(write(tmp_path, text + "\n"))
    assert info.value.field == field
    assert str(info.value).startswith(f"{field}: ")
    assert "\n" not in str(info.value)
    assert info.value.exit_code == 2


def test_missing_urdf_names_absolute_path(tmp_path: Path) -> None:
    with pytest.raises(SceneError) as info:
        load_scene(write(tmp_path, "robot: {urdf: models/arm.urdf}\n"))
    assert str(tmp_path.resolve() / "models" / "arm.urdf") in str(info.value)


def test_urdf_path_resolution(tmp_path: Path) -> None:
    (tmp_path / "models").mkdir()
    urdf = tmp_path / "models" / "arm.urdf"
    urdf.write_text("<robot name='x'/>")
    sub = tmp_path / "scenes"
    sub.mkdir()
    scene = load_scene(write(sub, "robot: {urdf: ../models/arm.urdf}\n"))
    assert scene.robot.urdf == urdf.resolve() and not scene.robot.is_packaged
    scene = load_scene(write(tmp_path, "robot: {urdf: models/arm.urdf}\n"))
    assert scene.robot.urdf == urdf.resolve()
    (tmp_path / "plain.urdf").write_text("<robot name='y'/>")
    scene = load_scene(write(tmp_path, "robot: {urdf: plain.urdf}\n"))  # ends in .urdf: a path
    assert scene.robot.urdf == (tmp_path / "plain.urdf").resolve()
    scene = load_scene(write(tmp_path, "robot: {urdf: my_arm}\n"))  # a name, kept as given
    assert scene.robot.urdf == "my_arm" and scene.robot.is_packaged


def test_file_level_errors(tmp_path: Path) -> None:
    with pytest.raises(SceneError, match=r"scene file not found: .*nope\.yaml"):
        load_scene(tmp_path / "nope.yaml")
    with pytest.raises(SceneError, match="empty scene file"):
        load_scene(write(tmp_path, "# only a comment\n"))
    with pytest.raises(SceneError, match="top level of a scene must be a mapping, got"):
        load_scene(write(tmp_path, "- 1\n- 2\n"))
    bad = "robot:\n  urdf: iiwa14\n  margin: [0.1\ntask: {goal: {}}\n"
    with pytest.raises(SceneError, match=r"YAML syntax error at line 4") as info:
        load_scene(write(tmp_path, bad))
    assert "\n" not in str(info.value)
    with pytest.raises(SceneError, match=r"line 3.*duplicate key 'margin'"):
        load_scene(write(tmp_path, "robot:\n  margin: 0.1\n  margin: 0.2\n"))
    with pytest.raises(SceneError, match="top level of a scene must be a mapping"):
        parse_scene([1, 2], tmp_path)


def test_scientific_notation_is_a_number(tmp_path: Path) -> None:
    scene = load_scene(write(tmp_path, "robot: {margin: 1e-3}\nplanner: {time_limit: 2.5E1}\n"))
    assert scene.robot.margin == 1e-3 and scene.planner.time_limit == 25.0


def test_known_planners_exist_in_ompl() -> None:
    import ompl.geometric as og

    from planner.planning.search.psi_search import SUPPORTED_ALGORITHMS

    candidates = set(SUPPORTED_ALGORITHMS)
    assert "RRTConnect" in KNOWN_PLANNERS
    assert set(KNOWN_PLANNERS) <= candidates
    for name in candidates:
        assert (name in KNOWN_PLANNERS) == hasattr(og, name)


def test_parse_scene_from_python_objects(tmp_path: Path) -> None:
    data = {
        "robot": {"margin": np.float64(0.01), "base": {"xyz": np.array([0.0, 0.0, 0.1])}},
        "task": {"goal": {"xyz": (0.5, 0.0, 0.5), "rpy": (math.pi, 0.0, 0.0)}, "gc": (1, -1, 1)},
    }
    scene = parse_scene(data, tmp_path)
    assert scene.robot.margin == 0.01
    assert scene.task is not None and scene.task.gc == (1, -1, 1)
    with pytest.raises(SceneError) as info:
        parse_scene({"robot": {"margin": np.bool_(True)}}, tmp_path)
    assert info.value.field == "robot.margin"


def test_packaged_scenes_and_data_path(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    names = packaged_scenes()
    assert isinstance(names, tuple) and list(names) == sorted(names)
    assert {"default", "tabletop", "shelf", "mesh_bin", "paper_fig27"} <= set(names)
    for name in names:  # every shipped scene must be valid
        assert isinstance(load_scene(packaged_scene_path(name)), Scene)
    with pytest.raises(SceneError, match="unknown packaged scene 'no_such_scene' \\(available:"):
        packaged_scene_path("no_such_scene")
    with pytest.raises(SceneError, match="unknown packaged scene"):
        packaged_scene_path("../pyproject")
    assert pdata.data_path("configs").is_dir()
    with pytest.raises(PlannerError, match=r"packaged data not found: nope/x\.txt"):
        pdata.data_path("nope", "x.txt")
    # wheel layout (planner/_data) wins over the checkout layout
    wheel, checkout = tmp_path / "wheel", tmp_path / "checkout"
    for root in (wheel, checkout):
        (root / "configs" / "scenes").mkdir(parents=True)
    write(wheel / "configs" / "scenes", MINIMAL, "w.yaml")
    write(checkout / "configs" / "scenes", MINIMAL, "c.yaml")
    monkeypatch.setattr(pdata, "DATA_ROOTS", (wheel, checkout))
    assert pdata.data_path("configs", "scenes") == wheel / "configs" / "scenes"
    assert packaged_scenes() == ("w",)
    assert packaged_scene_path("w.yaml") == wheel / "configs" / "scenes" / "w.yaml"
    monkeypatch.setattr(pdata, "DATA_ROOTS", (tmp_path / "missing", checkout))
    assert packaged_scenes() == ("c",)
    assert packaged_scene_path("c") == checkout / "configs" / "scenes" / "c.yaml"


def test_reading_a_scene_imports_no_ompl_coal_pinocchio_or_matplotlib() -> None:
    import subprocess
    import sys

    code = (
        "import sys\n"
        "import planner.app.scene as sc\n"
        "sc.load_scene(sc.packaged_scene_path('default'))\n"
        "heavy = ('ompl', 'coal', 'pinocchio', 'matplotlib')\n"
        "print(sorted(m for m in heavy if m in sys.modules))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    )
    assert out.stdout.strip() == "[]", out.stdout
