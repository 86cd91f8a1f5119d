"""toppra's run on a joint spline: the scaled geometric path it sees, the quiet logger, the
time law it returns (`TimeLaw`), and the checks before it (position limits, duration estimate)."""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Iterator
from typing import Any

import numpy as np
from scipy.interpolate import CubicSpline

from planner.core.types import FloatArray
from planner.errors import InputError, NoPlanError
from planner.planning.timing.time_law import TimeLaw, quadratic_roots

__all__ = [
    "POSITION_TOL",
    "TOPPRA_LOG_LEVEL",
    "ScaledPath",
    "check_position_limits",
    "duration_estimate",
    "quiet_toppra",
    "run_toppra",
]

#: Tolerance [rad] on the spline staying inside the position limits.
POSITION_TOL = 1e-9
#: Level the ``toppra`` logger is held at while toppra runs (it logs every call at INFO/WARNING).
TOPPRA_LOG_LEVEL = logging.ERROR


class ScaledPath:
    """toppra geometric path q(σ) = spline(s0 + σ / c) on σ in [0, c (s1 - s0)] (chain rule)."""

    def __init__(self, spline: CubicSpline, s0: float, c: float, sigma_end: float) -> None:
        self._spline = spline
        self._s0 = s0
        self._c = c
        self._end = sigma_end

    def __call__(self, sigma: Any, order: int = 0) -> FloatArray:
        s = self._s0 + np.asarray(sigma, dtype=float) / self._c
        out: FloatArray = self._spline(s, order) * self._c ** (-order)
        return out

    @property
    def dof(self) -> int:
        return int(self._spline.c.shape[2])

    @property
    def path_interval(self) -> FloatArray:
        return np.array([0.0, self._end])

    @property
    def waypoints(self) -> None:
        return None


@contextlib.contextmanager
def quiet_toppra() -> Iterator[None]:
    """Hold the ``toppra`` logger at ERROR while toppra runs, then restore its level."""
    logger = logging.getLogger("toppra")
    old = logger.level
    logger.setLevel(TOPPRA_LOG_LEVEL)
    try:
        yield
    finally:
        logger.setLevel(old)


def run_toppra(
    path: CubicSpline, grid: FloatArray, vel: FloatArray, acc: FloatArray, c: float
) -> TimeLaw:
    """Run TOPP-RA on the spline over ``grid`` and return the time law in s units."""
    from planner.planning.timing.toppra_import import import_toppra

    toppra = import_toppra()  # local: slow for users who never time paths

    s0, s1 = float(grid[0]), float(grid[-1])
    scale = c / (s1 - s0)
    sigma = (grid - s0) * scale
    sigma[-1] = c  # exact: toppra compares the last gridpoint with path_interval[1]
    tpath = ScaledPath(path, s0, scale, c)
    constraints = [
        toppra.constraint.JointVelocityConstraint(np.column_stack((-vel, vel))),
        toppra.constraint.JointAccelerationConstraint(
            np.column_stack((-acc, acc)),
            discretization_scheme=toppra.constraint.DiscretizationType.Interpolation,
        ),
    ]
    try:
        with quiet_toppra():
            algo = toppra.algorithm.TOPPRA(
                constraints,
                tpath,
                gridpoints=sigma,
                solver_wrapper="seidel",
                parametrizer="ParametrizeConstAccel",
            )
            _, sd_vec, _ = algo.compute_parameterization(0.0, 0.0)
            code = algo.problem_data.return_code
    except Exception as exc:  # toppra raises assorted ValueError/AssertionError/ToppraError
        raise NoPlanError(
            f"toppra failed: {type(exc).__name__}: {exc}", reason="time parameterization failed"
        ) from exc
    ok = code == toppra.algorithm.ParameterizationReturnCode.Ok
    if not ok or sd_vec is None or not np.all(np.isfinite(sd_vec)):
        raise NoPlanError(
            f"toppra found no time parameterization ({code})",
            reason="time parameterization failed",
        )
    sd = np.asarray(sd_vec, dtype=float) / scale
    sd[0] = sd[-1] = 0.0  # rest to rest (toppra returns these up to its 1e-8 tolerances)
    try:
        return TimeLaw.from_speeds(grid, sd)
    except InputError as exc:
        raise NoPlanError(
            f"toppra returned an unusable profile: {exc}", reason="time parameterization failed"
        ) from exc


def duration_estimate(variation: FloatArray, vel: FloatArray, acc: FloatArray) -> float:
    """Slowest joint's trapezoid time over its total variation [s] (a lower bound, > 0)."""
    d = variation
    trap = np.where(d > vel * vel / acc, d / vel + vel / acc, 2.0 * np.sqrt(d / acc))
    return float(np.max(trap))


def check_position_limits(path: CubicSpline, lo: FloatArray, hi: FloatArray) -> None:
    """Raise NoPlanError if the spline leaves [lo, hi] by more than `POSITION_TOL` anywhere."""
    x = path.x
    h = np.diff(x)[:, None]
    c3, c2, c1 = path.c[0], path.c[1], path.c[2]
    r1, r2 = quadratic_roots(3.0 * c3, 2.0 * c2, c1)
    sig = [np.zeros_like(c1), np.broadcast_to(h, c1.shape), r1, r2]
    worst = np.full(c1.shape, -np.inf)
    where = np.zeros(c1.shape)
    for sg in sig:
        sg = np.clip(np.nan_to_num(sg, nan=0.0, posinf=0.0, neginf=0.0), 0.0, h)
        val = path.c[3] + sg * (c1 + sg * (c2 + sg * c3))
        excess = np.maximum(lo - val, val - hi)
        better = excess > worst
        worst = np.where(better, excess, worst)
        where = np.where(better, x[:-1, None] + sg, where)
    bad = worst > POSITION_TOL
    if np.any(bad):
        seg_bad = np.any(bad, axis=1)
        i = int(np.argmax(seg_bad))
        j = int(np.argmax(np.where(bad[i], worst[i], -np.inf)))
        s_bad = float(where[i, j])
        raise NoPlanError(
            f"joint {j + 1} leaves its limits [{lo[j]:.6g}, {hi[j]:.6g}] by {worst[i, j]:.3g} rad "
            f"at s={s_bad:.6g} (the spline through the waypoints overshoots)",
            s=s_bad,
            reason="joint limits",
        )
