"""Tests of the OMPL (s, Ψ) search on synthetic feasibility maps."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import settings as hsettings
from hypothesis import strategies as st
from psi_maps import (
    ALGORITHMS,
    PI,
    MapOracle,
    check_path,
    corridor,
    fork_map,
    quick,
    sine_map,
)

from planner.errors import InputError, NoPlanError
from planner.planning.search.psi_search import SearchSettings, search_psi

REPO = Path(__file__).resolve().parents[3]


@pytest.mark.parametrize("algorithm", ALGORITHMS)
def test_sine_corridor(algorithm: str) -> None:
    oracle = sine_map()
    settings = quick(algorithm, seed=3)
    path = search_psi(oracle, settings)
    check_path(oracle, path, settings)
    assert path.planner_name == algorithm
    assert path.states_checked > 0 and path.planning_time_s > 0.0
    # the corridor's centre line passes 1.5 at s = 0.25 and -1.5 at s = 0.75
    assert path.psi_at(0.25) > 1.1 and path.psi_at(0.75) < -1.1


@pytest.mark.parametrize("simplify", [False, True])
def test_corridor_across_the_seam(simplify: bool) -> None:
    oracle = corridor(lambda s: PI - 0.5 + s, 0.3)
    settings = quick(seed=1, simplify=simplify)
    path = search_psi(oracle, settings, start_psi=PI - 0.5)
    check_path(oracle, path, settings, start_psi=PI - 0.5)
    # unwrapped: continuous through +pi, not a 2 pi jump back
    assert path.psi[-1] - path.psi[0] == pytest.approx(1.0, abs=0.31)
    assert path.psi.max() > PI
    assert np.abs(np.diff(path.psi)).max() < 1.0
    assert path.psi_wrapped.min() < -2.5 and path.psi_wrapped.max() > 2.5


def test_multi_turn_ramp_unwraps_and_respects_bound() -> None:
    # Ψ must climb 8 rad (more than a full turn) over s in [0, 1]
    oracle = corridor(lambda s: 8.0 * s, 0.2)
    settings = quick("RRT", seed=0, max_dpsi_ds=12.0)
    path = search_psi(oracle, settings, start_psi=0.0)
    check_path(oracle, path, settings, start_psi=0.0)
    assert path.psi[-1] - path.psi[0] == pytest.approx(8.0, abs=0.21)


def test_ramp_steeper_than_the_bound_has_no_plan() -> None:
    oracle = corridor(lambda s: 8.0 * s, 0.2)
    settings = quick(seed=0, max_dpsi_ds=6.0, time_limit=0.3)
    with pytest.raises(NoPlanError) as info:
        search_psi(oracle, settings, start_psi=0.0)
    assert info.value.reason == "no path found"
    # from the centre line at slope <= 6 the corridor (slope 8, half-width 0.2) is left where
    # 2 s = 0.2
    assert info.value.s == pytest.approx(0.1, abs=0.015)


@pytest.mark.parametrize("algorithm", ["RRTConnect", "KPIECE1"])
def test_fork_takes_the_branch_that_reaches_the_goal(algorithm: str) -> None:
    oracle = fork_map()
    settings = quick(algorithm, seed=2)
    path = search_psi(oracle, settings, start_psi=0.0)
    check_path(oracle, path, settings, start_psi=0.0)
    assert path.psi_at(0.7) < -0.5


def test_dead_end_branch_alone_reports_where_it_ends() -> None:
    fork = fork_map()

    def valid(s: np.ndarray, psi: np.ndarray) -> np.ndarray:
        # the lower branch only exists near the goal: reachable from s = 1 but not from s = 0
        return fork.valid(s, psi) & ((s <= 0.3) | (psi > 0.0) | (s >= 0.9))

    oracle = MapOracle(valid, fork.start, fork.goal)
    with pytest.raises(NoPlanError) as info:
        search_psi(oracle, quick(seed=0, time_limit=0.3), start_psi=0.0)
    assert info.value.reason == "no path found"
    assert 0.8 - 2 * SearchSettings().s_resolution <= info.value.s <= 0.8


def test_goal_set_the_oracle_rejects() -> None:
    fork = fork_map()
    oracle = MapOracle(fork.valid, fork.start, [(1.25, 1.75)])  # claims the dead end reaches s=1
    with pytest.raises(NoPlanError) as info:
        search_psi(oracle, quick(), start_psi=0.0)
    assert info.value.s == 1.0 and info.value.reason == "goal set infeasible"


@pytest.mark.parametrize("algorithm", ["RRTConnect", "BITstar", "PRM"])
def test_empty_slice_reports_its_s(algorithm: str) -> None:
    base = sine_map()

    def valid(s: np.ndarray, psi: np.ndarray) -> np.ndarray:
        return base.valid(s, psi) & ~((s >= 0.6) & (s <= 0.61))

    oracle = MapOracle(valid, base.start, base.goal)
    settings = quick(algorithm, seed=0, time_limit=0.3)
    with pytest.raises(NoPlanError) as info:
        search_psi(oracle, settings)
    assert info.value.reason == "no path found"
    assert 0.6 - 2 * settings.s_resolution <= info.value.s < 0.6
    assert "0.6" in str(info.value) or "0.59" in str(info.value)


def test_invalid_start_psi() -> None:
    oracle = sine_map()
    with pytest.raises(NoPlanError) as info:
        search_psi(oracle, quick(), start_psi=2.0)
    assert info.value.s == 0.0
    assert info.value.reason == "start_psi infeasible"
    assert "start_psi" in str(info.value)
    for bad in (math.nan, math.inf, "0.1", [0.1]):
        with pytest.raises(InputError, match="start_psi"):
            search_psi(oracle, quick(), start_psi=bad)  # type: ignore[arg-type]


def test_empty_end_sets() -> None:
    base = sine_map()
    with pytest.raises(NoPlanError) as info:
        search_psi(MapOracle(base.valid, [], base.goal), quick())
    assert info.value.s == 0.0
    with pytest.raises(NoPlanError) as info:
        search_psi(MapOracle(base.valid, base.start, []), quick())
    assert info.value.s == 1.0


def test_start_psi_is_kept() -> None:
    oracle = sine_map()
    settings = quick(seed=5)
    path = search_psi(oracle, settings, start_psi=-0.2)
    check_path(oracle, path, settings, start_psi=-0.2)
    assert path.psi[0] == pytest.approx(-0.2, abs=1e-12)


@pytest.mark.parametrize("algorithm", ["RRTConnect", "PRM", "RRTstar"])
def test_same_seed_same_path(algorithm: str) -> None:
    oracle = sine_map()
    a = search_psi(oracle, quick(algorithm, seed=11))
    b = search_psi(oracle, quick(algorithm, seed=11))
    c = search_psi(oracle, quick(algorithm, seed=12))
    assert np.array_equal(a.s, b.s) and np.array_equal(a.psi, b.psi)
    assert a.states_checked == b.states_checked
    assert not (a.s.shape == c.s.shape and np.array_equal(a.psi, c.psi))


def test_oracle_errors_propagate() -> None:
    base = sine_map()

    class Broken(MapOracle):
        def is_valid_batch(self, s: np.ndarray, psi: np.ndarray) -> np.ndarray:
            if np.any(s > 0.5):
                raise RuntimeError("map lookup failed")
            return super().is_valid_batch(s, psi)

    with pytest.raises(RuntimeError, match="map lookup failed"):
        search_psi(Broken(base.valid, base.start, base.goal), quick())

    class WrongShape(MapOracle):
        def is_valid_batch(self, s: np.ndarray, psi: np.ndarray) -> np.ndarray:
            return np.ones(len(s) + 1, dtype=bool)

    with pytest.raises(InputError, match="is_valid_batch"):
        search_psi(WrongShape(base.valid, base.start, base.goal), quick())


@hsettings(deadline=None, max_examples=6)
@given(
    amp=st.floats(0.0, 2.5),
    phase=st.floats(-PI, PI),
    width=st.floats(0.15, 0.6),
    seed=st.integers(0, 1000),
)
def test_random_corridors(amp: float, phase: float, width: float, seed: int) -> None:
    oracle = corridor(lambda s: phase + amp * np.sin(2 * PI * s), width)
    settings = quick(seed=seed)
    path = search_psi(oracle, settings)
    check_path(oracle, path, settings)


def test_ompl_log_level_restored_and_nothing_printed(capfd: pytest.CaptureFixture[str]) -> None:
    from ompl import util as ou

    level = ou.getLogLevel()
    search_psi(sine_map(), quick("KPIECE1", seed=0))
    with pytest.raises(NoPlanError):
        search_psi(corridor(lambda s: 8.0 * s, 0.2), quick(max_dpsi_ds=6.0, time_limit=0.1))
    assert ou.getLogLevel() == level
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_no_nanobind_leaks_in_subprocess() -> None:
    code = textwrap.dedent(
        """
        import numpy as np
        from planner.errors import NoPlanError
        from planner.planning.search.psi_search import SearchSettings, search_psi

        class M:
            def __init__(self, gap):
                self.gap = gap
            def is_valid_batch(self, s, psi):
                c = 1.5 * np.sin(2 * np.pi * s)
                ok = np.abs((psi - c + np.pi) % (2 * np.pi) - np.pi) <= 0.3
                return ok & ~((s >= self.gap) & (s <= self.gap + 0.01))
            def is_valid(self, s, psi):
                return bool(self.is_valid_batch(np.array([s]), np.array([psi]))[0])
            def start_set(self):
                return [(-0.3, 0.3)]
            def goal_set(self):
                return [(-0.3, 0.3)]

        for alg in ["RRTConnect", "RRT", "RRTstar", "PRM", "KPIECE1", "BITstar"]:
            search_psi(M(2.0), SearchSettings(time_limit=2.0, algorithm=alg))
            try:
                search_psi(M(0.6), SearchSettings(time_limit=0.1, algorithm=alg))
            except NoPlanError:
                pass
        print("done")
        """
    )
    env = dict(os.environ)
    env["PYTHONPATH"] = str(REPO) + os.pathsep + env.get("PYTHONPATH", "")
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=REPO,
        env=env,
        check=False,
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "done"  # nothing else printed (OMPL is silenced)
    assert "leaked" not in out.stderr
    assert out.stderr.strip() == ""


def test_algorithm_missing_from_the_bindings_is_reported_when_solving(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import planner.planning.search.psi_search as search

    settings = quick("PRM")  # accepted: PRM is a supported name
    monkeypatch.setattr(search, "available_algorithms", lambda: ("RRTConnect",))
    with pytest.raises(InputError, match="'PRM' is not in the installed OMPL bindings"):
        search_psi(sine_map(), settings)
