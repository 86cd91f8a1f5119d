"""Point-cloud obstacles in the 3-D view: the voxel centres, subsampled, as coloured points."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

#: Most points drawn per cloud (a seeded subsample beyond it keeps scene.html small).
MAX_VIEW_POINTS = 50_000


def view_points(ob: Any, limit: int = MAX_VIEW_POINTS) -> np.ndarray:
    """Up to `limit` of a point-cloud obstacle's voxel centres (K, 3), world frame [m]."""
    pts = np.asarray(ob.points, dtype=float)
    if len(pts) > limit:
        pts = pts[np.random.default_rng(0).choice(len(pts), limit, replace=False)]
    T = np.asarray(ob.placement, dtype=float)
    return np.asarray(pts @ T[:3, :3].T + T[:3, 3])


def draw_cloud(vis: Any, ob: Any, rgba: Sequence[float]) -> None:
    """Draw a point-cloud obstacle under ``obstacles/<name>`` of the meshcat visualizer."""
    import meshcat.geometry as mg

    pts = view_points(ob)
    colour = np.tile(np.asarray(rgba[:3], dtype=np.float32)[:, None], (1, len(pts)))
    geom = mg.PointsGeometry(np.ascontiguousarray(pts.T, dtype=np.float32), color=colour)
    size = float(ob.resolution or 0.01)
    vis["obstacles"][ob.name].set_object(mg.Points(geom, mg.PointsMaterial(size=size)))
