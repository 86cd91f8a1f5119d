"""Batched distances over joint vectors: clearance results, bounding-volume bounds, exact minima."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from planner.robot.ik import FloatArray


class Clearance(NamedTuple):
    """Minimum signed distances at a batch of configurations.

    Attributes:
        psi: (N,) arm angles [rad] (None for `CollisionModel.clearance_q`).
        distance: (N,) minimum signed distance over all checked pairs [m] (negative:
            penetration); +inf when no pair is checked.
        pair: per configuration, the names (link or obstacle) of the pair attaining it.
        obstacle_distance: (N,) minimum over robot-obstacle pairs [m] (+inf if none).
        self_distance: (N,) minimum over checked self pairs [m] (+inf if none).
        free: (N,) obstacle_distance >= margin and self_distance >= self_margin.
        pair_index: (N,) index into `CollisionModel.pairs` of the attaining pair (-1 if none).
        n_queries: coal distance queries this call made.
    """

    psi: FloatArray | None
    distance: FloatArray
    pair: tuple[tuple[str, str], ...]
    obstacle_distance: FloatArray
    self_distance: FloatArray
    free: NDArray[np.bool_]
    pair_index: NDArray[np.int64]
    n_queries: int = 0
