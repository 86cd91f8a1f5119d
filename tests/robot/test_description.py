"""Robot descriptions as vendors ship them: xacro packages, package paths, missing meshes, quirks.

Oracles: Pinocchio's FK of the expanded URDF (the round trip), the joint values written into the
xacro by the test, and the CLI's exit code and stderr (one line, naming the joint or link).
"""

from __future__ import annotations

import io
import logging
import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from conftest import random_in_limits

from planner.app.cli import main
from planner.errors import PlannerError
from planner.robot.description import read_description
from planner.robot.model import Robot, load_robot, packaged_urdf

PKG = "lbr_test_support"
# ROS-Industrial's iiwa 14 R820 layout: all frames aligned with the base, axes z y z -y z y z.
JOINTS = [
    ("a1", "0 0 0.1575", "0 0 1", 170),
    ("a2", "0 0 0.2025", "0 1 0", 120),
    ("a3", "0 0 0.2045", "0 0 1", 170),
    ("a4", "0 0 0.2155", "0 -1 0", 120),
    ("a5", "0 0 0.1845", "0 0 1", 170),
    ("a6", "0 0 0.2155", "0 1 0", 120),
    ("a7", "0 0 0.081", "0 0 1", 175),
]
STL = """solid t
facet normal 0 0 -1
outer loop
vertex -0.04 -0.04 0
vertex 0.04 -0.04 0
vertex 0 0.04 0
endloop
endfacet
facet normal 0 0 1
outer loop
vertex -0.04 -0.04 0
vertex 0 0.04 0
vertex 0 0 0.1
endloop
endfacet
facet normal 1 0 0
outer loop
vertex 0.04 -0.04 0
vertex 0 0 0.1
vertex 0 0.04 0
endloop
endfacet
facet normal 0 -1 0
outer loop
vertex -0.04 -0.04 0
vertex 0 0 0.1
vertex 0.04 -0.04 0
endloop
endfacet
endsolid t
"""


def write_package(ws: Path, missing_mesh_link: int | None = None) -> Path:
    """A xacro macro package under ws/src; returns the top-level xacro file."""
    pkg = ws / "src" / "support_pkg"  # folder name differs from the package name
    (pkg / "urdf").mkdir(parents=True)
    (pkg / "meshes").mkdir()
    (pkg / "package.xml").write_text(
        f'<?xml version="1.0"?>\n<package format="2"><name>{PKG}</name>'
        "<version>0.0.1</version><description>test</description>"
        '<maintainer email="a@b.c">t</maintainer><license>BSD</license></package>\n'
    )
    for k in range(8):
        if k != missing_mesh_link:
            (pkg / "meshes" / f"link_{k}.stl").write_text(STL)
    joints = "\n".join(
        f'    <xacro:arm_joint n="{n}" k="{k}" xyz="{xyz}" axis="{axis}" lim="{lim}"'
        + (' vel="${radians(-135)}"' if n == "a6" else "")
        + "/>"
        for k, (n, xyz, axis, lim) in enumerate(JOINTS, start=1)
    )
    (pkg / "urdf" / "macros.xacro").write_text(
        textwrap.dedent(
            f"""\
            <?xml version="1.0"?>
            <robot xmlns:xacro="http://www.ros.org/wiki/xacro">
              <xacro:macro name="arm_link" params="prefix k">
                <link name="${{prefix}}link_${{k}}">
                  <inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01"
                    iyz="0" izz="0.01"/></inertial>
                  <collision><geometry>
                    <mesh filename="package://{PKG}/meshes/link_${{k}}.stl"/>
                  </geometry></collision>
                </link>
              </xacro:macro>
              <xacro:macro name="arm_joint" params="prefix n k xyz axis lim vel:=1.5">
                <xacro:arm_link prefix="${{prefix}}" k="${{k}}"/>
                <joint name="${{prefix}}joint_${{n}}" type="revolute">
                  <parent link="${{prefix}}link_${{k - 1}}"/><child link="${{prefix}}link_${{k}}"/>
                  <origin xyz="${{xyz}}" rpy="0 0 0"/><axis xyz="${{axis}}"/>
                  <limit lower="${{radians(-lim)}}" upper="${{radians(lim)}}" effort="100"
                    velocity="${{vel}}"/>
                </joint>
              </xacro:macro>
            </robot>
            """
        )
    )
    top = pkg / "urdf" / "lbr_test.urdf.xacro"
    calls = joints.replace("<xacro:arm_joint ", '<xacro:arm_joint prefix="${prefix}" ')
    top.write_text(
        textwrap.dedent(
            f"""\
            <?xml version="1.0"?>
            <robot name="lbr_test" xmlns:xacro="http://www.ros.org/wiki/xacro">
              <xacro:arg name="prefix" default=""/>
              <xacro:arg name="tool" default="0.045"/>
              <xacro:property name="prefix" value="$(arg prefix)"/>
              <xacro:include filename="$(find {PKG})/urdf/macros.xacro"/>
              <xacro:arm_link prefix="${{prefix}}" k="0"/>
              JOINTS_HERE
              <link name="${{prefix}}tool0"/>
              <joint name="${{prefix}}joint_a7-tool0" type="fixed">
                <parent link="${{prefix}}link_7"/><child link="${{prefix}}tool0"/>
                <origin xyz="0 0 $(arg tool)" rpy="0 0 0"/>
              </joint>
            </robot>
            """
        ).replace("  JOINTS_HERE", calls)
    )
    return top


@pytest.fixture(scope="module")
def workspace(tmp_path_factory: pytest.TempPathFactory) -> Path:
    ws = tmp_path_factory.mktemp("ws")
    write_package(ws)
    return ws


def top_of(ws: Path) -> Path:
    return ws / "src" / "support_pkg" / "urdf" / "lbr_test.urdf.xacro"


def round_trip(robot: Robot, n: int = 30, seed: int = 1) -> float:
    worst = 0.0
    for q in random_in_limits(robot, n, seed):
        T = robot.fk(q)
        psi, gc = robot.arm_angle(q)
        worst = max(worst, float(np.abs(robot.fk(robot.ik(T, psi, gc)) - T).max()))
    return worst


def test_xacro_package_loads_solves_and_keeps_its_meshes(
    workspace: Path, caplog: pytest.LogCaptureFixture
) -> None:
    with caplog.at_level(logging.WARNING, logger="planner.robot.description"):
        robot = load_robot(top_of(workspace), package_paths=[workspace / "src"])
    warnings = [r.getMessage() for r in caplog.records if r.levelno >= logging.WARNING]
    assert warnings == ["urdf: joint joint_a6: negative velocity limit -2.35619 read as 2.35619"]
    assert robot.joint_names == tuple(f"joint_a{k}" for k in range(1, 8))
    assert robot.tip_frame == "tool0"
    np.testing.assert_allclose(robot.velocity_limits[5], np.radians(135), rtol=1e-15)
    np.testing.assert_allclose(robot.upper, np.radians([170, 120, 170, 120, 170, 120, 175]))
    np.testing.assert_allclose(robot.geometry, (0.36, 0.42, 0.40, 0.126), atol=1e-12)
    assert robot.srs.sign[3] == -1.0 and robot.chain is None  # exact SRS, axis 4 reversed
    assert robot.collision_error == ""
    assert len(robot.collision_model.geometryObjects) == 8
    assert round_trip(robot) <= 1e-10


def test_round_trip_on_the_expanded_urdf_fk(workspace: Path, tmp_path: Path) -> None:
    """Independent oracle: Pinocchio's FK of the expanded text, loaded apart from the robot."""
    desc = read_description(top_of(workspace), package_paths=[workspace / "src"])
    model = pin.buildModelFromXML(desc.xml)
    data = model.createData()
    robot = load_robot(top_of(workspace), package_paths=[workspace / "src"])
    tip = model.getFrameId("tool0")
    for q in random_in_limits(robot, 20, seed=2):
        T = robot.fk(q)
        psi, gc = robot.arm_angle(q)
        qs = robot.ik(T, psi, gc)
        pin.framesForwardKinematics(model, data, qs)
        assert np.abs(data.oMf[tip].homogeneous - T).max() <= 1e-10


def test_find_through_ros_package_path_and_xacro_args(
    workspace: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(workspace / "src"))
    robot = load_robot(top_of(workspace), xacro_args={"prefix": "r_", "tool": "0.1"})
    assert robot.joint_names[0] == "r_joint_a1" and robot.tip_frame == "r_tool0"
    assert robot.geometry.d_wt == pytest.approx(0.081 + 0.1, abs=1e-12)


def test_unknown_package_is_one_clear_line(workspace: Path, tmp_path: Path) -> None:
    text = top_of(workspace).read_text().replace(f"$(find {PKG})", "$(find no_such_pkg)")
    path = tmp_path / "lost.urdf.xacro"
    path.write_text(text)
    with pytest.raises(PlannerError, match=r"cannot expand lost\.urdf\.xacro: .*no_such_pkg"):
        load_robot(path)


def cli(args: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    code = main(args, out=out, err=err)
    return code, out.getvalue(), err.getvalue()


def test_cli_takes_xacro_package_path_and_args(workspace: Path) -> None:
    T = load_robot(top_of(workspace), package_paths=[workspace / "src"]).fk(
        np.array([0.3, 0.5, -0.2, -1.0, 0.4, 0.6, 0.1])
    )
    pose = [str(v) for v in T.ravel()]
    base = ["ik", "--matrix", *pose, "--psi", "0.2", "--gc", "1", "-1", "1"]
    code, _, err = cli(
        [*base, "--urdf", str(top_of(workspace)), "--package-path", str(workspace / "src"),
         "--xacro-arg", "prefix:=l_"]
    )  # fmt: skip
    assert code == 0, err
    code, _, err = cli([*base, "--urdf", str(top_of(workspace)), "--xacro-arg", "prefix"])
    assert code == 2 and err.count("\n") == 1 and "NAME:=VALUE" in err
    code, _, err = cli([*base, "--package-path", "/no/such/dir"])
    assert code == 2 and err.count("\n") == 1 and "--package-path" in err


def test_missing_meshes_load_kinematics_and_name_the_links(tmp_path: Path) -> None:
    top = write_package(tmp_path, missing_mesh_link=3)
    robot = load_robot(top, package_paths=[tmp_path])
    assert "link_3" in robot.collision_error and "cannot be checked" in robot.collision_error
    assert "link_2" not in robot.collision_error
    assert len(robot.collision_model.geometryObjects) == 7  # the others are there
    assert round_trip(robot, n=10) <= 1e-10
    from planner.sets.collision import CollisionModel

    with pytest.raises(PlannerError, match=r"link_3.*cannot be checked"):
        CollisionModel(robot, ())


def test_planning_with_obstacles_says_which_links_it_cannot_check(tmp_path: Path) -> None:
    text = packaged_urdf().read_text()
    # a mesh for link 4, left out of the download
    text, n = re.subn(
        r'(<link name="iiwa_link_4">.*?<collision>.*?<geometry>)(.*?)(</geometry>)',
        r'\1<mesh filename="meshes/link_4.stl"/>\3',
        text,
        count=1,
        flags=re.S,
    )
    assert n == 1
    urdf = tmp_path / "iiwa_nomesh.urdf"
    urdf.write_text(text)
    scene = (Path(__file__).resolve().parents[2] / "configs/scenes/default.yaml").read_text()
    scene = scene.replace("urdf: iiwa14", f"urdf: {urdf}")
    (tmp_path / "scene.yaml").write_text(scene)
    code, _, err = cli(["plan", str(tmp_path / "scene.yaml"), "--no-plots", "--quiet"])
    assert code == 2
    lines = err.strip().splitlines()
    assert "iiwa_link_4" in lines[-1] and "cannot be checked" in lines[-1]
    assert len(lines) == 1


def quirk(tmp_path: Path, name: str, old: str, new: str) -> Path:
    src = packaged_urdf().read_text()
    start = src.index('name="iiwa_joint_6"')
    i = src.index(old, start)
    path = tmp_path / f"{name}.urdf"
    path.write_text(src[:i] + new + src[i + len(old) :])
    return path


@pytest.mark.parametrize(
    ("name", "old", "new", "expect"),
    [
        ("zero_velocity", 'velocity="2.356194490192345"', 'velocity="0"', "velocity limit '0'"),
        ("nan_velocity", 'velocity="2.356194490192345"', 'velocity="nan"', "velocity limit"),
        (
            "swapped",
            'lower="-2.0943951023931953" upper="2.0943951023931953"',
            'lower="2.0943951023931953" upper="-2.0943951023931953"',
            "lower limit 2.0944 > upper limit -2.0944",
        ),
        ("nan_origin", 'xyz="0 0 0.4"', 'xyz="0 nan 0.4"', "origin xyz='0 nan 0.4'"),
        ("continuous", 'type="revolute"', 'type="continuous"', "is continuous"),
        ("zero_axis", '<axis xyz="0 0 1"/>', '<axis xyz="0 0 0"/>', "axis xyz='0 0 0'"),
        (
            "unknown_parent",
            '<parent link="iiwa_link_5"/>',
            '<parent link="nolink"/>',
            "parent link 'nolink' is not a <link>",
        ),
        # caught by urdfdom only: its own stderr message is folded into the one line
        ("unknown_type", 'type="revolute"', 'type="wobbly"', "has no known type [wobbly]"),
    ],
)
def test_urdf_quirks_are_one_line_exit_2(
    tmp_path: Path,
    name: str,
    old: str,
    new: str,
    expect: str,
    capfd: pytest.CaptureFixture[str],
) -> None:
    path = quirk(tmp_path, name, old, new)
    code, out, err = cli(["ik", "--urdf", str(path), "--pose", "0.5", "0", "0.5", "0", "3", "0",
                          "--psi", "0", "--gc", "1", "1", "1"])  # fmt: skip
    assert code == 2, err
    assert out == "" and err.count("\n") == 1
    assert "iiwa_joint_6" in err and expect in err
    assert capfd.readouterr().err == ""  # nothing from the C++ parser on the real stderr


def test_negative_velocity_is_read_as_its_magnitude(tmp_path: Path) -> None:
    path = quirk(tmp_path, "neg", 'velocity="2.356194490192345"', 'velocity="-2.356194490192345"')
    robot = load_robot(path)
    assert robot.velocity_limits[5] == 2.356194490192345
    # the real process: pytest's log capture would swallow the warning of an in-process main()
    run = subprocess.run(
        [sys.executable, "-m", "planner", "ik", "--urdf", str(path), "--pose", "0.5", "0", "0.5",
         "0", "3", "0", "--psi", "0", "--gc", "1", "1", "1"],
        capture_output=True, text=True, timeout=120, check=False,
        env={**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2])},
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    assert run.stderr.count("\n") == 1
    assert "iiwa_joint_6: negative velocity limit -2.35619 read as 2.35619" in run.stderr


def test_missing_xacrodoc_is_exit_2_with_the_install_command(
    workspace: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "xacrodoc", None)  # import fails as if not installed
    code, out, err = cli(["ik", "--urdf", str(top_of(workspace)), "--pose", "0.5", "0", "0.5",
                          "0", "3", "0", "--psi", "0", "--gc", "1", "1", "1"])  # fmt: skip
    assert code == 2 and out == "" and err.count("\n") == 1
    assert "needs xacrodoc" in err and "pip install 'planner[xacro]'" in err


def test_scene_robot_package_paths_relative_to_the_scene(workspace: Path) -> None:
    from planner.app.pipeline import robot_for_scene
    from planner.app.scene import load_scene
    from planner.errors import SceneError

    default = Path(__file__).resolve().parents[2] / "configs/scenes/default.yaml"
    text = default.read_text().replace(
        "urdf: iiwa14\n  tip: iiwa_link_ee",
        "urdf: src/support_pkg/urdf/lbr_test.urdf.xacro\n  tip: tool0\n  package_paths: [src]",
    )
    (workspace / "scene.yaml").write_text(text)
    scene = load_scene(workspace / "scene.yaml")
    assert scene.robot.package_paths == ((workspace / "src").resolve(),)
    robot = robot_for_scene(scene)
    assert robot.tip_frame == "tool0" and robot.collision_error == ""
    (workspace / "bad.yaml").write_text(text.replace("[src]", "[nowhere]"))
    with pytest.raises(SceneError, match=r"robot\.package_paths\[0\].*folder not found"):
        load_scene(workspace / "bad.yaml")


def test_concurrent_loads_keep_the_real_stderr(tmp_path: Path) -> None:
    """The parser's stderr is captured process-wide: threads must not lose fd 2 between them."""
    from concurrent.futures import ThreadPoolExecutor

    bad = quirk(tmp_path, "wobbly", 'type="revolute"', 'type="wobbly"')
    before = os.fstat(2)

    def load(k: int) -> str:
        try:
            load_robot(bad if k % 2 else packaged_urdf())
        except PlannerError as exc:
            return str(exc)
        return "ok"

    with ThreadPoolExecutor(4) as pool:
        results = list(pool.map(load, range(8)))
    assert results[0::2] == ["ok"] * 4
    assert all("has no known type [wobbly]" in r for r in results[1::2])
    after = os.fstat(2)
    assert (after.st_dev, after.st_ino) == (before.st_dev, before.st_ino)
