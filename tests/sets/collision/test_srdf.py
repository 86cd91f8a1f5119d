"""Tests for sets.collision.srdf and the SRDF pair policy: packaged file, overrides, bad files."""

from __future__ import annotations

import shutil
from pathlib import Path

import make_srdf
import pytest

from planner.errors import InputError
from planner.robot.model import Robot, load_robot, packaged_urdf
from planner.sets.collision import CollisionModel, always_touching_pairs
from planner.sets.collision.srdf import read_disabled_pairs, srdf_path, srdf_text

LINKS = [f"iiwa_link_{j}" for j in range(8)]


def self_joint_pairs(m: CollisionModel) -> set[tuple[int, int]]:
    joints = [g.joint for g in m.geometries]
    return {(joints[p.a], joints[p.b]) for p in m.pairs if p.kind == "self"}


def copy_robot(tmp_path: Path, srdf: str | None, name: str = "arm") -> Path:
    """The packaged URDF copied to tmp_path/NAME.urdf, with NAME.srdf beside it if given."""
    urdf = tmp_path / f"{name}.urdf"
    shutil.copy(packaged_urdf(), urdf)
    if srdf is not None:
        (tmp_path / f"{name}.srdf").write_text(srdf)
    return urdf


def test_srdf_path() -> None:
    assert srdf_path(Path("/a/arm.urdf")) == Path("/a/arm.srdf")
    assert srdf_path(Path("/a/arm.urdf.xacro")) == Path("/a/arm.srdf")
    assert srdf_path(Path("b/arm.xacro")) == Path("b/arm.srdf")


def test_packaged_srdf_equals_sampling(iiwa: Robot) -> None:
    """The shipped SRDF lists only the adjacent pairs: sampling finds none always touching."""
    entries = read_disabled_pairs(srdf_path(iiwa.urdf_path))
    assert [(e.link1, e.link2, e.reason) for e in entries] == [
        (LINKS[j], LINKS[j + 1], "Adjacent") for j in range(7)
    ]
    sampled = always_touching_pairs(iiwa)
    assert sampled == ()
    with_srdf = CollisionModel(iiwa)
    from_sampling = CollisionModel(iiwa, allowed_collision_pairs=sampled)
    assert with_srdf.pairs == from_sampling.pairs
    assert with_srdf.skipped_link_pairs == from_sampling.skipped_link_pairs == ()


def test_packaged_srdf_is_what_make_srdf_writes(tmp_path: Path) -> None:
    out = tmp_path / "iiwa14.srdf"
    assert make_srdf.main([str(packaged_urdf()), str(out)]) == 0
    assert out.read_text() == srdf_path(packaged_urdf()).read_text()
    assert make_srdf.main([str(tmp_path / "missing.urdf")]) == 2


def test_srdf_beside_urdf_disables_exactly_the_listed_pairs(tmp_path: Path) -> None:
    text = srdf_text(
        "arm",
        [
            ("iiwa_link_0", "iiwa_link_7", "User"),
            ("iiwa_link_5", "iiwa_link_3", "Never"),
            ("iiwa_link_1", "iiwa_link_2", "Adjacent"),
        ],
    )
    robot = load_robot(copy_robot(tmp_path, text))
    m = CollisionModel(robot)
    every = {(i, j) for i in range(8) for j in range(i + 2, 8)}
    assert self_joint_pairs(m) == every - {(0, 7), (3, 5)}
    assert m.skipped_link_pairs == (("iiwa_link_0", "iiwa_link_7"), ("iiwa_link_5", "iiwa_link_3"))
    # allowed_collision_pairs replaces the SRDF (even empty)
    assert self_joint_pairs(CollisionModel(robot, allowed_collision_pairs=[])) == every
    # without an SRDF: the sampled always-touching pairs (none for this geometry)
    plain = CollisionModel(load_robot(copy_robot(tmp_path, None, "plain")))
    assert self_joint_pairs(plain) == every and plain.skipped_link_pairs == ()


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("<robot name='a'><disable_collisions link1='x'", r"arm\.srdf: not a valid SRDF \(XML\)"),
        ("<srdf/>", r"arm\.srdf: not an SRDF: the root element is <srdf>"),
        (
            "<robot><disable_collisions link1='iiwa_link_0' link2='iiwa_link_7'/>"
            "<disable_collisions link1='iiwa_link_1' reason='Never'/></robot>",
            r"arm\.srdf: disable_collisions\[1\]: missing attribute link2",
        ),
        (
            "<robot><disable_collisions link1='iiwa_link_0' link2='hand'/></robot>",
            r"arm\.srdf: disable_collisions\[0\]: unknown link 'hand' \(links with geometry: ",
        ),
    ],
)
def test_malformed_srdf_is_a_one_line_input_error(tmp_path: Path, text: str, message: str) -> None:
    robot = load_robot(copy_robot(tmp_path, text))
    with pytest.raises(InputError, match=message) as err:
        CollisionModel(robot)
    assert "\n" not in str(err.value)
    CollisionModel(robot, self_collision=False)  # the SRDF is only read for self pairs
    CollisionModel(robot, allowed_collision_pairs=[])  # nor when an override replaces it
