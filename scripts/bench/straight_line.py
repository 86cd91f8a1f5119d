"""Baseline for the (s, Ψ) search: hold the arm angle constant along the path."""

from __future__ import annotations

import math
import time

import numpy as np

from planner.core.angles import wrap_angle
from planner.errors import NoPlanError
from planner.planning.search.motion_check import MotionChecker
from planner.planning.search.types import FeasibilityOracle, PsiPath, SearchSettings, check_angle

__all__ = ["straight_line_psi"]


def straight_line_psi(
    oracle: FeasibilityOracle, psi0: float, settings: SearchSettings | None = None
) -> PsiPath:
    """Baseline: Ψ held at psi0 for all s, checked every settings.s_resolution.

    Args:
        oracle: the feasible set.
        psi0: the constant arm angle [rad].
        settings: only s_resolution is used.

    Returns:
        The constant curve (wrapped psi0) if every checked state is feasible.

    Raises:
        InputError: psi0 not finite.
        NoPlanError: s = the first s where the constant curve is infeasible (refined by
            bisection between the last feasible and the first infeasible sample).
    """
    settings = SearchSettings() if settings is None else settings
    p = wrap_angle(check_angle("psi0", psi0))
    t0 = time.perf_counter()
    checker = MotionChecker(oracle, settings)
    n = max(1, math.ceil(1.0 / settings.s_resolution - 1e-9))
    s = np.linspace(0.0, 1.0, n + 1)
    ok = checker.valid_batch(s, np.full(s.size, p))
    if ok.all():
        return PsiPath(
            s, np.full(s.size, p), "straight_line", time.perf_counter() - t0, checker.count
        )
    first = int(np.argmin(ok))
    s_fail = float(s[first])
    if first > 0:
        lo, hi = float(s[first - 1]), s_fail
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            if checker.valid(mid, p):
                lo = mid
            else:
                hi = mid
        s_fail = hi
    raise NoPlanError(
        f"psi0: constant arm angle {p:.6g} rad leaves the feasible set at s = {s_fail:.6f}",
        s=s_fail,
        reason="straight line infeasible",
    )
