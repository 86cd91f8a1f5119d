"""Scenes shared by the tests of the benchmark baselines (a free floor, a wall, the shelf).

Not a conftest.py: tests import ``conftest`` by name (tests/conftest.py), a second one would
shadow it. The models are built once per session (functools.cache).
"""

from __future__ import annotations

import functools
import math
from pathlib import Path

import numpy as np
from bench.results import JointPath

from planner.app.scene import Scene, load_scene, parse_scene
from planner.core.poses import pose_error, pose_from_xyz_rpy
from planner.planning.motion.joint_motion import JointSpaceChecker
from planner.planning.paths.spec import LinePath
from planner.robot.model import Robot
from planner.sets.collision import CollisionModel

REPO = Path(__file__).resolve().parents[2]
PI = math.pi
DOWN = [PI, 0.0, 0.0]
FORWARD = [0.0, PI / 2, 0.0]
FLOOR = {"name": "floor", "type": "box", "size": [2.0, 2.0, 0.04], "pose": {"xyz": [0, 0, -0.05]}}
#: A wall across the straight joint-space motion between POSE_A and POSE_B (both clear of it).
WALL = {"name": "wall", "type": "box", "size": [0.5, 0.04, 0.5], "pose": {"xyz": [0.5, 0, 0.3]}}
POSE_A = pose_from_xyz_rpy([0.45, -0.3, 0.4], DOWN)
POSE_B = pose_from_xyz_rpy([0.45, 0.3, 0.4], DOWN)


def scene_with(obstacles: list[dict[str, object]], margin: float = 0.02) -> Scene:
    """The iiwa 14 among `obstacles`, obstacle margin `margin` [m]."""
    data = {
        "robot": {"urdf": "iiwa14", "tip": "iiwa_link_ee", "margin": margin},
        "obstacles": obstacles,
    }
    return parse_scene(data, REPO)


def ik_q(robot: Robot, T: np.ndarray, psi: float = 0.0) -> np.ndarray:
    """Joint vector of pose T at arm angle psi [rad], configuration (1, 1, 1)."""
    return np.asarray(robot.ik(T, psi, (1, 1, 1)), dtype=float)


@functools.cache
def free() -> tuple[Robot, CollisionModel]:
    """The robot and the collision model of the floor scene."""
    from planner.app.pipeline import robot_for_scene

    scene = scene_with([FLOOR])
    robot = robot_for_scene(scene)
    return robot, CollisionModel.from_scene(scene, robot)


@functools.cache
def walled() -> CollisionModel:
    """The collision model of the floor and the wall (robot: `free()`'s)."""
    return CollisionModel.from_scene(scene_with([FLOOR, WALL]), free()[0])


@functools.cache
def shelf() -> tuple[Robot, CollisionModel]:
    """The robot and the collision model of the packaged shelf scene."""
    from planner.app.pipeline import robot_for_scene

    scene = load_scene(REPO / "configs" / "scenes" / "shelf.yaml")
    robot = robot_for_scene(scene)
    return robot, CollisionModel.from_scene(scene, robot)


def check_path_result(
    robot: Robot, chk: JointSpaceChecker, path: LinePath, jp: JointPath, max_step: float
) -> None:
    """The tool is on the path at every waypoint, joint steps are bounded, waypoints valid."""
    s, q = jp.s, jp.q
    assert s.shape == (q.shape[0],) and s[0] == 0.0 and s[-1] == 1.0
    T = path.pose(s)
    for k in range(q.shape[0]):  # the tool is on the path at every waypoint
        assert max(pose_error(robot.fk(q[k]), T[k])) < 1e-9
    assert np.all(np.max(np.abs(np.diff(q, axis=0)), axis=1) <= max_step)
    assert np.all(chk.valid_batch(q))
