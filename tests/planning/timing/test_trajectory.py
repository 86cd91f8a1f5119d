"""Tests for planning.timing.trajectory: the time law and the exact peak ratios of a spline."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import CubicSpline

from planner.planning.timing.trajectory import TimeLaw, Trajectory, peak_ratios

# iiwa14-like limits [rad/s], [rad/s²]
VEL = np.array([1.71, 1.71, 1.75, 2.27, 2.44, 3.14, 3.14])
ACC = np.array([8.57, 8.57, 8.74, 11.36, 12.23, 15.72, 15.72])


def _brute_force_peaks(path: CubicSpline, law: TimeLaw, n: int = 2001) -> tuple[float, float]:
    """Peaks by dense evaluation in s on every piece between knots and gridpoints (both ends)."""
    g = law.s_grid
    b = np.union1d(g, path.x)
    a, h = b[:-1], np.diff(b)
    stage = np.clip(np.searchsorted(g, a + 0.5 * h, side="right") - 1, 0, law.sdd.size - 1)
    s = a[:, None] + h[:, None] * np.linspace(0.0, 1.0, n)
    u = law.sdd[stage][:, None]
    x = np.maximum(law.sd[stage][:, None] ** 2 + 2.0 * u * (s - g[stage][:, None]), 0.0)
    d1 = path(s, 1)  # (pieces, n, dof)
    d2 = path(s, 2)
    dq = d1 * np.sqrt(x)[..., None]
    ddq = d2 * x[..., None] + d1 * u[..., None]
    return float(np.max(np.abs(dq) / VEL)), float(np.max(np.abs(ddq) / ACC))


@pytest.mark.slow
@settings(deadline=None, max_examples=15)
@given(seed=st.integers(0, 2**31 - 1), n_knots=st.integers(2, 40), n_grid=st.integers(3, 60))
def test_peak_ratios_match_brute_force(seed, n_knots, n_grid):
    """The closed-form peaks equal a dense per-piece search, for coarse and fine grids."""
    rng = np.random.default_rng(seed)
    s = np.sort(np.concatenate(([0.0, 1.0], rng.uniform(0.0, 1.0, n_knots))))
    q = np.cumsum(rng.normal(0.0, 0.3, (s.size, 7)), axis=0)
    path = CubicSpline(s, q, axis=0)
    grid = np.sort(np.concatenate(([0.0, 1.0], rng.uniform(0.0, 1.0, n_grid - 2))))
    sd = rng.uniform(0.2, 2.0, grid.size)
    sd[0] = sd[-1] = 0.0
    law = TimeLaw.from_speeds(grid, sd)
    rv, ra = peak_ratios(path, law, VEL, ACC)
    bv, ba = _brute_force_peaks(path, law)
    assert bv <= rv * (1 + 1e-9) and ba <= ra * (1 + 1e-9)
    assert bv >= rv * (1 - 1e-6) and ba >= ra * (1 - 1e-6)
    # plain time sampling never sees more than the exact peak
    dense = Trajectory.from_law(path, law, 20_000.0).max_violation(VEL, ACC)
    assert dense["velocity_ratio"] <= rv * (1 + 1e-9)
    assert dense["acceleration_ratio"] <= ra * (1 + 1e-9)


@pytest.mark.parametrize("seed", range(6))
def test_time_law_agrees_with_toppras_const_accel_parametrizer(seed: int) -> None:
    """TimeLaw.from_speeds is toppra's ParametrizeConstAccel: same stage accelerations, times and
    s(t), ṡ(t) (to 1e-9), on uniform and very uneven grids, rest-to-rest or not."""
    from toppra.parametrizer import ParametrizeConstAccel

    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 400))
    if seed % 2:
        grid = np.linspace(0.0, 1.0, n)
    else:
        grid = np.concatenate(([0.0], np.sort(rng.uniform(0.0, 1.0, n - 2)), [1.0]))
        grid = np.unique(grid)
    sd = rng.uniform(0.05, 3.0, grid.size)
    if seed < 4:
        sd[0] = sd[-1] = 0.0
    law = TimeLaw.from_speeds(grid, sd)
    ref = ParametrizeConstAccel(None, grid, sd)
    assert np.max(np.abs(law.t_grid - ref._ts)) < 1e-9
    assert np.max(np.abs(law.sdd - ref._us)) < 1e-9 * max(1.0, np.max(np.abs(ref._us)))
    assert abs(law.duration - ref.duration) < 1e-9
    t = np.linspace(0.0, law.duration, 501)
    s_ref, sd_ref, _ = ref._eval_params(t)
    s, sdot, _ = law(t)
    assert np.max(np.abs(s - s_ref)) < 1e-9
    assert np.max(np.abs(sdot - sd_ref)) < 1e-9


def test_acceleration_peak_inside_a_piece_is_found() -> None:
    """Fast twin of the slow brute-force test, for the vertex candidate: one cubic piece
    q = s³ - s timed from ṡ = 1 to 0.5 in one stage (s̈ = -3/8, x = ṡ² = 1 - 3/4 s) has
    q̈ = q'' x + q' s̈ = -45/8 s² + 6 s + 3/8, by hand: 3/8 and 3/4 at the ends, 79/40 = 1.975 at
    the vertex s = 8/15. A check of the ends and of the velocity's roots only reports 0.75."""
    s = np.array([0.0, 1 / 3, 2 / 3, 1.0])
    path = CubicSpline(s, (s**3 - s)[:, None], axis=0)
    law = TimeLaw.from_speeds(np.array([0.0, 1.0]), np.array([1.0, 0.5]))
    assert float(law.sdd[0]) == pytest.approx(-0.375, abs=1e-15)
    ss = np.array([0.0, 8 / 15, 1.0])
    ddq = path(ss, 2)[:, 0] * (1.0 - 0.75 * ss) + path(ss, 1)[:, 0] * -0.375
    assert ddq == pytest.approx([0.375, 1.975, 0.75], abs=1e-12)  # the hand derivation
    _, ra = peak_ratios(path, law, np.array([1e6]), np.array([1.0]))
    assert ra == pytest.approx(1.975, rel=1e-12)
