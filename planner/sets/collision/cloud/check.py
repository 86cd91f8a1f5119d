"""Yes/no checks of joint vectors against point clouds, compiled: the cloud half of `free_q`.

The C++ checks (`pin_world`) decide the primitive and mesh pairs; the pairs of a robot geometry
and a point cloud are decided here, over the same balls every distance query sees
(`cloud.CloudShape`), by `cloud.kernels.rows_clear`: per configuration and robot shape a
branch and bound that stops at the first ball within the required clearance. As in `pin_world`,
a pair counts as clear only when its distance exceeds the required clearance by `FREE_SLACK`,
so a configuration called free has every cloud pair above it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planner.core.types import FloatArray
from planner.sets.collision.cloud import CloudShape, shape_params
from planner.sets.collision.cloud.kernels import rows_clear
from planner.sets.collision.pairs import Pair

#: Extra clearance [m] demanded of every cloud pair (as `pin_world.FREE_SLACK`).
FREE_SLACK = 1e-5


class CloudCheck:
    """The robot-cloud pairs of a collision model, checked over joint vectors' placements.

    Args:
        shapes: the robot's coal shapes (objects 0..G-1).
        parts: the obstacle pieces (objects G..); pairs: the checked pairs.

    Attributes:
        pairs: indices of the pairs this check decides (every robot-cloud pair).
    """

    def __init__(self, shapes: Sequence[Any], parts: Sequence[Any], pairs: Sequence[Pair]) -> None:
        G = len(shapes)
        self.pairs = [
            i for i, p in enumerate(pairs)
            if p.kind == "obstacle" and isinstance(parts[p.b - G].geometry, CloudShape)
        ]  # fmt: skip
        self._groups: list[tuple[CloudShape, tuple[Any, ...]]] = []
        for k, part in enumerate(parts):
            if not isinstance(part.geometry, CloudShape):
                continue
            geo = [pairs[i].a for i in self.pairs if pairs[i].b == G + k]
            if not geo:
                continue
            params = [shape_params(shapes[g]) for g in geo]
            arrays = (
                np.array(geo, dtype=np.int64),
                np.array([p[0] for p in params], dtype=np.int64),
                np.array([p[1] for p in params], dtype=float).reshape(-1, 5),
                np.array([p[2] for p in params], dtype=float),
                np.array([p[3] for p in params], dtype=float).reshape(-1, 3),
            )
            self._groups.append((part.geometry, arrays))

    def __bool__(self) -> bool:
        return bool(self._groups)

    def free(self, X: FloatArray, margin: float, first_only: bool = False) -> NDArray[np.bool_]:
        """(N,) whether every cloud pair clears `margin` + FREE_SLACK [m] at the robot
        geometry placements X (N, G, 4, 4); with `first_only`, rows after the first one that
        does not are left True (checked in order, stopping there)."""
        X = np.ascontiguousarray(X, dtype=float)
        ok = np.ones(X.shape[0], dtype=bool)
        for shape, (geo, kind, dims, rho, off) in self._groups:
            rows = np.flatnonzero(ok)
            if rows.size == 0:
                break
            pts, lo, hi = shape.tree
            got = rows_clear(
                pts, lo, hi, shape.ball, shape.world_to_cloud[0], shape.world_to_cloud[1], X,
                geo, kind, dims, rho, off, float(margin) + FREE_SLACK, rows, first_only,
            )  # fmt: skip
            ok[rows[~got]] = False
            if first_only and not got.all():
                ok[rows[np.argmin(got)] + 1 :] = True
                break
        return ok
