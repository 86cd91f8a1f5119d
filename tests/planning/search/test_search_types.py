"""Tests of planning.search.types: settings validation, the oracle protocol, PsiPath."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import settings as hsettings
from hypothesis import strategies as st
from psi_maps import (
    ALGORITHMS,
    PI,
    sine_map,
    wrap,
)

from planner.errors import InputError
from planner.planning.search.types import (
    FeasibilityOracle,
    PsiPath,
    SearchSettings,
    available_algorithms,
)


def test_all_requested_algorithms_available() -> None:
    assert set(ALGORITHMS) <= set(available_algorithms())


def test_unknown_algorithm_lists_valid_ones() -> None:
    with pytest.raises(InputError) as info:
        SearchSettings(algorithm="RRTFoo")
    msg = str(info.value)
    assert "RRTFoo" in msg and "RRTConnect" in msg and "BITstar" in msg


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("time_limit", 0.0),
        ("time_limit", math.inf),
        ("max_dpsi_ds", -1.0),
        ("s_resolution", 0.0),
        ("psi_resolution", math.nan),
        ("seed", 1.5),
        ("seed", True),
        ("simplify", "yes"),
    ],
)
def test_bad_settings_rejected(field: str, value: object) -> None:
    with pytest.raises(InputError, match=field):
        SearchSettings(**{field: value})  # type: ignore[arg-type]


def test_settings_defaults() -> None:
    s = SearchSettings()
    assert (s.time_limit, s.algorithm, s.max_dpsi_ds) == (5.0, "RRTConnect", 20.0)
    assert (s.s_resolution, s.psi_resolution, s.simplify) == (0.005, 0.01, True)


def test_psipath_interpolation_and_densify() -> None:
    p = PsiPath(np.array([0.0, 0.5, 1.0]), np.array([3.0, 4.0, 2.0]), "x", 0.1, 7)
    assert p.psi_at(0.25) == pytest.approx(3.5)
    assert np.allclose(p.psi_at([0.0, 0.75, 1.0]), [3.0, 3.0, 2.0])
    assert np.allclose(p.psi_wrapped, wrap([3.0, 4.0, 2.0]))
    assert p.psi_wrapped.min() >= -PI and p.psi_wrapped.max() < PI
    d = p.densify(0.03)
    assert d.s[0] == 0.0 and d.s[-1] == 1.0
    assert np.diff(d.s).max() <= 0.03 + 1e-12
    assert np.all(np.isin(p.s, d.s))
    assert np.allclose(d.psi, p.psi_at(d.s))
    assert (d.planner_name, d.states_checked) == ("x", 7)
    assert not d.s.flags.writeable
    with pytest.raises(InputError):
        p.psi_at(1.5)


@pytest.mark.parametrize(
    ("s", "psi"),
    [
        ([0.0, 0.5, 0.5, 1.0], [0, 0, 0, 0]),
        ([0.0, 0.9], [0, 0]),
        ([0.1, 1.0], [0, 0]),
        ([0.0, 1.0], [0, np.nan]),
        ([0.0, 1.0], [0, 0, 0]),
    ],
)
def test_psipath_validation(s: list[float], psi: list[float]) -> None:
    with pytest.raises(InputError):
        PsiPath(np.array(s, dtype=float), np.array(psi, dtype=float))


def test_protocol_is_satisfied_by_test_oracle() -> None:
    assert isinstance(sine_map(), FeasibilityOracle)


@hsettings(deadline=None, max_examples=30)
@given(
    steps=st.lists(st.floats(1e-3, 1.0), min_size=1, max_size=12),
    psi=st.lists(st.floats(-20.0, 20.0), min_size=13, max_size=13),
    ds=st.floats(1e-3, 0.5),
)
def test_psipath_densify_keeps_the_curve(steps: list[float], psi: list[float], ds: float) -> None:
    s = np.concatenate([[0.0], np.cumsum(steps)])
    s /= s[-1]
    p = PsiPath(s, np.array(psi[: s.size]))
    d = p.densify(ds)
    assert np.diff(d.s).max() <= ds * (1 + 1e-9)
    assert np.all(np.isin(p.s, d.s))
    assert np.allclose(d.psi, p.psi_at(d.s), atol=1e-9)
    q = np.linspace(0.0, 1.0, 57)
    assert np.allclose(d.psi_at(q), p.psi_at(q), atol=1e-9)


def test_importing_the_search_and_its_settings_does_not_import_ompl() -> None:
    import subprocess
    import sys

    code = (
        "import sys\n"
        "import planner.planning.search.psi_search, planner.planning.search.smoothing\n"
        "from planner.planning.search.types import SearchSettings\n"
        "SearchSettings(algorithm='BITstar')\n"
        "print('ompl' in sys.modules)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    )
    assert out.stdout.strip() == "False"
