"""Record the plans of every shipped scene x objective type, the reference of the restructure.

Run:  python scripts/record_plans.py [--out tests/data/reference_plans.npz] [--scenes a b ...]

Each run plans a shipped scene (configs/scenes/*.yaml) with `planner.plan_scene` (no files
written), its objective type swapped by `planner.app.pipeline.with_objective_type` and its
time limit raised to TIME_LIMIT (a search that finds its path in time finds the same one with
more: the searches stop at their first path; a loaded machine then cannot turn a plan into a
time-limit refusal), and stores
the configuration, the objective value, the duration and the trajectory (t, q, dq, ddq), or the
refusal (the error's class and message) when it does not plan. `tests/planning/strategies/
test_reference_plans.py` re-plans and compares to 1e-12.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from planner.app.pipeline import plan_scene, with_objective_type
from planner.app.scene import load_scene
from planner.errors import PlannerError
from planner.planning.search.types import OBJECTIVE_TYPES

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "configs" / "scenes"
DEFAULT_OUT = ROOT / "tests" / "data" / "reference_plans.npz"
#: The searches' time limit of the recorded runs [s] (the scenes say 5 s).
TIME_LIMIT = 60.0


def scene_names() -> list[str]:
    """The shipped scenes (file stems), sorted."""
    return sorted(p.stem for p in SCENES.glob("*.yaml"))


def run(scene_name: str, kind: str) -> dict[str, Any]:
    """One plan: {"ok", "gc", "path_gcs", "values", "duration", "t", "q", "dq", "ddq"} (values:
    the objective value of each path followed, unrounded) or {"ok", "error"}."""
    scene = with_objective_type(load_scene(SCENES / f"{scene_name}.yaml"), kind)
    planner = dataclasses.replace(scene.planner, time_limit=TIME_LIMIT)
    scene = dataclasses.replace(scene, planner=planner)
    try:
        result = plan_scene(scene, plots=False)
    except PlannerError as exc:
        return {"ok": False, "error": f"{type(exc).__name__}: {exc}"}
    traj = result.trajectory
    follows = [p.follow for p in result.task.pieces if p.kind == "path"]
    return {
        "ok": True,
        "gc": [int(v) for v in result.gc],
        "path_gcs": [[int(v) for v in f.gc] for f in follows],
        "values": [float(f.objective_value) for f in follows],
        "duration": float(traj.duration),
        "t": np.asarray(traj.t),
        "q": np.asarray(traj.q),
        "dq": np.asarray(traj.dq),
        "ddq": np.asarray(traj.ddq),
    }


#: The libraries whose floating point a plan goes through (its last digits move with them).
NUMERIC_LIBRARIES = ("numpy", "scipy", "pin", "coal", "toppra", "numba", "ompl")


def numeric_versions() -> dict[str, str]:
    """The installed version of each of `NUMERIC_LIBRARIES` (and Python's)."""
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": ".".join(map(str, sys.version_info[:3]))}
    for name in NUMERIC_LIBRARIES:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "missing"
    return out


def record(scenes: list[str], out: Path) -> None:
    """Plan every scene x objective type and write them to ``out`` (npz, compressed)."""
    arrays: dict[str, np.ndarray] = {}
    meta: dict[str, Any] = {}
    for name in scenes:
        for kind in OBJECTIVE_TYPES:
            key = f"{name}/{kind}"
            r = run(name, kind)
            meta[key] = {k: v for k, v in r.items() if not isinstance(v, np.ndarray)}
            for field in ("t", "q", "dq", "ddq"):
                if field in r:
                    arrays[f"{key}/{field}"] = r[field]
            print(key, json.dumps(meta[key]), file=sys.stderr)
    arrays["meta"] = np.array(json.dumps(meta, sort_keys=True))
    arrays["versions"] = np.array(json.dumps(numeric_versions(), sort_keys=True))
    out.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(out, **arrays)  # type: ignore[arg-type]


def main(argv: list[str] | None = None) -> None:
    """The command line."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT)
    ap.add_argument("--scenes", nargs="*", default=None, help="scene stems (default: all)")
    args = ap.parse_args(argv)
    record(args.scenes or scene_names(), args.out)


if __name__ == "__main__":
    main()
