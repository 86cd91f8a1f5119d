"""Scene ``pointcloud`` obstacles: the file read, non-finite points dropped, voxel downsampling."""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import numpy as np

from planner.app.scene.pointcloud_files import read_points
from planner.core.schema import as_number, fail, join_field, resolve_file
from planner.errors import InputError
from planner.sets.voxels import voxel_centres

log = logging.getLogger(__name__)

__all__ = ["DEFAULT_RESOLUTION_M", "RESOLUTION_RANGE_M", "parse_pointcloud"]

#: Voxel side [m] when ``resolution`` is omitted.
DEFAULT_RESOLUTION_M = 0.01
#: Accepted ``resolution`` [m].
RESOLUTION_RANGE_M = (1e-3, 1.0)


def parse_pointcloud(data: Any, f: str, base_dir: Path) -> dict[str, Any]:
    """The `Obstacle` fields of a ``pointcloud`` obstacle mapping ``data`` at field ``f``.

    Returns:
        ``file``, ``resolution`` [m], ``points`` (voxel centres (M, 3), cloud frame [m]) and
        ``cloud_counts`` (points in the file, non-finite points dropped).

    Raises:
        SceneError: naming ``<f>.file`` (unreadable, malformed, too large, no finite point) or
            ``<f>.resolution`` (out of range).
    """
    path = resolve_file(data["file"], join_field(f, "file"), base_dir)
    raw = data.get("resolution")
    lo, hi = RESOLUTION_RANGE_M
    res = DEFAULT_RESOLUTION_M if raw is None else as_number(
        raw, join_field(f, "resolution"), ge=lo, le=hi
    )  # fmt: skip
    try:
        pts = read_points(path)
    except InputError as exc:
        fail(join_field(f, "file"), str(exc))
    finite = np.all(np.isfinite(pts), axis=1)
    n, bad = int(pts.shape[0]), int((~finite).sum())
    if bad:
        log.warning("%s: %d of %d points are not finite (dropped)", path.name, bad, n)
        pts = pts[finite]
    if not len(pts):
        fail(join_field(f, "file"), f"point cloud {path.name}: no finite point (of {n:,})")
    big = float(np.max(np.abs(pts)))
    if big > 1e4:
        fail(
            join_field(f, "file"),
            f"point cloud {path.name} reaches {big:.3g} m from its origin (at most 1e4 m)",
        )
    centres = voxel_centres(pts, res)
    log.debug("%s: %d points -> %d voxels of %g m", path.name, n, len(centres), res)
    return {"file": path, "resolution": res, "points": centres, "cloud_counts": (n, bad)}


def cloud_summary(obstacles: Any) -> dict[str, dict[str, Any]]:
    """summary.json's ``point_clouds``: per point-cloud obstacle, the points in its file, the
    non-finite ones dropped, the voxels kept and the resolution [m] (empty without clouds)."""
    out: dict[str, dict[str, Any]] = {}
    for ob in obstacles:
        if ob.type == "pointcloud" and ob.points is not None:
            n, bad = ob.cloud_counts or (len(ob.points), 0)
            out[ob.name] = {
                "points": int(n),
                "non_finite_dropped": int(bad),
                "voxels": len(ob.points),
                "resolution_m": ob.resolution,
            }
    return out
