"""OMPL search for an arm-angle curve Ψ(s) through a feasible (s, Ψ) map, s in [0, 1]."""

from __future__ import annotations

import logging
import math
import time
import traceback
from collections.abc import Sequence

import numpy as np

from planner.core.angles import wrap_angle
from planner.core.types import FloatArray
from planner.errors import InputError, NoPlanError
from planner.planning.maps.arcs import PI, TWO_PI, check_pieces, distance_to_set
from planner.planning.search.motion_check import MotionChecker
from planner.planning.search.ompl_backend import OmplProblem, import_ompl, sample_goal_states
from planner.planning.search.roadmap import query_roadmap, reached_front
from planner.planning.search.smoothing import smooth_path, unwrap_path
from planner.planning.search.types import (
    SUPPORTED_ALGORITHMS,
    FeasibilityOracle,
    PsiPath,
    SearchSettings,
    available_algorithms,
    check_angle,
)

__all__ = [
    "SUPPORTED_ALGORITHMS",
    "FeasibilityOracle",
    "PsiPath",
    "SearchSettings",
    "available_algorithms",
    "search_psi",
]

logger = logging.getLogger(__name__)

_MAX_STARTS = 16  # start states added to the problem when start_psi is None
_PRM_CHUNK = 50  # PRM growth iterations before the first roadmap query (doubles each time)
_SWEEP_STATES = 20_000  # oracle budget of the failure-point sweep


def _start_states(checker: MotionChecker, pieces: Sequence[tuple[float, float]]) -> list[float]:
    """Midpoints of the start pieces plus evenly spread extra points in wide pieces."""
    cand: list[float] = []
    for lo, hi in pieces:
        cand.append(0.5 * (lo + hi))
    for lo, hi in pieces:
        k = min(_MAX_STARTS, int((hi - lo) // 0.5))
        if k >= 2:
            cand.extend(np.linspace(lo, hi, k + 2)[1:-1].tolist())
    seen: list[float] = []
    for c in cand:
        if all(abs(wrap_angle(c - q)) > 1e-6 for q in seen):
            seen.append(c)
    seen = seen[: max(_MAX_STARTS, len(pieces))]
    ok = checker.valid_batch(np.zeros(len(seen)), np.asarray(seen, dtype=np.float64))
    return [float(wrap_angle(q)) for q, v in zip(seen, ok, strict=True) if v]


def _ompl_seed(seed: int, attempt: int) -> int:
    return 1 + (int(seed) * 1_000_003 + attempt * 7_919) % (2**31 - 2)


def search_psi(
    oracle: FeasibilityOracle,
    settings: SearchSettings | None = None,
    start_psi: float | None = None,
) -> PsiPath:
    """Find Ψ(s), s in [0, 1], inside the feasible map with |dΨ/ds| <= settings.max_dpsi_ds.

    OMPL searches the compound space R(s in [0, 1]) x SO2(Ψ) with a directed motion
    validator: a motion must strictly increase s, respect the dΨ/ds bound along the shortest
    arc, and pass the oracle at every state s_resolution / psi_resolution apart. The goal is
    s = 1 with Ψ in ``oracle.goal_set()``. Failed attempts restart with derived seeds until the
    time limit. The path is then simplified (OMPL's PathSimplifier, greedy shortcutting and
    projected Laplacian smoothing, each step re-verified) and re-checked densely; if the
    smoothed path fails the check, the verified planner path is returned instead.

    Planner notes: PRM's solve() runs a C++ thread that calls the Python validators without
    the GIL (a dead-lock), so its roadmap is grown in this thread in chunks of iterations and
    queried here (edges oriented by s, Dijkstra). RRT* stops a fixed number of iterations after
    its first solution and BIT* at its first solution, so that results repeat for a seed.

    Not thread-safe: OMPL's log level and RNG seed are process-global.

    Args:
        oracle: the feasible set (see :class:`FeasibilityOracle`).
        settings: search options (default :class:`SearchSettings()`).
        start_psi: Ψ at s = 0 [rad]; None lets the search start anywhere in ``start_set()``.

    Returns:
        The curve, Ψ unwrapped, from s = 0 to s = 1.

    Raises:
        InputError: bad start_psi, a malformed oracle answer, or an algorithm the installed OMPL
            bindings lack.
        NoPlanError: start_psi infeasible (s = 0), empty start set (s = 0) or goal set (s = 1),
            or no path within the time limit (reason ``no path found``; s = the largest s
            reachable from the start: the planners' furthest vertex connected to a start state,
            extended by a grid sweep of the dΨ/ds cone to where the feasible set pinches off).
    """
    settings = SearchSettings() if settings is None else settings
    if not isinstance(settings, SearchSettings):
        raise InputError(f"settings: expected SearchSettings, got {type(settings).__name__}")
    if settings.algorithm not in available_algorithms():
        raise InputError(
            f"algorithm: {settings.algorithm!r} is not in the installed OMPL bindings (they "
            f"offer: {', '.join(available_algorithms()) or 'none'})"
        )
    t0 = time.perf_counter()
    checker = MotionChecker(oracle, settings)
    goal_pieces = check_pieces(oracle.goal_set(), "goal_set")
    if start_psi is not None:
        psi0 = wrap_angle(check_angle("start_psi", start_psi))
        if not checker.valid(0.0, psi0):
            raise NoPlanError(
                f"start_psi: {float(start_psi):.6g} rad is not feasible at s = 0",
                s=0.0,
                reason="start_psi infeasible",
            )
        starts = [psi0]
    else:
        start_pieces = check_pieces(oracle.start_set(), "start_set")
        starts = _start_states(checker, start_pieces)
        if not starts:
            raise NoPlanError(
                "start_set: no feasible arm angle at s = 0", s=0.0, reason="empty start set"
            )
    if not goal_pieces:
        raise NoPlanError(
            "goal_set: no feasible arm angle at s = 1", s=1.0, reason="empty goal set"
        )
    goal_samples = sample_goal_states(checker, goal_pieces)
    if goal_samples.size == 0:
        raise NoPlanError(
            "goal_set: the oracle rejects every sampled goal state at s = 1",
            s=1.0,
            reason="goal set infeasible",
        )

    _, _, ou = import_ompl()
    old_level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)
    try:
        found, s_reached = _run_attempts(checker, settings, starts, goal_pieces, goal_samples, t0)
    finally:
        ou.setLogLevel(old_level)
    if checker.error is not None:
        err = checker.error
        checker.error = None
        if err.__traceback__ is not None:
            # The callback frames hold OMPL objects; keep the lines, drop the locals.
            traceback.clear_frames(err.__traceback__)
        raise err
    if found is None:
        raise NoPlanError(
            f"search: no path found by {settings.algorithm} within {settings.time_limit:g} s; "
            f"furthest s reached {s_reached:.4f}",
            s=s_reached,
            reason="no path found",
        )
    s_out, psi_out = found
    if settings.simplify:
        s_out, psi_out = smooth_path(checker, s_out, psi_out)
    return PsiPath(s_out, psi_out, settings.algorithm, time.perf_counter() - t0, checker.count)


def _run_attempts(
    checker: MotionChecker,
    settings: SearchSettings,
    starts: list[float],
    goal_pieces: list[tuple[float, float]],
    goal_samples: FloatArray,
    t0: float,
) -> tuple[tuple[FloatArray, FloatArray] | None, float]:
    """Planner attempts until a verified path or the deadline; returns (path, s reached).

    Each attempt gets half the remaining time (all of it when little is left) and a seed derived
    from settings.seed. PRM keeps one roadmap and is queried after chunks of growth that
    double in size.
    """
    _, _, ou = import_ompl()
    deadline = t0 + float(settings.time_limit)
    front_s: list[FloatArray] = []
    front_psi: list[FloatArray] = []
    attempt = 0
    while attempt == 0 or time.perf_counter() < deadline:
        ou.RNG.setSeed(_ompl_seed(settings.seed, attempt))
        checker.best_motion = (0.0, starts[0])
        problem = OmplProblem(checker, settings, starts, goal_pieces, goal_samples)
        try:
            chunk = _PRM_CHUNK
            while True:
                remaining = deadline - time.perf_counter()
                budget = remaining if remaining < 0.2 or problem.roadmap_only else 0.5 * remaining
                exact = problem.solve(budget, chunk)
                chunk *= 2
                if checker.error is not None:
                    return None, 0.0
                path = _extract(problem, checker, settings, starts, goal_pieces, exact)
                if path is not None:
                    logger.debug("%s: path in attempt %d", settings.algorithm, attempt)
                    return path, 1.0
                if not problem.roadmap_only or time.perf_counter() >= deadline:
                    break
            if problem.has_graph:
                g = problem.graph()
                src = g.starts if g.starts.size else g.connect_starts(checker, starts)
                fs, fp = reached_front(g, src)
            else:
                fs = np.array([checker.best_motion[0]])
                fp = np.array([checker.best_motion[1]])
            front_s.append(fs)
            front_psi.append(fp)
        finally:
            problem.close()
            del problem
        attempt += 1
    seeds_s = np.concatenate(front_s) if front_s else np.zeros(0)
    seeds_p = np.concatenate(front_psi) if front_psi else np.zeros(0)
    if seeds_s.size == 0:
        seeds_s, seeds_p = np.zeros(len(starts)), np.asarray(starts, dtype=np.float64)
    return None, _sweep(checker, seeds_s, seeds_p)


def _extract(
    problem: OmplProblem,
    checker: MotionChecker,
    settings: SearchSettings,
    starts: list[float],
    goal_pieces: list[tuple[float, float]],
    exact: bool,
) -> tuple[FloatArray, FloatArray] | None:
    """A verified (s, Ψ unwrapped) path from the planner's answer, or None."""
    raw: tuple[FloatArray, FloatArray] | None = None
    if exact:
        s, p = problem.solution_states()
        if s.size >= 2 and np.all(np.diff(s) > 0.0):
            raw = (s, p)
    if raw is None and (exact or problem.roadmap_only) and problem.has_graph:
        # A roadmap (PRM), or a planner path that is not monotone in s: search the planner's
        # graph with its edges oriented towards increasing s.
        g = problem.graph()
        src = g.starts if g.starts.size else g.connect_starts(checker, starts)
        raw = query_roadmap(g, checker, src, goal_pieces)
    if raw is None:
        return None
    s, p = raw
    if s[0] != 0.0 or s[-1] != 1.0 or distance_to_set(wrap_angle(p[-1]), goal_pieces) > 1e-9:
        return None
    psi = unwrap_path(s, p)
    if not checker.path_ok(s, psi):
        return None
    if settings.simplify:
        try:
            s2, p2 = problem.simplified(s, p)
        except Exception:  # the simplifier is an optional improvement
            logger.debug("PathSimplifier failed", exc_info=True)
        else:
            if (
                s2.size >= 2
                and s2[0] == 0.0
                and s2[-1] == 1.0
                and np.all(np.diff(s2) > 0.0)
                and distance_to_set(wrap_angle(p2[-1]), goal_pieces) <= 1e-9
            ):
                psi2 = unwrap_path(s2, p2)
                if checker.path_ok(s2, psi2):
                    return s2, psi2
    return s, psi


def _sweep(checker: MotionChecker, seed_s: FloatArray, seed_psi: FloatArray) -> float:
    """Largest s a grid sweep of the dΨ/ds cone reaches from the seed states.

    Propagates a reachable-Ψ mask (cells of psi_resolution or coarser, dilated by at most the
    dΨ/ds bound per step) forward in steps of s_resolution until it dies out, reaches s = 1 or
    has used _SWEEP_STATES oracle states past the last seed; only cells in the mask are
    checked. Used only to locate a failure: it extends the planner's furthest vertices to where
    the feasible set actually pinches off.
    """
    if seed_s.size == 0:
        return 0.0
    h = checker.s_res
    # cells of psi_resolution, or of half the Ψ reach of one step if that is coarser
    n_psi = max(8, math.ceil(TWO_PI / max(checker.psi_res, 0.5 * checker.max_dpsi * h)))
    cell = TWO_PI / n_psi
    grid_psi = np.asarray(-PI + (np.arange(n_psi) + 0.5) * cell, dtype=np.float64)
    reach = math.floor(checker.max_dpsi * h / cell + 1e-9)  # never faster than the bound
    k_seed = np.floor(seed_s / h + 1e-9).astype(np.int64)
    c_seed = np.floor((wrap_angle(seed_psi) + PI) / cell).astype(np.int64) % n_psi
    k_first, k_last = int(k_seed.min()), int(k_seed.max())
    mask = np.zeros(n_psi, dtype=bool)
    best = float(seed_s.max())
    used = 0
    for k in range(k_first, math.ceil(1.0 / h - 1e-9) + 1):
        if k > k_first and reach > 0:
            grown = mask.copy()
            for r in range(1, min(reach, n_psi) + 1):
                grown |= np.roll(mask, r) | np.roll(mask, -r)
            mask = grown
        mask[c_seed[k_seed == k]] = True
        s_k = min(1.0, k * h)
        idx = np.flatnonzero(mask)
        if idx.size:
            ok = checker.valid_batch(np.full(idx.size, s_k), grid_psi[idx])
            mask[idx[~ok]] = False
            used += idx.size
        if mask.any():
            best = max(best, s_k)
        elif k >= k_last:
            break
        if used > _SWEEP_STATES and k >= k_last:
            break
    return min(1.0, best)
