"""Tests for sets.collision.pairs: which self pairs are checked (adjacent, touching, overrides)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from planner.app.scene import load_scene
from planner.errors import InputError, SceneError
from planner.robot.model import Robot, load_robot
from planner.sets.collision import CollisionModel, always_touching_pairs

from .helpers import variant_urdf


def test_adjacent_links_never_checked(iiwa: Robot, drake_robot: Robot) -> None:
    for robot in (iiwa, drake_robot):
        m = CollisionModel(robot)
        joints = [g.joint for g in m.geometries]
        selfp = [p for p in m.pairs if p.kind == "self"]
        assert selfp
        assert all(abs(joints[p.a] - joints[p.b]) > 1 for p in selfp)
        # all non-adjacent link pairs of the iiwa are checked (none always touches)
        checked = {(joints[p.a], joints[p.b]) for p in selfp}
        expect = {(i, j) for i in range(8) for j in range(i + 2, 8)}
        assert checked == expect


def test_always_touching_pair_is_excluded(tmp_path: Path) -> None:
    # a 0.3 m ball at the shoulder (link 2) always overlaps the base cylinder (link 0)
    path = variant_urdf(tmp_path, '<sphere radius="0.085"/>', '<sphere radius="0.3"/>')
    robot = load_robot(path)
    touching = always_touching_pairs(robot, n_samples=300, seed=1)
    assert ("iiwa_link_0", "iiwa_link_2") in touching
    m = CollisionModel(robot, n_self_samples=300, seed=1)
    joints = [g.joint for g in m.geometries]
    assert not any({joints[p.a], joints[p.b]} == {0, 2} for p in m.pairs if p.kind == "self")
    assert ("iiwa_link_0", "iiwa_link_2") in m.skipped_link_pairs
    # an explicit (empty) override replaces the automatic choice: the pair is checked again
    m2 = CollisionModel(robot, allowed_collision_pairs=[])
    assert any({joints[p.a], joints[p.b]} == {0, 2} for p in m2.pairs if p.kind == "self")
    assert np.all(m2.clearance_q(np.zeros((3, 7))).self_distance < 0)


def test_override_and_disable(iiwa: Robot, tmp_path: Path) -> None:
    m = CollisionModel(iiwa, allowed_collision_pairs=[["iiwa_link_3", "iiwa_link_5"]])
    joints = [g.joint for g in m.geometries]
    links = {(joints[p.a], joints[p.b]) for p in m.pairs if p.kind == "self"}
    assert (3, 5) not in links and (3, 6) in links
    assert not [p for p in CollisionModel(iiwa, self_collision=False).pairs if p.kind == "self"]
    with pytest.raises(InputError, match=r"allowed_collision_pairs\[0\]: unknown link 'nope'"):
        CollisionModel(iiwa, allowed_collision_pairs=[["nope", "iiwa_link_3"]])
    # the same through a scene file
    text = (
        "robot:\n  urdf: iiwa14\n  allowed_collision_pairs: [[iiwa_link_0, iiwa_link_7]]\n"
        "obstacles:\n  - {name: ball, type: sphere, radius: 0.1, pose: {xyz: [0.5, 0, 0.5]}}\n"
    )
    (tmp_path / "s.yaml").write_text(text)
    ms = CollisionModel.from_scene(load_scene(tmp_path / "s.yaml"), iiwa)
    links = {(joints[p.a], joints[p.b]) for p in ms.pairs if p.kind == "self"}
    assert (0, 7) not in links and (0, 6) in links
    assert ms.skipped_link_pairs == (("iiwa_link_0", "iiwa_link_7"),)
    (tmp_path / "s.yaml").write_text(text.replace("iiwa_link_7]]", "iiwa_link_9]]"))
    with pytest.raises(SceneError, match=r"robot\.allowed_collision_pairs\[0\]: unknown link"):
        CollisionModel.from_scene(load_scene(tmp_path / "s.yaml"), iiwa)
    no_self = text.replace(
        "allowed_collision_pairs: [[iiwa_link_0, iiwa_link_7]]", "self_collision: false"
    )
    (tmp_path / "s.yaml").write_text(no_self)
    ms = CollisionModel.from_scene(load_scene(tmp_path / "s.yaml"), iiwa)
    assert all(p.kind == "obstacle" for p in ms.pairs)
    # 10 geometries x 1 obstacle, less the 3 shapes that never move (base link, link 1's
    # cylinder about joint 1, the shoulder sphere): checked once, not pairs
    assert len(ms.static) == 3 and len(ms.pairs) == 10 - 3
