"""The jerk limit on every shipped scene, from the written trajectory.csv; limits.jerk parsing."""

from __future__ import annotations

import csv
import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from planner.app.pipeline import plan_scene
from planner.app.scene import DEFAULT_JERK, load_scene, packaged_scene_path, packaged_scenes
from planner.errors import SceneError

JERK_RTOL = 1e-9


def read_csv(path: Path) -> dict[str, np.ndarray]:
    with path.open() as fh:
        rows = list(csv.reader(fh))
    data = np.array([[float(v) for v in r] for r in rows[1:]])
    return {name: data[:, i] for i, name in enumerate(rows[0])}


def csv_jerk(cols: dict[str, np.ndarray]) -> np.ndarray:
    """(N-1, 7) the jerk of the written samples: the step difference of ddq over dt."""
    ddq = np.column_stack([cols[f"ddq{i}"] for i in range(1, 8)])
    return np.diff(ddq, axis=0) / np.diff(cols["t"])[:, None]


def sign_changes(cols: dict[str, np.ndarray]) -> list[int]:
    out = []
    for i in range(1, 8):
        v = cols[f"ddq{i}"]
        v = v[np.abs(v) > 1e-9]
        out.append(int(np.sum(np.diff(np.sign(v)) != 0)))
    return out


@pytest.mark.parametrize("name", packaged_scenes())
def test_every_shipped_scene_keeps_its_jerk_limit(name: str, tmp_path: Path) -> None:
    scene = load_scene(packaged_scene_path(name))
    result = plan_scene(scene, out_dir=tmp_path, plots=False, bag=False)
    cols = read_csv(tmp_path / "trajectory.csv")
    limit = np.asarray(scene.limits.jerk)
    jerk = np.abs(csv_jerk(cols))
    assert np.all(jerk <= limit * (1 + JERK_RTOL)), (np.max(jerk / limit), name)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["jerk_limit_rad_s3"] == list(limit)
    np.testing.assert_allclose(summary["max_jerk_rad_s3"], np.max(jerk, axis=0), atol=1e-5)
    assert summary["time_optimal_duration_s"] <= summary["duration_s"] + 1e-9
    # velocities and accelerations still within their limits at every written step
    vel = result.robot.velocity_limits * scene.limits.velocity_scale
    dq = np.column_stack([cols[f"dq{i}"] for i in range(1, 8)])
    ddq = np.column_stack([cols[f"ddq{i}"] for i in range(1, 8)])
    assert np.all(np.abs(dq) <= vel * (1 + 1e-6))
    assert np.all(np.abs(ddq) <= np.asarray(scene.limits.acceleration) * (1 + 1e-6))


def test_default_scene_accelerations_change_sign_a_handful_of_times(tmp_path: Path) -> None:
    """Before: 34 to 64 sign changes per joint (toppra's chatter on a polyline Ψ(s))."""
    plan_scene(load_scene(packaged_scene_path("default")), out_dir=tmp_path, plots=False,
               bag=False)  # fmt: skip
    counts = sign_changes(read_csv(tmp_path / "trajectory.csv"))
    assert max(counts) <= 8, counts


def test_a_jerk_limit_of_100_is_honoured(tmp_path: Path) -> None:
    scene = load_scene(packaged_scene_path("default"))
    low = dataclasses.replace(scene, limits=dataclasses.replace(scene.limits, jerk=(100.0,) * 7))
    result = plan_scene(low, out_dir=tmp_path, plots=False, bag=False)
    jerk = np.abs(csv_jerk(read_csv(tmp_path / "trajectory.csv")))
    assert np.max(jerk) <= 100.0 * (1 + JERK_RTOL)
    assert np.max(jerk) > 50.0  # the limit binds
    assert result.max_path_error[0] < 1e-4  # still on the path


def write_scene(tmp_path: Path, limits: str) -> Path:
    text = packaged_scene_path("default").read_text()
    text = text[: text.index("limits:")] + "limits:\n" + limits
    path = tmp_path / "scene.yaml"
    path.write_text(text)
    return path


def test_limits_jerk_parses_one_number_or_seven(tmp_path: Path) -> None:
    assert load_scene(packaged_scene_path("default")).limits.jerk == DEFAULT_JERK
    np.testing.assert_allclose(DEFAULT_JERK, np.asarray(
        [8.57, 8.57, 8.74, 11.36, 12.23, 15.72, 15.72]) / 0.05)  # fmt: skip
    one = load_scene(write_scene(tmp_path, "  jerk: 100\n"))
    assert one.limits.jerk == (100.0,) * 7
    seven = load_scene(write_scene(tmp_path, "  jerk: [1, 2, 3, 4, 5, 6, 7.5]\n"))
    assert seven.limits.jerk == (1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.5)


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ("[1, 2, 3]", "expected a positive number or 7 numbers"),
        ("fast", "expected a positive number or 7 numbers"),
        ("-5", "must be >= 0.1"),
        ("[1, 2, 3, 4, 5, 6, 0]", "limits.jerk\\[6\\]"),
    ],
)
def test_bad_limits_jerk_names_the_field(tmp_path: Path, value: str, message: str) -> None:
    with pytest.raises(SceneError, match=message) as info:
        load_scene(write_scene(tmp_path, f"  jerk: {value}\n"))
    assert str(info.value.field).startswith("limits.jerk")
