"""The recorded plans: every shipped scene x objective type plans as it did (to 1e-12).

The reference, tests/data/reference_plans.npz, is written by scripts/record_plans.py (re-record
it only for an intended change of behaviour). The plans are re-made the same way, by the script
in a fresh process: two such runs (different hash seeds) agree bit for bit, but a plan can
depend on what the process planned before at the 1e-11 level (paper_fig27 with the length
objective after test_follow's plan of the same scene), so the comparison does not re-plan inside
the test process. The last digits of a plan move with the numerical libraries (at the declared
lower bounds, numpy 2.2, scipy 1.14.1 and toppra 0.6.3, the default scene's duration moves by
5e-9 s): with the versions the reference was recorded with (`record_plans.numeric_versions`)
plans must agree to 1e-12, with others to 1e-6, still far below any change of behaviour (the
angle-wrap change moved the shelf margin plan's duration by 0.07 s). The runs have a 60 s
search time limit (`record_plans.TIME_LIMIT`): with the
scenes' 5 s, the default scene's length objective ran out of time on a loaded machine (load 6 on
two cores), and the same seed with more time gives the same plan.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from record_plans import numeric_versions, scene_names  # scripts/, on sys.path by conftest

import planner
from planner.planning.search.types import OBJECTIVE_TYPES
from tests.conftest import DATA, REPO

REFERENCE = DATA / "reference_plans.npz"
#: Agreement with the reference under the recorded library versions, and under any others.
TOL_SAME, TOL_OTHER = 1e-12, 1e-6
Plans = tuple[dict[str, Any], dict[str, np.ndarray]]


def _load(path: Path) -> Plans:
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    arrays.pop("versions", None)
    return json.loads(str(arrays.pop("meta"))), arrays


def _tolerance() -> float:
    with np.load(REFERENCE) as data:
        recorded = json.loads(str(data["versions"])) if "versions" in data.files else None
    return TOL_SAME if recorded == numeric_versions() else TOL_OTHER


TOL = _tolerance()


@pytest.fixture(scope="module")
def plans(tmp_path_factory: pytest.TempPathFactory) -> tuple[Plans, Plans]:
    """(reference, the plans of this tree, made now by scripts/record_plans.py)."""
    out = tmp_path_factory.mktemp("plans") / "plans.npz"
    env = dict(os.environ)
    tree = str(Path(planner.__file__).resolve().parents[1])  # the planner under test
    env["PYTHONPATH"] = os.pathsep.join([tree, *filter(None, [env.get("PYTHONPATH")])])
    script = REPO / "scripts" / "record_plans.py"
    subprocess.run(
        [sys.executable, str(script), "--out", str(out)], env=env, check=True, capture_output=True
    )
    return _load(REFERENCE), _load(out)


def test_every_scene_is_recorded(plans: tuple[Plans, Plans]) -> None:
    (meta, _), (got, _) = plans
    want = sorted(f"{s}/{k}" for s in scene_names() for k in OBJECTIVE_TYPES)
    assert sorted(meta) == want and sorted(got) == want


@pytest.mark.parametrize("kind", OBJECTIVE_TYPES)
@pytest.mark.parametrize("scene", scene_names())
def test_plan_matches_reference(plans: tuple[Plans, Plans], scene: str, kind: str) -> None:
    (meta, ref), (meta_now, now) = plans
    key = f"{scene}/{kind}"
    want, got = meta[key], meta_now[key]
    assert got["ok"] == want["ok"], got.get("error", want.get("error"))
    if not want["ok"]:
        assert got["error"] == want["error"]
        return
    assert got["gc"] == want["gc"]
    assert got["path_gcs"] == want["path_gcs"]
    np.testing.assert_allclose(got["values"], want["values"], rtol=0, atol=TOL, equal_nan=True)
    assert abs(got["duration"] - want["duration"]) <= TOL
    for field in ("t", "q", "dq", "ddq"):
        a, b = now[f"{key}/{field}"], ref[f"{key}/{field}"]
        assert a.shape == b.shape, field
        np.testing.assert_allclose(a, b, rtol=0, atol=TOL, err_msg=field)
