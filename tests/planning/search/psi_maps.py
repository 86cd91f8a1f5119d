"""Synthetic (s, Ψ) feasibility maps and an independent path check for the search tests."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from planner.planning.search.types import PsiPath, SearchSettings

PI = math.pi
ALGORITHMS = ("RRTConnect", "RRT", "RRTstar", "PRM", "KPIECE1", "BITstar")


def wrap(x: np.ndarray | float | list[float]) -> np.ndarray:
    """To [-pi, pi); values already inside are kept exactly (boundary states stay put)."""
    a = np.asarray(x, dtype=float)
    return np.where((a >= -PI) & (a < PI), a, (a + PI) % (2 * PI) - PI)


def arc_pieces(center: float, half_width: float) -> list[tuple[float, float]]:
    """[center - w, center + w] on the circle as pieces inside [-pi, pi]."""
    c = float(wrap(center))
    lo, hi = c - half_width, c + half_width
    if lo < -PI:
        return [(-PI, hi), (lo + 2 * PI, PI)]
    if hi > PI:
        return [(-PI, hi - 2 * PI), (lo, PI)]
    return [(lo, hi)]


class MapOracle:
    """A feasibility map given by a vectorised predicate valid(s, psi) and its end sets."""

    def __init__(
        self,
        valid: Callable[[np.ndarray, np.ndarray], np.ndarray],
        start: list[tuple[float, float]],
        goal: list[tuple[float, float]],
    ):
        self.valid = valid
        self.start = start
        self.goal = goal
        self.calls = 0

    def is_valid(self, s: float, psi: float) -> bool:
        self.calls += 1
        return bool(self.valid(np.array([s]), np.array([psi]))[0])

    def is_valid_batch(self, s: np.ndarray, psi: np.ndarray) -> np.ndarray:
        self.calls += len(s)
        return np.asarray(self.valid(np.asarray(s), np.asarray(psi)), dtype=bool)

    def start_set(self) -> list[tuple[float, float]]:
        return list(self.start)

    def goal_set(self) -> list[tuple[float, float]]:
        return list(self.goal)


def corridor(c: Callable[[np.ndarray], np.ndarray], w: float) -> MapOracle:
    """Ψ within w of c(s) (on the circle)."""

    def valid(s: np.ndarray, psi: np.ndarray) -> np.ndarray:
        return np.abs(wrap(psi - c(s))) <= w

    return MapOracle(
        valid,
        arc_pieces(float(c(np.array(0.0))), w),
        arc_pieces(float(c(np.array(1.0))), w),
    )


def sine_map(w: float = 0.3) -> MapOracle:
    return corridor(lambda s: 1.5 * np.sin(2 * PI * s), w)


def fork_map() -> MapOracle:
    """A trunk around Ψ = 0 forks at s = 0.25; the upper branch dead-ends at s = 0.8."""

    def valid(s: np.ndarray, psi: np.ndarray) -> np.ndarray:
        trunk = (s <= 0.32) & (np.abs(psi) <= 0.25)
        up = (s >= 0.25) & (s <= 0.8) & (np.abs(psi - 2.0 * (s - 0.25)) <= 0.25)
        down = (s >= 0.25) & (np.abs(psi + 2.0 * (s - 0.25)) <= 0.25)
        return trunk | up | down

    return MapOracle(valid, [(-0.25, 0.25)], [(-1.75, -1.25)])


def in_pieces(psi: float, pieces: list[tuple[float, float]], tol: float = 1e-9) -> bool:
    p = float(wrap(psi))
    return any(lo - tol <= p <= hi + tol for lo, hi in pieces)


def check_path(
    oracle: MapOracle,
    path: PsiPath,
    settings: SearchSettings,
    start_psi: float | None = None,
) -> None:
    """Independent dense check of a returned path against the map and the dΨ/ds bound."""
    s, psi = path.s, path.psi
    assert s.ndim == 1 and s.shape == psi.shape and s.size >= 2
    assert s[0] == 0.0 and s[-1] == 1.0
    assert np.all(np.diff(s) > 0.0)
    assert np.all(np.isfinite(psi))
    slope = np.abs(np.diff(psi)) / np.diff(s)
    assert slope.max() <= settings.max_dpsi_ds * (1 + 1e-9) + 1e-9
    # the contract: every state s_resolution / psi_resolution apart along each segment is valid
    for k in range(s.size - 1):
        n = max(
            1,
            math.ceil((s[k + 1] - s[k]) / settings.s_resolution - 1e-9),
            math.ceil(abs(psi[k + 1] - psi[k]) / settings.psi_resolution - 1e-9),
        )
        t = np.linspace(0.0, 1.0, n + 1)
        ss = s[k] + t * (s[k + 1] - s[k])
        pp = wrap(psi[k] + t * (psi[k + 1] - psi[k]))
        assert oracle.valid(ss, pp).all(), f"segment {k} leaves the map"
    # between those samples the curve stays within psi_resolution of the map
    fine = path.densify(0.1 * settings.s_resolution)
    d = settings.psi_resolution
    near = oracle.valid(fine.s, wrap(fine.psi))
    near |= oracle.valid(fine.s, wrap(fine.psi + d)) | oracle.valid(fine.s, wrap(fine.psi - d))
    assert near.all()
    if start_psi is None:
        assert in_pieces(psi[0], oracle.start)
    else:
        assert abs(float(wrap(psi[0] - start_psi))) < 1e-9
    assert in_pieces(psi[-1], oracle.goal)
    assert np.allclose(path.psi_wrapped, wrap(psi))


def quick(algorithm: str = "RRTConnect", **kw: object) -> SearchSettings:
    return SearchSettings(time_limit=float(kw.pop("time_limit", 2.0)), algorithm=algorithm, **kw)  # type: ignore[arg-type]
