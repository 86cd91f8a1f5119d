"""The feasible (s, Ψ) grid drawn on the map plot of a plan made without a feasibility map."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

#: Arm-angle cells of the display grid (1°).
PSI_CELLS = 360
#: Path-parameter cells when the plan has no margin grid to follow (1 % of s).
S_CELLS = 101


def feasible_grid(
    fmap: Any, scene: Any, robot: Any, margin_grid: Any = None
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]] | None:
    """Feasible cells (within the limits and collision-free) of a map that has no collision sets.

    A plan found by the map-free grid candidate carries a limits-only map; for its plot the
    collision-free states are checked on a grid (Ψ every 1°, s as the margin grid's, else every
    1 %), with the scene's collision model (C++ yes/no checks). Display only: not part of the
    plan or of planning_time_s.

    Returns:
        (s (K,), Ψ (N,) cell centres [rad], free (K, N)), or None when the map has its own
        collision-free sets (nothing to add).
    """
    if fmap is None or fmap.collision is not None:
        return None
    from planner.sets.collision import CollisionModel

    collision = CollisionModel.from_scene(scene, robot)
    s = np.asarray(margin_grid[0], dtype=float) if margin_grid is not None else None
    if s is None or s.ndim != 1 or s.size < 2:
        s = np.linspace(0.0, 1.0, S_CELLS)
    psi = -math.pi + (np.arange(PSI_CELLS) + 0.5) * (2.0 * math.pi / PSI_CELLS)
    S, P = np.meshgrid(s, psi, indexing="ij")
    checked = dataclasses.replace(fmap, collision=collision)
    free = np.asarray(checked.is_valid_batch(S.ravel(), P.ravel()), dtype=bool).reshape(S.shape)
    return np.asarray(s, dtype=np.float64), np.asarray(psi, dtype=np.float64), free
