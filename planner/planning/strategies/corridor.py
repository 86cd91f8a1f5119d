"""Ψ(s) inside the joining corridor of one configuration: grid seeds checked exactly, then OMPL."""

from __future__ import annotations

import logging
import time
from dataclasses import replace

import numpy as np

from planner.errors import NoPlanError
from planner.planning.maps.connectivity import Connectivity
from planner.planning.maps.feasibility import FeasibilityMap
from planner.planning.objectives.objective import CorridorOracle, Objective
from planner.planning.search.motion_check import MotionChecker
from planner.planning.search.types import FeasibilityOracle, PsiPath, SearchSettings

log = logging.getLogger(__name__)

__all__ = ["search_corridor", "seeded_path"]

#: Margin thresholds, as fractions of the grid optimum: the grid path is accepted at HIGH,
#: OMPL searches the region of margin >= LOW before falling back to feasibility alone.
HIGH, LOW = 0.9, 0.8
_POLY_ROUNDS = 12  # refinements of the corridor polyline


def seeded_path(
    oracle: FeasibilityOracle,
    settings: SearchSettings,
    s: np.ndarray,
    psi: np.ndarray,
    start_psi: float | None,
    name: str,
) -> PsiPath | None:
    """The polyline if it passes the exact check under `oracle` (smoothed under it), else None."""
    from planner.planning.search.smoothing import smooth_path

    t0 = time.perf_counter()
    psi = np.array(psi, dtype=float)
    if start_psi is not None:
        psi = psi + (start_psi - psi[0])  # the seed starts near start_psi: move it onto it
    checker = MotionChecker(oracle, settings)
    if not checker.path_ok(s, psi):
        return None
    if settings.simplify:
        s, psi = smooth_path(checker, s, psi)
    return PsiPath(s, psi, name, time.perf_counter() - t0, checker.count)


def search_corridor(
    fmap: FeasibilityMap,
    con: Connectivity,
    settings: SearchSettings,
    objective: Objective,
    *,
    start_psi: float | None = None,
    optimum: float = float("nan"),
    seed_path: PsiPath | None = None,
    deadline: float | None = None,
) -> PsiPath:
    """Ψ(s) from s = 0 to s = 1 inside the corridor of `con`, every state checked exactly.

    Margin objective with a positive grid optimum v (`bottleneck_dp`): the bottleneck grid
    path `seed_path` if it passes the exact check with margin >= 0.9 v (then smoothed under that
    threshold, so smoothing gives back at most a tenth of the margin); else OMPL in the region
    of margin >= 0.8 v. Then (and first for the length objective) OMPL in the corridor on
    feasibility alone with half the time left, and the corridor polyline of the sweep
    (`Connectivity.path`, for passages too narrow for sampling), and OMPL again with the rest.

    Args:
        fmap, con: the configuration's map and its (joined) connectivity.
        settings: search options; the time budget is `deadline` (default now + time_limit).
        objective: what to optimise.
        start_psi: Ψ at s = 0 [rad] or None.
        optimum: the grid optimum of the margin (nan: unknown).
        seed_path: the bottleneck grid path, or None.
        deadline: `time.perf_counter()` value by which to stop.

    Raises:
        NoPlanError: nothing found by the deadline.
    """
    from planner.planning.search.psi_search import search_psi

    if deadline is None:
        deadline = time.perf_counter() + float(settings.time_limit)

    def budget(frac: float) -> SearchSettings:
        left = deadline - time.perf_counter()
        return replace(settings, time_limit=max(frac * left, 0.05))

    if objective.type == "margin" and optimum > 0.0:
        high = CorridorOracle(fmap, con, objective, HIGH * optimum)
        if seed_path is not None:
            got = seeded_path(high, settings, seed_path.s, seed_path.psi, start_psi, "bottleneck")
            if got is not None:
                return got
        low = CorridorOracle(fmap, con, objective, LOW * optimum)
        try:
            return search_psi(low, budget(0.5), start_psi=start_psi)
        except NoPlanError:
            log.debug("no path with margin >= %.3f; feasibility alone", LOW * optimum)
    plain = CorridorOracle(fmap, con, objective, None)
    try:
        return search_psi(plain, budget(0.5), start_psi=start_psi)
    except NoPlanError:
        got = _corridor_polyline(fmap, con, settings, objective, start_psi)
        if got is not None:
            return got
    return search_psi(plain, budget(1.0), start_psi=start_psi)


def _corridor_polyline(
    fmap: FeasibilityMap,
    con: Connectivity,
    settings: SearchSettings,
    objective: Objective,
    start_psi: float | None,
) -> PsiPath | None:
    """The sweep's corridor polyline (`Connectivity.path`), refined until it passes the exact
    check: slices are added at the middle of every failing segment and the sweep is redone."""
    from planner.planning.maps.connectivity import analyse_connectivity

    for _ in range(_POLY_ROUNDS):
        poly = con.path()
        if poly is None:
            return None
        oracle = CorridorOracle(fmap, con, objective, None)
        s, psi = poly
        if start_psi is not None:
            psi = psi + (start_psi - psi[0])
        checker = MotionChecker(oracle, settings)
        bad = np.flatnonzero(~checker.segments_ok(s, psi))
        if bad.size == 0:
            return seeded_path(oracle, settings, s, psi, None, "corridor")
        mids = 0.5 * (s[bad] + s[bad + 1])
        mids = mids[np.diff(s)[bad] > 1e-6]
        if mids.size == 0:
            return None
        con, fmap = analyse_connectivity(
            fmap.with_slices(mids), con.max_dpsi_ds, start_psi=start_psi
        )
        if not con.joined:
            return None
    return None
