"""SRS detection and mapping: canonical geometry from URDFs, clear errors for non-SRS arms."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from planner.errors import NotSRSError
from planner.robot.model import Robot, load_robot, packaged_urdf


def test_geometry_derived_from_urdf(iiwa: Robot, drake: Robot) -> None:
    for robot in (iiwa, drake):
        np.testing.assert_allclose(robot.geometry, (0.36, 0.42, 0.40, 0.126), atol=1e-12)
    np.testing.assert_array_equal(drake.srs.sign, [1, 1, 1, -1, 1, 1, 1])
    np.testing.assert_array_equal(iiwa.srs.sign, np.ones(7))
    np.testing.assert_allclose(drake.srs.offset, 0, atol=1e-12)


def test_panda_is_not_srs(panda_urdf: Path) -> None:
    with pytest.raises(NotSRSError) as err:
        load_robot(panda_urdf)
    msg = str(err.value)
    assert "panda_joint4" in msg and "mm" in msg and "\n" not in msg
    assert "panda_joint4" in err.value.joints
    assert err.value.miss_mm == pytest.approx(88.0, abs=0.1)


def test_not_srs_when_wrist_offset(tmp_path: Path) -> None:
    text = packaged_urdf().read_text()
    # shift joint 6 by 2 mm sideways: the wrist axes no longer meet
    text = text.replace(
        '<parent link="iiwa_link_5"/><child link="iiwa_link_6"/>\n    <origin xyz="0 0 0.4"',
        '<parent link="iiwa_link_5"/><child link="iiwa_link_6"/>\n    <origin xyz="0.002 0 0.4"',
    )
    path = tmp_path / "bent.urdf"
    path.write_text(text)
    with pytest.raises(NotSRSError, match=r"iiwa_joint_6.*2\.0 mm"):
        load_robot(path)


def test_not_srs_when_shoulder_axes_parallel(tmp_path: Path) -> None:
    text = packaged_urdf().read_text()
    # joint 2 turned about z instead of the horizontal axis: parallel to joint 1, no shoulder
    text = text.replace(
        '<origin xyz="0 0 0.36" rpy="-1.5707963267948966 0 0"/>',
        '<origin xyz="0 0 0.36" rpy="0 0 0"/>',
    )
    path = tmp_path / "flat.urdf"
    path.write_text(text)
    with pytest.raises(NotSRSError) as err:
        load_robot(path)
    msg = str(err.value)
    assert "iiwa_joint_1 and iiwa_joint_2 are parallel (shoulder)" in msg
    assert "perpendicular" not in msg  # parallel says it all: each reason once
    assert {"iiwa_joint_1", "iiwa_joint_2"} <= set(err.value.joints)
