"""Point-cloud files: every format round-trips the same points; bad files fail in one line."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh

from planner.app.scene import load_scene
from planner.app.scene.pointcloud_files import MAX_CLOUD_POINTS, read_points
from planner.errors import InputError, SceneError

REPO = Path(__file__).resolve().parents[2]


def _points(n: int = 500, seed: int = 0) -> np.ndarray:
    """Points exactly representable in float32 and in 8 decimals (multiples of 1/256 m)."""
    return np.random.default_rng(seed).integers(-256, 256, (n, 3)) / 256.0


def _pcd(path: Path, pts: np.ndarray, data: str) -> None:
    rec = np.zeros(len(pts), dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("rgb", "<u4")])
    rec["x"], rec["y"], rec["z"] = pts.T
    head = (
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z rgb\n"
        "SIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\n"
        f"WIDTH {len(pts)}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {len(pts)}\nDATA {data}\n"
    )
    body = rec.tobytes() if data == "binary" else "".join(
        f"{a:.8f} {b:.8f} {c:.8f} 7\n" for a, b, c in pts
    ).encode()  # fmt: skip
    path.write_bytes(head.encode() + body)


def _write_all(d: Path, pts: np.ndarray) -> list[Path]:
    trimesh.PointCloud(pts).export(d / "a.ply", encoding="ascii")
    trimesh.PointCloud(pts).export(d / "b.ply", encoding="binary")
    _pcd(d / "c.pcd", pts, "ascii")
    _pcd(d / "d.pcd", pts, "binary")
    np.savetxt(d / "e.xyz", pts, fmt="%.8f")
    np.savetxt(d / "f.csv", np.c_[pts, np.ones(len(pts))], fmt="%.8f", delimiter=",",
               header="x,y,z,intensity", comments="")  # fmt: skip
    np.save(d / "g.npy", pts)
    np.save(d / "h.npy", pts.astype(np.float32))
    return sorted(d.iterdir())


def test_every_format_round_trips_the_same_points(tmp_path: Path) -> None:
    pts = _points()
    files = _write_all(tmp_path, pts)
    assert len(files) == 8
    for f in files:
        got = read_points(f)
        assert got.dtype == np.float64 and got.shape == pts.shape, f.name
        np.testing.assert_array_equal(got, pts, err_msg=f.name)


def test_big_endian_binary_ply(tmp_path: Path) -> None:
    pts = _points(50)
    head = b"ply\nformat binary_big_endian 1.0\nelement vertex 50\nproperty double x\n"
    head += b"property double y\nproperty double z\nend_header\n"
    (tmp_path / "be.ply").write_bytes(head + pts.astype(">f8").tobytes())
    np.testing.assert_array_equal(read_points(tmp_path / "be.ply"), pts)


def _huge_headers(d: Path) -> list[Path]:
    n = 50_000_000
    (d / "huge.ply").write_bytes(
        f"ply\nformat binary_little_endian 1.0\nelement vertex {n}\nproperty float x\n"
        "property float y\nproperty float z\nend_header\n".encode()
    )
    (d / "huge.pcd").write_bytes(
        f"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH {n}\nHEIGHT 1\n"
        f"POINTS {n}\nDATA binary\n".encode()
    )
    with (d / "huge.npy").open("wb") as fh:  # a header announcing 50 M rows, no data
        np.lib.format.write_array_header_1_0(
            fh, {"descr": "<f4", "fortran_order": False, "shape": (n, 3)}
        )
    return [d / "huge.ply", d / "huge.pcd", d / "huge.npy"]


@pytest.mark.parametrize("kind", ["empty", "junk", "words", "huge", "truncated", "compressed"])
def test_bad_files_fail_with_one_line(tmp_path: Path, kind: str) -> None:
    files: list[Path] = []
    if kind == "empty":
        for s in (".ply", ".pcd", ".xyz", ".npy"):
            (tmp_path / f"e{s}").write_bytes(b"")
            files.append(tmp_path / f"e{s}")
    elif kind == "junk":
        rng = np.random.default_rng(1)
        for s in (".ply", ".pcd", ".xyz", ".csv", ".npy"):
            (tmp_path / f"j{s}").write_bytes(rng.integers(0, 256, 4000, dtype=np.uint8).tobytes())
            files.append(tmp_path / f"j{s}")
    elif kind == "words":
        (tmp_path / "w.xyz").write_text("1 2 3\nfour five six\n")
        files.append(tmp_path / "w.xyz")
    elif kind == "huge":
        files = _huge_headers(tmp_path)
    elif kind == "truncated":
        trimesh.PointCloud(_points()).export(tmp_path / "t.ply", encoding="binary")
        _pcd(tmp_path / "t.pcd", _points(), "binary")
        for f in (tmp_path / "t.ply", tmp_path / "t.pcd"):
            f.write_bytes(f.read_bytes()[:-100])
            files.append(f)
    else:
        _pcd(tmp_path / "c.pcd", _points(), "binary_compressed")
        files.append(tmp_path / "c.pcd")
    for f in files:
        with pytest.raises(InputError) as exc:
            read_points(f)
        msg = str(exc.value)
        assert "\n" not in msg and f.name in msg, msg
        if kind == "huge":
            assert f"more than {MAX_CLOUD_POINTS:,}" in msg


def _scene(d: Path, cloud: str, extra: str = "") -> Path:
    p = d / "s.yaml"
    p.write_text(
        "obstacles:\n"
        f"  - {{name: scan, type: pointcloud, file: {cloud}, resolution: 0.02{extra}}}\n"
        "task:\n  goal: {xyz: [0.5, 0.0, 0.5], rpy: [3.141592653589793, 0, 0]}\n"
    )
    return p


def test_scene_drops_non_finite_points_and_downsamples(tmp_path: Path) -> None:
    pts = np.vstack([_points(1000) + [1.0, 0, 0.5], [[np.nan, 0, 0], [0, np.inf, 0]]])
    np.save(tmp_path / "c.npy", pts)
    ob = load_scene(_scene(tmp_path, "c.npy")).obstacle("scan")
    assert ob.type == "pointcloud" and ob.cloud_counts == (1002, 2)
    assert ob.resolution == 0.02 and ob.points is not None
    keys = np.unique(np.floor((pts[:-2]) / 0.02), axis=0)
    assert len(ob.points) == len(keys) < 1000


@pytest.mark.parametrize(
    ("cloud", "extra", "field", "words"),
    [
        ("nope.ply", "", "obstacles[0].file", "file not found"),
        ("c.npy", ", scale: 2", "obstacles[0]", "scale"),
        ("c.npy", ", resolution: 0", "obstacles[0].resolution", ">= 0.001"),
        ("nan.npy", "", "obstacles[0].file", "no finite point"),
        ("c.obj", "", "obstacles[0].file", "unknown format"),
    ],
)
def test_scene_errors_name_the_field(tmp_path, cloud, extra, field, words) -> None:
    np.save(tmp_path / "c.npy", _points())
    np.save(tmp_path / "nan.npy", np.full((5, 3), np.nan))
    (tmp_path / "c.obj").write_text("v 0 0 0\n")
    text = _scene(tmp_path, cloud).read_text()
    if "resolution: 0," in extra or extra.startswith(", resolution"):
        text = text.replace(", resolution: 0.02", extra)
    else:
        text = text.replace("resolution: 0.02", "resolution: 0.02" + extra)
    (tmp_path / "s.yaml").write_text(text)
    with pytest.raises(SceneError) as exc:
        load_scene(tmp_path / "s.yaml")
    assert exc.value.field == field or str(exc.value).startswith(field)
    assert words in str(exc.value)


def test_cli_refuses_a_huge_cloud_in_one_line_with_exit_2(tmp_path: Path) -> None:
    _huge_headers(tmp_path)
    scene = _scene(tmp_path, "huge.ply")
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    run = subprocess.run(
        [sys.executable, "-m", "planner", "plan", str(scene), "--out", str(tmp_path / "o")],
        capture_output=True, text=True, env=env, timeout=300,
    )  # fmt: skip
    assert run.returncode == 2, run.stderr
    lines = [ln for ln in run.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "50,000,000 points" in lines[0], run.stderr
