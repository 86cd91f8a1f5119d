"""The wheel, installed without extras into a fresh virtual environment, plans and solves IK.

This catches a runtime dependency missing from pyproject's `dependencies` (the test extra and
the development environment would hide it) and data files missing from the wheel.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def _run(cmd: list[str], **kw: object) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    return subprocess.run(cmd, capture_output=True, text=True, env=env, **kw)  # type: ignore[call-overload, no-any-return]


@pytest.mark.slow
def test_wheel_installs_without_extras_and_plans(tmp_path: Path, built_wheel: Path) -> None:
    wheel = built_wheel
    venv = tmp_path / "venv"
    assert _run([sys.executable, "-m", "venv", str(venv)]).returncode == 0
    py = venv / "bin" / "python"
    inst = _run([str(py), "-m", "pip", "install", "--quiet", str(wheel)])
    assert inst.returncode == 0, inst.stderr
    # the product does not install the test data, nor a URDF library it does not use
    for extra in ("example-robot-data", "yourdfpy", "pytest"):
        assert _run([str(py), "-m", "pip", "show", "--quiet", extra]).returncode != 0, extra

    out = tmp_path / "out"
    work = tmp_path / "elsewhere"  # not the checkout: the packaged data must come from the wheel
    work.mkdir()
    plan = _run([str(venv / "bin" / "planner"), "plan", "--out", str(out), "--json"], cwd=work)
    assert plan.returncode == 0, plan.stderr
    summary = json.loads(plan.stdout)
    assert summary["success"] is True
    for name in (
        "trajectory.csv",
        "summary.json",
        "feasibility_map.png",
        "joints.png",
        "scene.html",
    ):
        assert (out / name).is_file(), name

    # a mesh obstacle (trimesh without optional extras) and a scene file given by path
    mesh_out = tmp_path / "mesh_out"
    mesh_scene = REPO / "configs" / "scenes" / "mesh_bin.yaml"
    mesh = _run([str(venv / "bin" / "planner"), "plan", str(mesh_scene), "--out", str(mesh_out)])
    assert mesh.returncode == 0, mesh.stderr
    assert (mesh_out / "trajectory.csv").is_file()

    ik = _run(
        [str(venv / "bin" / "planner"), "ik", "--pose", "0.5", "0.1", "0.6", "180", "0", "0",
         "--degrees", "--psi", "0.3", "--gc", "1", "1", "1", "--json"],
        cwd=work,
    )  # fmt: skip
    assert ik.returncode == 0, ik.stderr
    assert len(json.loads(ik.stdout)["q"]) == 7
