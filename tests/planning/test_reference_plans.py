"""The recorded plans: every shipped scene x objective type plans as it did (to 1e-12).

The reference, tests/data/reference_plans.npz, is written by scripts/record_plans.py (re-record
it only for an intended change of behaviour). Plans are deterministic: two runs in separate
processes (different hash seeds) agree bit for bit.
"""

from __future__ import annotations

import json
from functools import cache
from typing import Any

import numpy as np
import pytest
from record_plans import run, scene_names  # scripts/, on sys.path by tests/conftest.py

from planner.planning.search_types import OBJECTIVE_TYPES
from tests.conftest import DATA

REFERENCE = DATA / "reference_plans.npz"
TOL = 1e-12


@cache
def _reference() -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    with np.load(REFERENCE) as data:
        arrays = {k: data[k] for k in data.files}
    return json.loads(str(arrays.pop("meta"))), arrays


def test_every_scene_is_recorded() -> None:
    meta, _ = _reference()
    assert sorted(meta) == sorted(f"{s}/{k}" for s in scene_names() for k in OBJECTIVE_TYPES)


@pytest.mark.parametrize("kind", OBJECTIVE_TYPES)
@pytest.mark.parametrize("scene", scene_names())
def test_plan_matches_reference(scene: str, kind: str) -> None:
    meta, arrays = _reference()
    key = f"{scene}/{kind}"
    want = meta[key]
    got = run(scene, kind)
    assert got["ok"] == want["ok"], got.get("error", want.get("error"))
    if not want["ok"]:
        assert got["error"] == want["error"]
        return
    assert got["gc"] == want["gc"]
    assert got["path_gcs"] == want["path_gcs"]
    np.testing.assert_allclose(got["values"], want["values"], rtol=0, atol=TOL, equal_nan=True)
    assert abs(got["duration"] - want["duration"]) <= TOL
    for field in ("t", "q", "dq", "ddq"):
        ref = arrays[f"{key}/{field}"]
        assert got[field].shape == ref.shape, field
        np.testing.assert_allclose(got[field], ref, rtol=0, atol=TOL, err_msg=field)
