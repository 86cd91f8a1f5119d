"""planner.planning.motion.reach: the reach goal from the exact feasible arm-angle sets."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from planner.app.pipeline import robot_for_scene
from planner.app.scene import load_scene, parse_scene
from planner.core.poses import pose_error, pose_from_xyz_rpy
from planner.errors import InputError, NoPlanError
from planner.planning.motion.joint_motion import JointSpaceChecker
from planner.planning.motion.reach import gc_order, reach_goal
from planner.robot.ik import GC
from planner.robot.model import Robot
from planner.sets.collision import CollisionModel
from planner.sets.feasible import feasible_set

REPO = Path(__file__).resolve().parents[3]
PI = math.pi
DOWN = [PI, 0.0, 0.0]
FORWARD = [0.0, PI / 2, 0.0]
FLOOR = {"name": "floor", "type": "box", "size": [2.0, 2.0, 0.04], "pose": {"xyz": [0, 0, -0.05]}}
WALL = {"name": "wall", "type": "box", "size": [0.5, 0.04, 0.5], "pose": {"xyz": [0.5, 0, 0.3]}}
POSE_A = pose_from_xyz_rpy([0.45, -0.3, 0.4], DOWN)
POSE_B = pose_from_xyz_rpy([0.45, 0.3, 0.4], DOWN)


@pytest.fixture(scope="module")
def walled() -> tuple[Robot, CollisionModel]:
    robot = {"urdf": "iiwa14", "tip": "iiwa_link_ee", "margin": 0.02}
    scene = parse_scene({"robot": robot, "obstacles": [FLOOR, WALL]}, REPO)
    r = robot_for_scene(scene)
    return r, CollisionModel.from_scene(scene, r)


@pytest.fixture(scope="module")
def shelf() -> tuple[Robot, CollisionModel]:
    scene = load_scene(REPO / "configs" / "scenes" / "shelf.yaml")
    robot = robot_for_scene(scene)
    return robot, CollisionModel.from_scene(scene, robot)


def test_reach_goal_is_feasible_and_prefers_the_start(
    walled: tuple[Robot, CollisionModel],
) -> None:
    robot, cm = walled
    q_start = np.asarray(robot.ik(POSE_A, 0.3, (1, -1, 1)), dtype=float)
    chk = JointSpaceChecker(robot, cm)
    g = reach_goal(robot, cm, POSE_B, q_start=q_start)
    assert g.gc == GC(1, -1, 1)  # the start's configuration is tried first
    assert gc_order(robot, q_start)[0] == GC(1, -1, 1) and len(gc_order(robot, q_start)) == 8
    assert max(pose_error(robot.fk(g.q), POSE_B)) < 1e-9 and chk.valid(g.q)
    feasible = feasible_set(cm.robot, cm, POSE_B, g.gc).feasible
    assert feasible.contains(g.psi)
    psi, gc = robot.arm_angle(g.q)
    assert gc == g.gc and abs(math.remainder(psi - g.psi, 2 * PI)) < 1e-9
    # without a start: the middle of the widest arc of the first configuration with one
    g0 = reach_goal(robot, cm, POSE_B, gcs=[g.gc])
    assert g0.gc == g.gc
    assert g0.psi == pytest.approx(feasible_set(robot, cm, POSE_B, g.gc).feasible.arc_midpoint())


def test_blocked_goal_names_every_configurations_blocker(
    shelf: tuple[Robot, CollisionModel],
) -> None:
    robot, cm = shelf
    T = pose_from_xyz_rpy([0.85, -0.15, 0.52], FORWARD)  # reachable, every solution collides
    with pytest.raises(NoPlanError, match="in any of the 8 configurations tried") as info:
        reach_goal(robot, cm, T)
    msg = str(info.value)
    assert "\n" not in msg
    causes = {g: str(feasible_set(robot, cm, T, g).blocker) for g in GC.all()}
    for g, why in causes.items():  # each cause once, with its configurations if they differ
        assert msg.count(why) == 1, (why, msg)
        if len(set(causes.values())) > 1:
            assert f"{why} for gc " in msg and str(tuple(g)) in msg, (g, msg)
    assert info.value.reason and info.value.pose is not None


def test_bad_input(walled: tuple[Robot, CollisionModel]) -> None:
    robot, cm = walled
    with pytest.raises(InputError, match="q_start"):
        reach_goal(robot, cm, POSE_B, q_start=[0.0] * 6)
    with pytest.raises(InputError, match="gcs"):
        reach_goal(robot, cm, POSE_B, gcs=[])


@pytest.mark.parametrize("psi_start", [0.3, -0.4])
def test_reach_goal_keeps_the_starts_arm_angle(
    walled: tuple[Robot, CollisionModel], psi_start: float
) -> None:
    """Test gap: not only the start's GC, its arm angle too: where the start's Ψ lies in the
    middle half of an arc of the goal's feasible set (checked here from the intervals), the goal
    has exactly that Ψ (its q's arm angle, by the robot's own arm_angle), not an arc's middle."""
    robot, cm = walled
    gc = GC(1, -1, 1)
    q_start = np.asarray(robot.ik(POSE_A, psi_start, gc), dtype=float)
    assert abs(robot.arm_angle(q_start)[0] - psi_start) < 1e-9
    arcs = feasible_set(robot, cm, POSE_B, gc).feasible.intervals
    assert any(lo + 0.25 * (hi - lo) < psi_start < hi - 0.25 * (hi - lo) for lo, hi in arcs)
    g = reach_goal(robot, cm, POSE_B, q_start=q_start)
    assert g.gc == gc and abs(g.psi - psi_start) < 1e-12
    psi, g_gc = robot.arm_angle(g.q)
    assert g_gc == gc and abs(psi - psi_start) < 1e-9
    assert max(pose_error(robot.fk(g.q), POSE_B)) < 1e-9
