"""scripts/bench_compile.py: its per-kernel compile accounting is consistent with numba's own.

The oracle is numba: the signatures the dispatchers hold, and that a second process on the same
cache compiles nothing (it loads instead).
"""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def _bench_compile():  # type: ignore[no-untyped-def]
    spec = importlib.util.spec_from_file_location(
        "bench_compile", REPO / "scripts" / "bench_compile.py"
    )
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.slow
def test_cold_then_warm_accounting(tmp_path: Path) -> None:
    bc = _bench_compile()
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), env.get("PYTHONPATH", "")])
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "cache")
    argv = ["plan", "--seed", "0", "--json"]
    cold = bc.run_child(env, argv, 0, False, REPO)
    comp = cold["compile"]
    top = "planner.robot.kernels_limits.joint_limit_sets"
    helper = "planner.robot.kernels_limits._canon"  # compiled inside joint_limit_sets
    assert comp[top]["n"] == 1 and comp[helper]["n"] == 1
    for c in comp.values():
        assert 0.0 < c["excl"] <= c["incl"] + 1e-9
    assert comp[helper]["incl"] < comp[top]["incl"]
    assert comp[top]["excl"] <= comp[top]["incl"] - comp[helper]["incl"] + 1e-6
    total = sum(c["excl"] for c in comp.values())
    assert total < cold["first_s"]  # exclusive times do not double-count nested compiles
    assert cold["loads"] == {}  # an empty cache: nothing loaded
    assert len(cold["signatures"][top]) == 1

    warm = bc.run_child(env, argv, 0, False, REPO)
    assert not any(name.startswith("planner") for name in warm["compile"])
    assert top in warm["loads"] and helper not in warm["loads"]  # helpers live in the callers
    assert warm["first_s"] < cold["first_s"]
