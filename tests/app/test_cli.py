"""The `planner` command: outputs, JSON keys and exit codes, without a subprocess."""

from __future__ import annotations

import io
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import planner
from planner.app.cli import build_parser, main
from planner.app.scene import packaged_scene_path
from planner.robot.model import load_robot

T43 = [0.5336, -0.7707, 0.3481, -0.5840, -0.8381, -0.5372, 0.0953, 0.0320]
T43 += [0.1136, -0.3426, -0.9326, 0.2280, 0, 0, 0, 1]


def run(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    code = main(list(argv), out=out, err=err)
    return code, out.getvalue(), err.getvalue()


def test_public_api_resolves() -> None:
    assert planner.__all__ == sorted(planner.__all__)
    for name in planner.__all__:
        assert getattr(planner, name) is not None


def test_ik_json_round_trip() -> None:
    pose = ["--pose", "0.5", "0.1", "0.6", "3.14159", "0", "0"]
    code, out, err = run("ik", *pose, "--psi", "0.3", *GC1, "--json")
    assert code == 0 and err == ""
    data = json.loads(out)
    assert set(data) >= {"q", "gc", "psi"} and data["gc"] == [1, 1, 1]
    robot = load_robot()
    from planner.core.poses import pose_from_xyz_rpy

    T = pose_from_xyz_rpy([0.5, 0.1, 0.6], [3.14159, 0, 0])
    np.testing.assert_allclose(robot.fk(np.array(data["q"])), T, atol=1e-9)


def test_ik_all_and_matrix() -> None:
    code, out, _ = run("ik", "--matrix", *map(str, T43), "--psi", "0.5", "--all", "--json")
    assert code == 0
    sols = json.loads(out)["solutions"]
    assert len(sols) == 8 and all(len(s["q"]) == 7 and len(s["gc"]) == 3 for s in sols)
    code, out, _ = run("ik", "--matrix", *map(str, T43), "--psi", "0.5", "--gc", "1", "1", "1")
    assert code == 0 and "q [rad]" in out


def test_intervals_json_matches_paper() -> None:
    code, out, _ = run("intervals", "--matrix", *map(str, T43), "--gc", "1", "1", "1", "--json")
    assert code == 0
    data = json.loads(out)
    assert set(data) == {"gc", "per_joint", "joint_limits", "feasible"}
    assert sorted(data["per_joint"]) == [str(j) for j in range(1, 8)]
    np.testing.assert_allclose(
        data["joint_limits"], [[-2.1080, -0.2680], [0.1828, 1.8828]], atol=5e-4
    )
    assert data["feasible"] == data["joint_limits"]


POSE = ["--pose", "0.5", "0", "0.5", "0", "0", "0"]
FAR = ["--pose", "2.5", "0", "0.5", "0", "0", "0"]
GC1 = ["--gc", "1", "1", "1"]


@pytest.mark.parametrize(
    ("argv", "code", "needle"),
    [
        (["ik", "--psi", "1"], 2, "--matrix"),
        (["ik", *POSE, "--psi", "x", *GC1], 2, "psi"),
        (["ik", *POSE, "--psi", "0", "--gc", "1", "0", "1"], 2, "--gc"),
        (["ik", *POSE, "--psi", "0"], 2, "--gc"),
        (["ik", *FAR, "--psi", "0", *GC1], 3, "out of reach"),
        (["ik", "--matrix", *["1"] * 16, "--psi", "0", *GC1], 2, "last row"),
        (["ik", *POSE, "--psi", "0", *GC1, "--urdf", "/nonexistent.urdf"], 2, "not found"),
        (["intervals", *FAR, *GC1], 3, "out of reach"),
        (["plan", "/nonexistent/scene.yaml"], 2, "not found"),
        (["plan", "--seed", "-1"], 2, "--seed"),
        (["plan", "--seed", "4294967296"], 2, "--seed"),
        (["plan", "--seed", "one"], 2, "--seed"),
        (["batch", "x.yaml", "--out", "o", "--seed", "-3"], 2, "--seed"),
        (["frobnicate"], 2, "invalid choice"),
    ],
)
def test_errors_are_one_line(argv: list[str], code: int, needle: str) -> None:
    got, _, err = run(*argv)
    assert got == code, err
    assert err.count("\n") == 1 and needle in err and "Traceback" not in err


def test_plan_seed_overrides_the_scene_seed(monkeypatch: pytest.MonkeyPatch) -> None:
    """`plan --seed N` hands N to plan_scene (no --seed: None, the scene's own seed)."""
    import planner.app.pipeline as pipeline

    real, seen = pipeline.plan_scene, []

    def spy(scene: object, **kwargs: object) -> object:
        seen.append(kwargs["seed"])
        return real(scene, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(pipeline, "plan_scene", spy)
    path = str(planner.app.scene.packaged_scene_path("paper_fig27"))
    for argv in (["--seed", "7"], ["--seed", "0"], []):
        code, out, err = run("plan", path, *argv, "--json", "--quiet")
        assert code == 0, err
        assert json.loads(out)["success"] is True
    assert seen == [7, 0, None]


def test_plan_objective_overrides_the_scene_objective() -> None:
    """`plan --objective feasible` plans by continuation; a bad type is a one-line usage error."""
    from planner.app.cli import OBJECTIVE_CHOICES
    from planner.planning.search.types import OBJECTIVE_TYPES

    assert OBJECTIVE_CHOICES == OBJECTIVE_TYPES
    from planner.app.scene import packaged_scene_path

    path = str(packaged_scene_path("tabletop"))
    code, out, err = run("plan", path, "--objective", "feasible", "--json", "--quiet")
    assert code == 0, err
    got = json.loads(out)
    assert got["planner"] == "continuation" and got["objective"]["type"] == "feasible"
    code, out, err = run("plan", path, "--json", "--quiet")
    assert code == 0 and json.loads(out)["objective"]["type"] == "margin"  # the scene's
    code, _, err = run("plan", path, "--objective", "fast")
    assert code == 2 and err.count("\n") == 1 and "--objective" in err and "feasible" in err


def test_non_srs_urdf_exits_2(panda_urdf: Path) -> None:
    argv = ["ik", "--pose", "0.5", "0", "0.5", "0", "0", "0", "--psi", "0", "--gc", "1", "1", "1"]
    code, _, err = run(*argv, "--urdf", str(panda_urdf))
    assert code == 2 and err.count("\n") == 1 and "not an SRS arm" in err and "mm" in err


def test_bad_scene_exits_2(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("obstacles:\n  - {name: b, type: sphere, radius: -0.1}\n")
    code, _, err = run(
        "intervals", "--matrix", *map(str, T43), "--gc", "1", "1", "1", "--scene", str(bad)
    )
    assert code == 2 and err.count("\n") == 1 and "obstacles[0].radius" in err


def test_python_dash_m_is_the_same_command() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "planner", "ik", "--matrix", *map(str, T43), "--psi", "0", "--gc",
         "1", "1", "1", "--json"],
        capture_output=True, text=True, check=False, timeout=120,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    assert len(json.loads(proc.stdout)["q"]) == 7


def test_intervals_with_scene_fills_collision_free() -> None:
    from planner.app.scene import load_scene, packaged_scene_path
    from planner.core.intervals import IntervalSet
    from planner.core.poses import pose_from_xyz_rpy
    from planner.sets.collision import CollisionModel

    scene_path = packaged_scene_path("default")
    pose = ["--pose", "0.55", "0.0", "0.35", "3.14159", "0", "0"]
    code, out, _ = run("intervals", *pose, *GC1, "--scene", str(scene_path), "--json")
    assert code == 0
    data = json.loads(out)
    assert set(data) == {"gc", "per_joint", "joint_limits", "collision_free", "feasible"}
    lim, free = IntervalSet(data["joint_limits"]), IntervalSet(data["collision_free"])
    feas = IntervalSet(data["feasible"])
    assert feas.isclose(lim & free, atol=1e-12)
    assert 0 < free.measure() < 2 * np.pi  # the obstacles really cut the circle here
    scene = load_scene(scene_path)
    robot = load_robot(scene.robot.urdf, tip=scene.robot.tip, base=scene.robot.base)
    cm = CollisionModel.from_scene(scene, robot)
    T = pose_from_xyz_rpy([0.55, 0.0, 0.35], [3.14159, 0, 0])
    inside = feas.sample(50)
    q = robot.ik(T, inside, (1, 1, 1))
    assert np.all(robot.within_limits(q)) and np.all(cm.clearance_q(q).free)
    outside = (~free).sample(50)
    assert not np.any(cm.clearance(T, (1, 1, 1), outside).free[5:-5])


def _plan_text(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    code = main(["plan", *argv, "--no-plots", "--no-view"], out=out, err=err)
    return code, out.getvalue(), err.getvalue()


def test_plan_report_names_other_configurations_only_when_verbose() -> None:
    code, text, _ = _plan_text()
    assert code == 0 and "plan found with gc (-1, -1, -1) (grid candidate)" in text
    assert "not mapped" not in text and "gc (1, 1, 1):" not in text
    code, verbose, _ = _plan_text("--verbose")
    assert code == 0 and verbose.count("not mapped") == 7  # the seven other configurations
    assert "no feasibility map needed" not in verbose


def test_reach_report_names_its_planner() -> None:
    code, text, _ = _plan_text(str(packaged_scene_path("tabletop_reach")))
    assert code == 0 and "plan found with gc (1, 1, 1) (RRTConnect)" in text, text


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["plan", ""], "scene: expected a scene file, got an empty name"),
        (["plan", "--out", ""], "--out: expected a folder, got an empty name"),
        (["ik", "--pose", "0.5", "0", "0.5", "0", "0", "0", "--psi", "0"],
         "one of the arguments --gc --all is required"),
    ],
)  # fmt: skip
def test_usage_refusals(argv: list[str], needle: str) -> None:
    out, err = io.StringIO(), io.StringIO()
    assert main(argv, out=out, err=err) == 2
    assert err.getvalue().count("\n") == 1 and needle in err.getvalue(), err.getvalue()
    assert out.getvalue() == ""


def test_ik_usage_shows_gc_or_all_as_required() -> None:
    usage = build_parser()._subparsers._group_actions[0].choices["ik"].format_usage()  # type: ignore[union-attr]
    assert "(--gc ARM ELBOW WRIST | --all)" in " ".join(usage.split()), usage


def test_other_packages_deprecations_are_not_the_users(monkeypatch: pytest.MonkeyPatch) -> None:
    """A library's DeprecationWarning (matplotlib 3.9 calling pyparsing 3.3's old names) is
    not printed; a warning about the plan is (one line, after the result)."""
    import warnings

    import planner.app.plan_folder as plan_folder

    real = plan_folder.plan_into_folder

    def noisy(*args: object, **kw: object) -> object:
        warnings.warn_explicit("'oneOf' deprecated", DeprecationWarning, "mpl.py", 1,
                               module="matplotlib._fontconfig_pattern")  # fmt: skip
        warnings.warn_explicit("the plan is close", UserWarning, "x.py", 1, module="planner.x")
        return real(*args, **kw)  # type: ignore[arg-type]

    monkeypatch.setattr(plan_folder, "plan_into_folder", noisy)
    code, _, err = _plan_text()
    assert code == 0
    assert "deprecated" not in err and err.count("\n") == 1 and "the plan is close" in err, err
