"""The one angle wrap: `wrap_angle` (scalar and array paths) and its compiled twin agree bit for
bit, on the ±pi edges too, and keep the contract (range [-pi, pi), values inside unchanged)."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from planner.core.angle_kernels import wrap_angle_kernel
from planner.core.angles import PI, TWO_PI, wrap_angle

EDGES = [
    PI,
    -PI,
    np.nextafter(PI, 0.0),
    np.nextafter(PI, 4.0),
    np.nextafter(-PI, 0.0),
    np.nextafter(-PI, -4.0),
    3 * PI,
    -3 * PI,
    TWO_PI,
    -TWO_PI,
    np.nextafter(TWO_PI, 0.0),
    -1e-300,
    1e-300,
    0.0,
    -0.0,
    1e16,
    -1e16,
]


def _same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or a == b


def _check(x: float) -> None:
    w = wrap_angle(float(x))
    assert _same(w, wrap_angle_kernel(float(x)))
    assert _same(w, float(wrap_angle(np.array([x]))[0]))
    if not math.isfinite(x):
        assert math.isnan(w)
        return
    assert -PI <= w < PI
    if -PI <= x < PI:
        assert w == x  # bit for bit: nothing that needs no wrapping is perturbed
    else:
        k = round((x - w) / TWO_PI)
        assert abs(x - w - k * TWO_PI) <= 1e-15 * max(1.0, abs(x)) * 8


def test_edges() -> None:
    for x in [*EDGES, math.inf, -math.inf, math.nan]:
        _check(float(x))
    assert wrap_angle(PI) == -PI and wrap_angle_kernel(PI) == -PI


@given(st.floats(allow_nan=True, allow_infinity=True))
def test_any_float(x: float) -> None:
    _check(x)


@given(st.integers(-50, 50), st.sampled_from([-1, 0, 1]), st.integers(0, 3))
def test_near_multiples_of_pi(k: int, side: int, ulps: int) -> None:
    x = k * PI
    for _ in range(ulps):
        x = float(np.nextafter(x, side * math.inf)) if side else x
    _check(x)


def test_array_path_equals_scalar_path() -> None:
    rng = np.random.default_rng(3)
    x = np.concatenate([rng.uniform(-20.0, 20.0, 2000), np.array(EDGES, dtype=float)])
    got = wrap_angle(x)
    assert got.dtype == np.float64 and got.shape == x.shape
    assert all(_same(float(g), wrap_angle(float(v))) for g, v in zip(got, x, strict=True))
