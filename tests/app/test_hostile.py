"""Hostile input, in process: every refusal is its exit code and exactly one stderr line, fast, and
leaves no complete-looking output behind (signals and real processes: test_hostile_signals.py).

Each case runs `main([...], out=, err=)` under a generous deadline (a guard against hangs, not a
speed assertion) and, for `plan --out`, in a folder holding an old run's files, which must be
there afterwards, as they were (old set or new set, never less, never a mix).
"""

from __future__ import annotations

import contextlib
import io
import json
import logging
import signal
import textwrap
import tracemalloc
import warnings
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
import yaml

from planner.app import cli
from planner.app.cli import main
from planner.app.outputs.atomic import (
    LOCK_NAME,
    OLD_PREFIX,
    TMP_PREFIX,
    AtomicFiles,
    prepare_folder,
    release_folder,
)
from planner.app.scene import load_scene
from planner.app.scene.yaml_loader import MAX_DEPTH, MAX_NODES, YamlLimitError, load_yaml_text
from planner.errors import NoPlanError, OutputError, SceneError, TrajectoryCheck, VerificationError

GUARD_S = 60  # deadline of one in-process case (a hang guard; the cases take well under 1 s)
GC1 = ["--gc", "1", "1", "1"]
POSE = ["--pose", "0.5", "0", "0.5", "0", "0", "0"]
OLD_RUN = {"trajectory.csv": "t,s,psi\n0,0,0\n", "summary.json": '{"success": true}\n'}


class _Deadline(BaseException):
    """Raised in the main thread when a case overruns GUARD_S (not caught by the CLI)."""


@contextlib.contextmanager
def deadline(seconds: float = GUARD_S) -> Iterator[None]:
    def fire(signum: int, frame: object) -> None:
        raise _Deadline(f"still running after {seconds} s")

    old = signal.signal(signal.SIGALRM, fire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def run(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with deadline():
        code = main(list(argv), out=out, err=err)
    return code, out.getvalue(), err.getvalue()


def old_run(folder: Path) -> Path:
    """A folder holding the files of an earlier, successful run."""
    folder.mkdir(parents=True, exist_ok=True)
    for name, text in OLD_RUN.items():
        (folder / name).write_text(text)
    return folder


def assert_one_line(err: str, needle: str) -> None:
    assert err.count("\n") == 1 and err.endswith("\n"), repr(err)
    assert needle in err, repr(err)
    assert "Traceback" not in err


def assert_old_run_intact(folder: Path, others: tuple[str, ...] = ()) -> None:
    """The old run's files as they were and nothing else (no temporary file, no lock)."""
    left = sorted(p.name for p in folder.iterdir())
    assert left == sorted([*OLD_RUN, *others]), left
    for name, text in OLD_RUN.items():
        assert (folder / name).read_text() == text


# --------------------------------------------------------------------------- scenes

ELLIPSE = (
    "{type: ellipse, center: [0.55, 0, 0.5], axes: [[0, 0.2, 0], [0, 0, 0.15]], "
    "orientation: {rpy: [3.14159, 0, 0]}%s}"
)


def scene_text(obstacles: str = "", path_extra: str = "", rest: str = "") -> str:
    obs = f"obstacles:\n{obstacles}\n" if obstacles else ""
    return f"robot: {{margin: 0.02}}\n{obs}task:\n  path: {ELLIPSE % path_extra}\n{rest}"


def _bomb(levels: int = 9) -> str:
    """Nested anchors: a few hundred bytes that expand to 9**levels values."""
    items = ["&a0 [x, x, x, x, x, x, x, x, x]"]
    items += [f"&a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, levels + 1)]
    return "robot:\n  urdf: [" + ", ".join(items) + "]\n"


SCENE_CASES = [
    # (id, scene text, exit code, needle of the one stderr line)
    ("alias-bomb", _bomb(), 2, "holds more than 1,000,000 values (aliases counted in full)"),
    ("recursive-alias", "obstacles: &a [*a]\n", 2, "recursive alias"),
    ("deep-flow", "obstacles: " + "[" * 20000 + "]" * 20000 + "\n", 2, "nested deeper than 64"),
    ("deep-map", "task: " + "{a: " * 5000 + "1" + "}" * 5000 + "\n", 2, "nested deeper than 64"),
    ("sexagesimal", scene_text(rest="limits: {control_rate: 1:30}\n"), 2, "got '1:30'"),
    ("yaml11-bool", scene_text(rest="planner: {seed: yes}\n"), 2, "got 'yes'"),
    ("yaml11-on", "robot: {self_collision: on}\n", 2, "expected true or false, got 'on'"),
    ("tagged-sexagesimal", "robot: {margin: !!float 1:30}\n", 2, "is not a number (YAML 1.2)"),
    ("binary", "\x00\x01\x02 not yaml \x7f\n", 2, "YAML syntax error"),
    ("ellipse-1e308", scene_text(path_extra=", angles: [0, 1e308]"), 2, "must be within +-1000"),
    (
        "obstacle-far",
        "  - {name: far, type: sphere, radius: 0.1, pose: {xyz: [1e300, 0, 0]}}",
        2,
        "obstacles[0].pose.xyz[0]: must be <= 10000",
    ),
    (
        "obstacle-huge",
        "  - {name: huge, type: box, size: [1, 1e300, 1]}",
        2,
        "obstacles[0].size[1]: must be <= 10000",
    ),
    ("control-rate", scene_text(rest="limits: {control_rate: 1e9}\n"), 2, "must be <= 10000"),
    ("velocity-scale", scene_text(rest="limits: {velocity_scale: 1e-12}\n"), 2, ">= 0.001"),
    ("s-resolution", scene_text(rest="planner: {s_resolution: 1e-12}\n"), 2, ">= 0.0001"),
    ("time-limit", scene_text(rest="planner: {time_limit: 1e300}\n"), 2, "must be <= 3600"),
    ("seed", scene_text(rest="planner: {seed: 99999999999999999999}\n"), 2, "<= 4294967295"),
    # issue 30, items 9 and 11: numbers beyond what Python or a float converts, octal-looking
    ("int-400-digits", "robot: {margin: " + "9" * 400 + "}\n", 2, "an integer of 400 digits"),
    ("int-5000-digits", "planner: {seed: " + "9" * 5000 + "}\n", 2, "of 5,000 digits (at most"),
    ("int-100-digits", "robot: {margin: " + "9" * 100 + "}\n", 2, "robot.margin: must be <= 1"),
    ("float-long", "robot: {margin: 0." + "1" * 500 + "}\n", 2, "a number of 502 characters"),
    ("seed-010", scene_text(rest="planner: {seed: 010}\n"), 2, "got '010' (a leading zero"),
    ("time-010", scene_text(rest="planner: {time_limit: 010}\n"), 2, "got '010' (a leading"),
    ("null-tag", "robot: {margin: !!null x}\n", 2, "'x' is not null (YAML 1.2)"),
    ("radius-1e-200", "  - {name: dot, type: sphere, radius: 1e-200}", 2, "must be >= 1e-06"),
    (
        "surrogate-name",
        '  - {name: "a\\udcffb", type: sphere, radius: 0.1}',
        2,
        "obstacles[0].name: not valid Unicode text (a lone surrogate)",
    ),
    ("escape-key", 'robot: {"\\e[31mred": 1}\n', 2, "robot.\\x1b[31mred: unknown key"),
]


@pytest.mark.parametrize(("text", "code", "needle"), [c[1:] for c in SCENE_CASES],
                         ids=[c[0] for c in SCENE_CASES])  # fmt: skip
def test_hostile_scene_is_one_line_and_leaves_no_output(
    tmp_path: Path, text: str, code: int, needle: str
) -> None:
    if text.startswith("  - "):
        text = scene_text(obstacles=text)
    scene = tmp_path / "scene.yaml"
    scene.write_text(text)
    out = old_run(tmp_path / "out")
    got, stdout, err = run("plan", str(scene), "--out", str(out), "--no-plots")
    assert got == code, err
    assert_one_line(err, needle)
    assert stdout == ""
    assert_old_run_intact(out)


def test_alias_bomb_and_deep_nesting_use_bounded_memory() -> None:
    """Refused before anything is built: peak Python allocation stays below 20 MB."""
    for text in (_bomb(12), "a: " + "[" * 200_000 + "]" * 200_000):
        tracemalloc.start()
        try:
            with deadline(), pytest.raises(YamlLimitError):
                load_yaml_text(text)
            peak = tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
        assert peak < 20e6, peak


@pytest.mark.parametrize("libyaml", [True, False], ids=["libyaml", "pure-python"])
def test_deep_nesting_refused_by_either_parser(
    monkeypatch: pytest.MonkeyPatch, libyaml: bool
) -> None:
    """Both of PyYAML's parsers refuse deep nesting with the limit's message, in bounded memory.

    LibYAML (bundled by PyYAML >= 6.0.2) stops at its own 1000 levels with a scanner error; the
    pure-Python parser has no limit. Either way the loader names MAX_DEPTH.
    """
    if libyaml and not yaml.__with_libyaml__:
        pytest.fail("this PyYAML has no LibYAML: the libyaml case cannot be tested here")
    monkeypatch.setattr(yaml, "__with_libyaml__", libyaml)
    for text in (
        "obstacles: " + "[" * 20000 + "]" * 20000 + "\n",
        "task: " + "{a: " * 5000 + "1" + "}" * 5000 + "\n",
        "a:\n" + "".join("  " * i + "- \n" for i in range(200)),
    ):
        tracemalloc.start()
        try:
            with deadline(), pytest.raises(YamlLimitError, match=f"nested deeper than {MAX_DEPTH}"):
                load_yaml_text(text)
            peak = tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
        assert peak < 20e6, peak
    # a syntax error deep inside still reads as PyYAML's syntax error, not as a limit
    with pytest.raises(yaml.YAMLError) as info:
        load_yaml_text("a: [[[1, 2]]\nb: {")
    assert not isinstance(info.value, YamlLimitError)


def test_yaml_limits_are_exact() -> None:
    """MAX_DEPTH levels load, one more is refused; aliases within MAX_NODES load (shared)."""
    ok = "[" * MAX_DEPTH + "]" * MAX_DEPTH
    assert load_yaml_text(ok) == _nested(MAX_DEPTH)
    with pytest.raises(YamlLimitError, match="nested deeper"):
        load_yaml_text("[" + ok + "]")
    # 10 + 10 * 1000 + 1 values: far below the bound, loads with the anchor shared
    data = load_yaml_text(
        "a: &x [" + ", ".join(["1"] * 10) + "]\nb: [" + ", ".join(["*x"] * 1000) + "]"
    )
    assert len(data["b"]) == 1000 and data["b"][0] is data["a"] and MAX_NODES > 10_000


def test_merge_key_is_kept() -> None:
    """Item 11: ``<<`` merges (the mapping's own keys win), as the loader's docstring says."""
    data = load_yaml_text("base: &b {x: 1, y: 1}\nm: {<<: *b, y: 2}\nn: {<<: [*b], z: 3}")
    assert data["m"] == {"x": 1, "y": 2} and data["n"] == {"x": 1, "y": 1, "z": 3}
    with pytest.raises(yaml.YAMLError, match="duplicate key"):
        load_yaml_text("m: {<<: {x: 1}, y: 2, y: 3}")


def test_failed_run_keeps_the_old_set(tmp_path: Path) -> None:
    """Item 2: `plan missing.yaml --out o`, o holding a finished run: exit 2, one line, o as
    it was (and a scene that fails to load the same)."""
    out = old_run(tmp_path / "o")
    (out / "joints.png").write_bytes(b"old picture")
    code, _, err = run("plan", str(tmp_path / "missing.yaml"), "--out", str(out))
    assert code == 2
    assert_one_line(err, "scene: file not found")
    assert_old_run_intact(out, ("joints.png",))
    assert (out / "joints.png").read_bytes() == b"old picture"


def _nested(n: int) -> list[object]:
    v: list[object] = []
    for _ in range(n - 1):
        v = [v]
    return v


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("x: 1e-3", 1e-3),
        ("x: 0o17", 15),
        ("x: 0x1F", 31),
        ("x: 010", "010"),  # YAML 1.1: 8, YAML 1.2: 10; refused where a number goes
        ("x: 0", 0),
        ("x: -0.5", -0.5),
        ("x: 0.5", 0.5),
        ("x: 1:30", "1:30"),  # YAML 1.1: 90
        ("x: yes", "yes"),  # YAML 1.1: True
        ("x: off", "off"),
        ("x: True", True),
        ("x: ~", None),
        ("x: 2024-01-01", "2024-01-01"),  # YAML 1.1: a date
        ("x: .inf", float("inf")),
    ],
)
def test_yaml_12_scalars(text: str, value: object) -> None:
    assert load_yaml_text(text) == {"x": value}
    assert type(load_yaml_text(text)["x"]) is type(value)


def test_quaternion_of_extreme_magnitude_is_its_direction() -> None:
    """Oracle: the same quaternion at magnitude 1 (norms of 1e308 or 1e-200 over/underflow)."""
    from planner.core.schema import parse_pose

    unit = parse_pose({"quat": [0.3, -0.5, 0.1, 0.8]}, "p")
    for k in (1e307, 1e-200, 1e-310):
        q = [k * v for v in (0.3, -0.5, 0.1, 0.8)]
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            np.testing.assert_allclose(parse_pose({"quat": q}, "p"), unit, atol=1e-12)


# --------------------------------------------------------------------------- meshes


def _obj(tmp_path: Path, vertices: list[list[float]], faces: list[list[int]]) -> Path:
    p = tmp_path / "m.obj"
    lines = [f"v {x} {y} {z}" for x, y, z in vertices] + [f"f {a} {b} {c}" for a, b, c in faces]
    p.write_text("\n".join(lines) + "\n")
    return p


TETRA_V = [[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]]
TETRA_F = [[1, 2, 3], [1, 2, 4], [1, 3, 4], [2, 3, 4]]


@pytest.mark.parametrize(
    ("vertices", "faces", "scale", "needle"),
    [
        ([[0, 0, 0], [0.1, 0, 0], [0.2, 0, 0]], [[1, 2, 3]], "1.0", "triangle"),  # collinear
        (TETRA_V, TETRA_F, "1e-300", "degenerate"),
        (TETRA_V, TETRA_F, "-1", "must be > 0"),
        (TETRA_V, TETRA_F, "[-1, 1, 1]", "must be > 0"),  # a mirror: would turn the mesh inside out
        (TETRA_V, TETRA_F, "[1, 1, 0]", "must be > 0"),
        (TETRA_V, TETRA_F, "1e300", "must be <= 10000"),
        ([[0, 0, 0], [2e4, 0, 0], [0, 1, 0]], [[1, 2, 3]], "1.0", "at most 10000 m"),
    ],
)
def test_degenerate_or_overflowing_mesh_is_refused(
    tmp_path: Path, vertices: list[list[float]], faces: list[list[int]], scale: str, needle: str
) -> None:
    mesh = _obj(tmp_path, vertices, faces)
    obs = f"  - {{name: m, type: mesh, file: {mesh}, scale: {scale}}}"
    scene = tmp_path / "scene.yaml"
    scene.write_text(scene_text(obstacles=obs))
    code, _, err = run("plan", str(scene), "--out", str(old_run(tmp_path / "out")))
    assert code == 2, err
    assert_one_line(err, "obstacles[0]")
    assert needle in err
    assert_old_run_intact(tmp_path / "out")


def test_oversized_mesh_file_is_refused_unread(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import planner.sets.obstacles as obstacles

    mesh = _obj(tmp_path, TETRA_V, TETRA_F)
    monkeypatch.setattr(obstacles, "MESH_MAX_BYTES", mesh.stat().st_size - 1)
    with pytest.raises(Exception, match="more than") as info:
        obstacles.load_mesh(mesh, (1.0, 1.0, 1.0))
    assert isinstance(info.value, obstacles.InputError)


def test_zero_area_triangle_is_no_false_collision(tmp_path: Path) -> None:
    """coal alone reports a collision with anything near a BVH holding a zero-area triangle; the
    loader drops it. Oracle: a mesh 3 m away leaves the collision-free set of the same scene
    without it unchanged (the whole circle here)."""
    import coal

    from planner.sets.obstacles import load_mesh

    V = [*TETRA_V, [0.05, 0, 0]]
    F = [*TETRA_F, [1, 5, 2]]  # collinear vertices 1, 5, 2
    mesh = _obj(tmp_path, V, F)
    # the premise: coal itself is fooled by that triangle
    raw = coal.BVHModelOBBRSS()
    raw.beginModel(5, 5)
    raw.addVertices(np.array(V, dtype=float))
    raw.addTriangles(np.array(F, dtype=np.int64) - 1)
    raw.endModel()
    far = coal.Transform3s(np.eye(3), np.array([1.0, 0, 0]))
    d = coal.distance(raw, coal.Transform3s(), coal.Sphere(0.1), far, coal.DistanceRequest(),
                      coal.DistanceResult())  # fmt: skip
    assert d < 0
    _, faces = load_mesh(mesh, (1.0, 1.0, 1.0))
    assert len(faces) == 4
    base = "robot: {margin: 0.02}\n"
    with_mesh = (
        base + f"obstacles:\n  - {{name: m, type: mesh, file: {mesh}, pose: {{xyz: [3, 0, 0]}}}}\n"
    )
    sets = []
    for i, text in enumerate((base, with_mesh)):
        scene = tmp_path / f"s{i}.yaml"
        scene.write_text(text)
        code, out, err = run("intervals", *POSE, *GC1, "--scene", str(scene), "--json")
        assert code == 0 and err == "", err
        sets.append(json.loads(out)["collision_free"])
    assert sets[0] == sets[1]


# --------------------------------------------------------------------------- CLI arguments

CLI_CASES = [
    (["ik", "--pose", "nan", "0", "0.5", "0", "0", "0", "--psi", "0", *GC1], 2, "finite"),
    (["ik", "--pose", "1e308", "0", "0.5", "0", "0", "0", "--psi", "0", *GC1], 2, "+-10000 m"),
    (["ik", "--pose", "0.5", "0", "0.5", "1e308", "0", "0", "--psi", "0", *GC1], 2, "+-1000 rad"),
    (["ik", "--matrix", *["inf"] * 12, "0", "0", "0", "1", "--psi", "0", *GC1], 2, "finite"),
    (["ik", *POSE, "--psi", "1e308", *GC1], 2, "--psi"),
    (["ik", *POSE, "--psi", "nan", *GC1], 2, "--psi"),
    (["ik", *POSE, "--psi", "0", "--gc", "1", "1"], 2, "--gc"),
    (["ik", *POSE, "--psi", "0", *GC1, "--urdf", "/"], 2, "not found"),
    (["ik", *POSE, "--psi", "0", *GC1, "--tip", "no_such_frame"], 2, "no_such_frame"),
    (["intervals", *POSE, *GC1, "--scene", "/nonexistent.yaml"], 2, "not found"),
    (["plan", "--bogus"], 2, "unrecognized arguments"),
    (["plan", "--out"], 2, "expected one argument"),
    (["--debug"], 2, "required"),
]


@pytest.mark.parametrize(("argv", "code", "needle"), CLI_CASES)
def test_hostile_arguments_are_one_line(argv: list[str], code: int, needle: str) -> None:
    got, _, err = run(*argv)
    assert got == code, err
    assert_one_line(err, needle)


@pytest.mark.parametrize(
    "urdf", ["", "\x00\xff garbage", "<robot name='x'><link name='a'/></robot>"]
)
def test_hostile_urdf_is_one_line(tmp_path: Path, urdf: str) -> None:
    p = tmp_path / "arm.urdf"
    p.write_bytes(urdf.encode("latin-1"))
    code, _, err = run("ik", *POSE, "--psi", "0", *GC1, "--urdf", str(p))
    assert code == 2
    assert_one_line(err, "planner: error:")


def test_empty_intervals_print_their_reason() -> None:
    """Oracle: dense IK sampling finds no arm angle within the limits for that pose and gc, and
    the reason names a joint whose own set is empty (or the combination)."""
    from planner.core.poses import pose_from_xyz_rpy
    from planner.robot.model import load_robot

    code, out, err = run("intervals", "--pose", "0.1", "0", "0.4", "0", "0", "0", *GC1, "--json")
    assert code == 3
    assert_one_line(err, "no feasible arm angle for gc (1, 1, 1): joint limits")
    robot = load_robot()
    q = robot.ik(pose_from_xyz_rpy([0.1, 0, 0.4], [0, 0, 0]), np.linspace(-np.pi, np.pi, 20001),
                 (1, 1, 1))  # fmt: skip
    assert not np.any(robot.within_limits(q))
    per = json.loads(out)["per_joint"]
    empty = [j for j, s in per.items() if not s]
    if "(joint " in err:
        assert err.split("(joint ")[1].split(")")[0] in empty


# --------------------------------------------------------------------------- outputs


def test_unwritable_out_is_refused_before_planning(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Exit 2, one line, and the scene is never even loaded (so no planning happens)."""
    loaded: list[object] = []
    import planner.app.scene as scene_mod

    monkeypatch.setattr(scene_mod, "load_scene", lambda p: loaded.append(p))
    a_file = tmp_path / "file"
    a_file.write_text("x")
    clash = old_run(tmp_path / "clash")
    (clash / "joints.png").mkdir()
    for out, needle in [
        (a_file, "exists and is not a folder"),
        (a_file / "sub", "cannot create folder"),
        (Path("/proc/planner-out"), "cannot create folder"),
        (clash, "is a folder, expected a file name"),
    ]:
        code, _, err = run("plan", "--out", str(out))
        assert code == 2, err
        assert_one_line(err, needle)
    assert loaded == []
    assert a_file.read_text() == "x"


def test_atomic_files_commit_and_discard(tmp_path: Path) -> None:
    """Old set or new set: an exception before the commit keeps the old set; the commit
    replaces it whole (an old file the new set lacks goes too)."""
    folder = prepare_folder(old_run(tmp_path / "o"), OLD_RUN)
    assert sorted(p.name for p in folder.iterdir()) == [LOCK_NAME, *sorted(OLD_RUN)]
    (folder / "joints.png").write_text("old picture")
    with pytest.raises(KeyboardInterrupt), AtomicFiles(folder, ["joints.png"]) as files:
        files.path("trajectory.csv").write_text("partial")
        raise KeyboardInterrupt
    assert_old_run_intact(folder, (LOCK_NAME, "joints.png"))
    with AtomicFiles(folder, ["joints.png"]) as files:
        files.path("trajectory.csv").write_text("new\n")
        assert (folder / "trajectory.csv").read_text() == OLD_RUN["trajectory.csv"]
        files.path("summary.json").write_text("{}\n")
        final = files.commit()
    assert sorted(final) == ["summary.json", "trajectory.csv"]
    assert sorted(p.name for p in folder.iterdir()) == [LOCK_NAME, "summary.json", "trajectory.csv"]
    assert (folder / "trajectory.csv").read_text() == "new\n"
    release_folder(folder)
    assert not (folder / LOCK_NAME).exists()


def test_second_run_into_a_locked_folder_is_refused(tmp_path: Path) -> None:
    """Item 4: a second run into a folder being written is one line, and touches nothing of
    the first run's (its temporary files stay)."""
    folder = prepare_folder(old_run(tmp_path / "o"))
    try:
        with AtomicFiles(folder) as files:
            files.path("trajectory.csv").write_text("first run")
            script = (
                "import sys; from planner.app.cli import main; "
                f"sys.exit(main(['plan', '--out', {str(folder)!r}]))"
            )
            import subprocess
            import sys

            proc = subprocess.run([sys.executable, "-c", script], capture_output=True, timeout=120)
            err = proc.stderr.decode()
            assert proc.returncode == 2, err
            assert_one_line(err, "is being written by another planner run (pid ")
            assert files.path("trajectory.csv").read_text() == "first run"
            files.path("summary.json").write_text("{}")
            files.commit()
    finally:
        release_folder(folder)
    assert (folder / "trajectory.csv").read_text() == "first run"


def test_killed_commit_is_undone_by_the_next_run(tmp_path: Path) -> None:
    """Item 2 under SIGKILL: a commit killed half way (the old set in its backup folder, part
    of the new set in place) is rolled back by the next prepare: the old set, whole."""
    folder = old_run(tmp_path / "o")
    backup = folder / f"{OLD_PREFIX}dead"
    backup.mkdir()
    for name in OLD_RUN:
        (folder / name).rename(backup / name)
    (folder / "joints.png").write_text("new, of the killed run")
    (folder / f"{TMP_PREFIX}summary-dead.json").write_text("{}")
    prepare_folder(folder, [*OLD_RUN, "joints.png"])
    release_folder(folder)
    assert_old_run_intact(folder)


def test_failed_commit_removes_the_files_already_renamed(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import planner.app.outputs.atomic as atomic

    real = atomic.os.replace
    calls: list[object] = []

    def replace(a: object, b: object) -> None:
        calls.append(b)
        if len(calls) == 2:
            raise OSError(28, "No space left on device", str(b))
        real(a, b)  # type: ignore[arg-type]

    monkeypatch.setattr(atomic.os, "replace", replace)
    files = AtomicFiles(tmp_path)
    files.path("trajectory.csv").write_text("x")
    files.path("summary.json").write_text("{}")
    with pytest.raises(OutputError, match="No space left on device"):
        files.commit()
    assert list(tmp_path.iterdir()) == []


LINE_SCENE = """\
robot: {self_collision: false}
task:
  path:
    type: line
    from: {xyz: [0.5, 0, 0.5], rpy: [3.14159, 0, 0]}
    to: {xyz: [0.5, 0.05, 0.5], rpy: [3.14159, 0, 0]}
  gc: [1, 1, 1]
planner: {time_limit: 2.0}
"""


def test_plan_replaces_the_old_run(tmp_path: Path) -> None:
    """A successful run: the old files are replaced, a killed run's temporary file removed,
    nothing temporary left (one real plan of a 5 cm line, a few seconds)."""
    out = old_run(tmp_path / "out")
    (out / f"{TMP_PREFIX}trajectory-dead.csv").write_text("from a killed run")
    (out / "notes.txt").write_text("the user's own file")
    scene = tmp_path / "line.yaml"
    scene.write_text(LINE_SCENE)
    code, stdout, err = run(
        "plan", str(scene), "--out", str(out), "--no-plots", "--no-view", "--json"
    )
    assert code == 0, err
    names = sorted(p.name for p in out.iterdir())
    assert names == [
        "notes.txt", "summary.json", "trajectory.csv", "trajectory.yaml", "trajectory_bag"
    ]  # fmt: skip
    summary = json.loads((out / "summary.json").read_text())
    assert summary == json.loads(stdout) and summary["success"] is True
    rows = (out / "trajectory.csv").read_text().splitlines()
    assert len(rows) == summary["samples"] + 1


# --------------------------------------------------------------------------- error mapping


@pytest.mark.parametrize(
    ("exc", "code", "needle"),
    [
        (
            VerificationError("trajectory check: joint 4 position limit", TrajectoryCheck.PATH),
            1,
            "internal error (a bug, please report it): trajectory check: joint 4",
        ),
        (ZeroDivisionError("float division by zero"), 1, "a bug, please report it"),
        (NoPlanError("no plan: multi\nline"), 3, "planner: error: no plan: multi"),
        (SceneError("bad", field="robot"), 2, "planner: error: robot: bad"),
        (RecursionError("maximum recursion depth exceeded"), 2, "nested too deeply"),
        (KeyboardInterrupt(), 130, "planner: interrupted"),
    ],
)
def test_error_mapping(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, exc: BaseException, code: int, needle: str
) -> None:
    """A warning raised before the refusal is held back: the refusal stays one line."""
    import planner.app.pipeline as pipeline

    def fail(*args: object, **kwargs: object) -> None:
        warnings.warn("overflow encountered in multiply", RuntimeWarning, stacklevel=1)
        logging.getLogger("planner.robot").warning("a warning\nover two lines")
        raise exc

    monkeypatch.setattr(pipeline, "plan_scene", fail)
    got, _, err = run("plan", "--out", str(old_run(tmp_path / "out")))
    assert got == code
    assert_one_line(err, needle)
    if code == 3:  # no plan: a failure summary (success false) and its view, no trajectory
        out = tmp_path / "out"
        assert sorted(p.name for p in out.iterdir()) == ["scene.html", "summary.json"]  # no old
        summary = json.loads((out / "summary.json").read_text())
        assert summary["success"] is False and summary["reason"].startswith("no plan: multi")
    else:
        assert_old_run_intact(tmp_path / "out")


def test_warnings_of_a_successful_command_are_one_line_each(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    def ok(args: object, out: object) -> int:
        warnings.warn("overflow encountered in multiply", RuntimeWarning, stacklevel=1)
        logging.getLogger("planner.robot").warning(
            "velocity limit of joint_a6 is negative:\n  read as its magnitude"
        )
        return 0

    monkeypatch.setattr(cli, "cmd_ik", ok)
    code, _, err = run("ik", *POSE, "--psi", "0", *GC1)
    assert code == 0
    assert err.splitlines() == [
        "planner: warning: RuntimeWarning: overflow encountered in multiply",
        "planner: warning: velocity limit of joint_a6 is negative: read as its magnitude",
    ]


def test_scene_text_helper_is_a_valid_scene(tmp_path: Path) -> None:
    """The base of SCENE_CASES is itself valid, so each case fails for its own edit only."""
    p = tmp_path / "s.yaml"
    p.write_text(scene_text(obstacles="  - {name: b, type: sphere, radius: 0.1}"))
    scene = load_scene(p)
    assert scene.task is not None and scene.obstacles[0].name == "b"
    assert textwrap.dedent(scene_text()) == scene_text()


def test_yaml_file_over_the_cap_is_refused_unread_past_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Test gap: a file one byte over MAX_BYTES is refused, never parsed truncated (its first
    MAX_BYTES bytes are valid YAML); one at the cap loads."""
    import planner.app.scene.yaml_loader as loader

    monkeypatch.setattr(loader, "MAX_BYTES", 64)
    at_cap = tmp_path / "at.yaml"
    at_cap.write_text("a: " + "1" * 60 + "\n")  # 64 bytes
    assert loader.load_yaml_file(at_cap) == {"a": int("1" * 60)}
    over = tmp_path / "over.yaml"
    over.write_text("a: " + "1" * 60 + "\n#")  # 65 bytes, the first 64 the file above
    with pytest.raises(YamlLimitError, match="file larger than 64 bytes"):
        loader.load_yaml_file(over)


def test_many_values_are_refused_before_the_tree_is_built(monkeypatch: pytest.MonkeyPatch) -> None:
    """Item 8: a long list (no alias) over MAX_NODES is refused by the fast event pass: the
    pure-Python tree (42-115 s and 945 MB for 1.1M values) is never built; the message says
    what it is, not "an alias bomb"."""
    import planner.app.scene.yaml_loader as loader

    monkeypatch.setattr(loader, "MAX_NODES", 1000)

    def never(self: object) -> None:
        raise AssertionError("the node tree was built")

    monkeypatch.setattr(loader.SceneLoader, "get_single_node", never)
    monkeypatch.setattr(loader.FULL_LOADER, "get_single_node", never)
    with pytest.raises(YamlLimitError, match=r"^the document holds more than 1,000 values$"):
        try:
            load_yaml_text("obstacles: [" + ", ".join(["1"] * 1100) + "]\n")
        except YamlLimitError as exc:
            raise YamlLimitError(None, None, exc.problem, None) from None


def test_obstacle_count_is_bounded(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Item 8: more than MAX_OBSTACLES obstacles: one line naming the bound, exit 2, counted in
    the fast event pass: the YAML tree is never built (20,000 spheres, 1.5 MB, took 21-73 s to
    be refused, now ~3.5 s)."""
    import planner.app.scene.yaml_loader as loader
    from planner.app.scene.obstacles import MAX_OBSTACLES

    def never(self: object) -> None:
        raise AssertionError("the node tree was built")

    monkeypatch.setattr(loader.FULL_LOADER, "get_single_node", never)
    n = MAX_OBSTACLES + 1
    spheres = "".join(
        f"  - {{name: s{i}, type: sphere, radius: 0.01, pose: {{xyz: [5, 0, {i * 1e-3}]}}}}\n"
        for i in range(n)
    )
    scene = tmp_path / "many.yaml"
    scene.write_text(scene_text(obstacles=spheres.rstrip("\n")))
    out = old_run(tmp_path / "out")
    code, _, err = run("plan", str(scene), "--out", str(out))
    assert code == 2
    assert_one_line(err, f"obstacles: at most {MAX_OBSTACLES:,} obstacles, got {n:,}")
    assert_old_run_intact(out)


def test_obstacle_list_count_is_the_schema_count() -> None:
    """The event pass counts the items of the top-level ``obstacles`` list only (nested lists,
    mappings and aliases as one item each; an ``obstacles`` key deeper down is not counted)."""
    limits = {"obstacles": 3}
    ok = (
        "x: &a {b: 1}\nobstacles: [[1, 2, 3, 4], {a: [1, 2, 3, 4]}, *a]\n"
        "c: {obstacles: [1, 2, 3, 4]}\n"
    )
    assert len(load_yaml_text(ok, limits)["obstacles"]) == 3
    with pytest.raises(YamlLimitError, match="obstacles: at most 3 obstacles, got 4"):
        load_yaml_text("obstacles:\n  - 1\n  - [2]\n  - {a: 3}\n  - null\nother: [1]\n", limits)


@pytest.mark.parametrize(
    ("file", "content", "needle"),
    [
        ("file:///etc/passwd", None, "obstacles[0].file: expected a file path, not a URL"),
        ("junk.3mf", b"PK\x03\x04 not a 3mf", "files needs the Python package networkx"),
    ],
)
def test_mesh_url_or_junk_is_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, file: str, content: bytes | None, needle: str
) -> None:
    """Item 11: a URL as a mesh file is refused as such (no library's source path); a format
    whose reader needs a missing package says which package, naming the file."""
    if content is not None:
        (tmp_path / file).write_bytes(content)
        import builtins

        real_import = builtins.__import__

        def no_networkx(name: str, *args: object, **kw: object) -> object:
            if name.split(".")[0] == "networkx":
                raise ModuleNotFoundError("No module named 'networkx'", name="networkx")
            return real_import(name, *args, **kw)  # type: ignore[arg-type]

        monkeypatch.setattr(builtins, "__import__", no_networkx)
    scene = tmp_path / "scene.yaml"
    scene.write_text(scene_text(obstacles=f"  - {{name: m, type: mesh, file: {file!r}}}"))
    code, _, err = run("plan", str(scene), "--no-plots")
    assert code == 2, err
    assert_one_line(err, needle)
    assert "No module named" not in err and "assimp" not in err.lower()


def _triangle_soup_stl(path: Path, n: int, seed: int = 0) -> Path:
    """A binary STL of `n` small triangles at random places (no two share an edge), 50 n bytes."""
    rng = np.random.default_rng(seed)
    centres = rng.uniform(-0.1, 0.1, (n, 1, 3))
    tri = centres + rng.normal(0.0, 0.002, (n, 3, 3))
    rec = np.zeros(n, dtype=[("normal", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
    rec["v"] = tri
    path.write_bytes(b"\0" * 80 + np.uint32(n).tobytes() + rec.tobytes())
    return path


def test_mesh_of_many_pieces_is_refused_in_bounded_memory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Item 8: 200,000 loose triangles (10 MB) were 200,000 collision objects (> 400 s, 2.4 GB);
    now one line naming the count and the bound, exit 2, before the mesh is split into pieces,
    in bounded memory (tracemalloc: numpy's and Python's allocations)."""
    import planner.sets.collision.world as world
    from planner.sets.obstacles import MESH_MAX_PIECES

    def never(obstacle: object) -> None:
        raise AssertionError("the mesh was split into its pieces")

    monkeypatch.setattr(world, "obstacle_parts", never)
    mesh = _triangle_soup_stl(tmp_path / "soup.stl", 200_000)
    assert mesh.stat().st_size == 10_000_084
    scene = tmp_path / "scene.yaml"
    scene.write_text(scene_text(obstacles=f"  - {{name: m, type: mesh, file: {mesh}}}"))
    out = old_run(tmp_path / "out")
    tracemalloc.start()
    try:
        code, _, err = run("plan", str(scene), "--out", str(out))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert code == 2, err
    assert_one_line(err, f"has 200,000 separate pieces (at most {MESH_MAX_PIECES:,}")
    assert peak < 400e6, peak  # measured ~190 MB
    assert_old_run_intact(out)


def test_obstacle_pieces_are_bounded_in_all(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Item 8: meshes under the per-mesh bound still count their pieces toward the world's bound
    (many copies of one mesh of many pieces); one piece under the bound plans."""
    import planner.sets.collision.world as world

    monkeypatch.setattr(world, "MAX_PIECES", 5)
    mesh = _triangle_soup_stl(tmp_path / "three.stl", 3)
    far = "pose: {xyz: [1.5, 0, 0]}"  # out of the arm's reach, within the model's 1 m slack
    obs = "\n".join(f"  - {{name: m{i}, type: mesh, file: {mesh}, {far}}}" for i in range(2))
    scene = tmp_path / "scene.yaml"
    scene.write_text(scene_text(obstacles=obs))
    code, _, err = run("intervals", *POSE, *GC1, "--scene", str(scene))
    assert code == 2, err
    assert_one_line(err, "obstacles: more than 5 obstacle pieces in all")
    assert "6 up to obstacle 'm1'" in err
    monkeypatch.setattr(world, "MAX_PIECES", 6)
    code, _, err = run("intervals", *POSE, *GC1, "--scene", str(scene))
    assert code == 0, err


@pytest.mark.parametrize(
    ("expr", "needle"),
    [
        ("${10**10**8}", "more than 2 s of CPU time"),  # minutes of big-integer arithmetic
        ("${len('x' * 10**10)}", "more than 1,024 MB of memory"),  # 10 GB of text
    ],
)
def test_xacro_bomb_is_refused_within_limits(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, expr: str, needle: str
) -> None:
    """Item 8: xacro evaluates Python expressions; the expansion runs in a child process limited
    in CPU time and memory, so an expression that would compute or allocate without end is one
    line, exit 2 (the CPU limit lowered to 2 s here; the child's own usage is asserted)."""
    import resource

    import planner.robot.xacro_guard as guard

    monkeypatch.setattr(guard, "XACRO_CPU_S", 2)
    arm = tmp_path / "bomb.urdf.xacro"
    arm.write_text(
        '<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="r"><link name="a"><inertial>'
        f'<mass value="{expr}"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>'
        "</inertial></link></robot>\n"
    )
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    code, _, err = run("ik", *POSE, "--psi", "0", *GC1, "--urdf", str(arm))
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    assert code == 2, err
    assert_one_line(err, f"urdf: cannot expand bomb.urdf.xacro: it needs {needle}")
    assert after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime < 2 + 1.5
