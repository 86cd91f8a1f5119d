"""Sharply turning paths (issue 30: 9): planned with the tool on the path, or refused in one line.

Oracle: the robot's forward kinematics at every control step of the written trajectory against
the path itself (an EllipsePath built here from the scene's numbers), to the final check's
tolerance.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np
import pytest

from planner.app.cli import main
from planner.core.poses import rpy_to_matrix
from planner.planning.paths.curves import EllipsePath
from planner.planning.timing.joint_path import CHORD_TOL_M, JOINT_PATH_DS, dense_where_sharp
from planner.planning.timing.verify import PATH_TOL_M
from planner.robot.model import load_robot

DEFAULT = Path(__file__).resolve().parents[2] / "configs/scenes/default.yaml"
CENTER, U = [0.55, 0.0, 0.5], [0.0, 0.2, 0.0]
#: Second axes nearly parallel to the first: axis ratios of about 1e6 and 4e5 (the issue's two).
V_AXES = ([0.0, 0.2, 4e-7], [0.0, 0.2, 1e-6])


def _ellipse(v: list[float]) -> EllipsePath:
    return EllipsePath(CENTER, [U, v], orientation=rpy_to_matrix([np.pi, 0.0, 0.0]))


@pytest.mark.parametrize("v", V_AXES)
def test_eccentric_ellipse_is_planned_on_the_path(tmp_path: Path, v: list[float]) -> None:
    """The ends of the ellipse turn with radii of curvature near 1e-13 m: sampled at the uniform
    step, the tool cut them by 0.27-0.65 mm and the final check failed (exit 1, "internal
    error"). Sampled densely where the path turns, the plan keeps the tool within PATH_TOL_M."""
    text = DEFAULT.read_text().replace("[0, 0, 0.15]", repr(v))
    assert repr(v) in text
    scene = tmp_path / "needle.yaml"
    scene.write_text(text)
    out, err = io.StringIO(), io.StringIO()
    code = main(["plan", str(scene), "--out", str(tmp_path / "out"), "--no-plots"], out=out,
                err=err)  # fmt: skip
    assert code == 0, err.getvalue()
    with open(tmp_path / "out" / "trajectory.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    on_path = [r for r in rows if r["segment"] == rows[-1]["segment"]]
    q = np.array([[float(r[f"q{j}"]) for j in range(1, 8)] for r in on_path])
    s = np.array([float(r["s"]) for r in on_path])
    path = _ellipse(v)
    assert s[0] == pytest.approx(0.0, abs=1e-12) and s[-1] == pytest.approx(1.0, abs=1e-12)
    tool = load_robot().fk_batch(q)[:, :3, 3]
    off = np.linalg.norm(tool - path.position(np.clip(s, 0.0, 1.0)), axis=-1)
    assert float(off.max()) <= PATH_TOL_M


@pytest.mark.parametrize("v", V_AXES)
def test_samples_are_dense_where_the_path_turns(v: list[float]) -> None:
    """Every step's middle is within CHORD_TOL_M of its chord; the extra samples are few (at
    the two ends of the ellipse only)."""
    path = _ellipse(v)
    uniform = np.linspace(0.0, 1.0, round(1 / JOINT_PATH_DS) + 1)
    s = dense_where_sharp(path, uniform)
    assert np.all(np.diff(s) > 0) and np.isin(uniform, s).all()
    p, pm = path.position(s), path.position(0.5 * (s[:-1] + s[1:]))
    assert float(np.max(np.linalg.norm(pm - 0.5 * (p[:-1] + p[1:]), axis=-1))) <= CHORD_TOL_M
    assert len(uniform) < len(s) < len(uniform) + 200


def test_gentle_paths_keep_the_uniform_samples() -> None:
    """The packaged default ellipse (radius of curvature >= 0.11 m) is not resampled, so the
    plans of the shipped scenes are unchanged."""
    uniform = np.linspace(0.0, 1.0, round(1 / JOINT_PATH_DS) + 1)
    path = _ellipse([0.0, 0.0, 0.15])
    assert np.array_equal(dense_where_sharp(path, uniform), uniform)
