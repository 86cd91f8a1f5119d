"""Sinusoid solver cases the mutation run showed unpinned: the order of the degenerate cases.

`sinusoid_geq` documents its degenerate cases in order: a function whose amplitude is at most
``tol * |c|`` is a constant (full if c >= 0, else empty) *before* the tangency cases. For the
default tol = 1e-12 the constant case is implied by the tangency ones (|c| >= R / tol puts c far
outside [-R(1 + tol), R(1 - tol)]), so only a tolerance above (sqrt 5 - 1) / 2 ~ 0.618, where the
cases overlap, shows the documented order. Oracle: the documented rule itself, evaluated here.
"""

from __future__ import annotations

import math

import pytest

from planner.core.sinusoid import sinusoid_between, sinusoid_geq


@pytest.mark.parametrize("tol", [0.7, 0.9])
def test_constant_case_comes_first_with_a_wide_tolerance(tol: float) -> None:
    a, b = 0.6, -0.8  # R = 1
    c = -1.5  # R <= tol |c|: a constant, negative -> empty (the tangency case would give a point)
    assert math.hypot(a, b) <= tol * abs(c) and -1.0 - tol <= c <= -1.0 + tol
    assert sinusoid_geq(a, b, c, tol=tol).is_empty
    assert sinusoid_geq(a, b, -c, tol=tol).is_full
    # the same rule inside sinusoid_between: f - lo >= 0 with f - lo "constant" and negative
    assert sinusoid_between(a, b, 0.0, 1.5, 5.0, tol=tol).is_empty
