"""Tests of planning.search.smoothing, through the search with and without simplification."""

from __future__ import annotations

import numpy as np
from psi_maps import (
    check_path,
    quick,
    sine_map,
)

from planner.planning.search.psi_search import search_psi
from planner.planning.search.types import PsiPath


def test_smoothing_reduces_roughness() -> None:
    oracle = sine_map()
    raw = search_psi(oracle, quick(seed=4, simplify=False))
    smooth = search_psi(oracle, quick(seed=4, simplify=True))
    check_path(oracle, raw, quick(seed=4))
    check_path(oracle, smooth, quick(seed=4))

    def bending(p: PsiPath) -> float:
        # total turning of the slope, on a common grid
        g = p.densify(0.001)
        sl = np.diff(g.psi) / np.diff(g.s)
        return float(np.abs(np.diff(sl)).sum())

    assert bending(smooth) < 0.7 * bending(raw)
