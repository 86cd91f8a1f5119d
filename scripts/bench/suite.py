"""Benchmark suites: parse and validate the suite YAML, select tasks, methods and seeds."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import yaml

from planner.errors import SceneError

PATH_METHODS = (
    "armangle",
    "armangle-feasible",
    "ladder",
    "greedy",
    "tracik",
    "mplib-screw",
    "pyroboplan-cartesian",
)

REACH_METHODS = (
    "armangle+RRTConnect",
    "numik+RRTConnect",
    "numik+BKPIECE1",
    "numik-random+RRTConnect",
    "mplib",
    "pyroboplan-rrtconnect",
)

#: Methods run by a peer planner in an environment of its own (``--peers``), by peer.
PEER_METHODS = {
    "mplib": ("mplib-screw", "mplib"),
    "pyroboplan": ("pyroboplan-cartesian", "pyroboplan-rrtconnect"),
}

DEFAULT_SUITE = ("configs", "benchmarks", "default.yaml")


@dataclass(frozen=True)
class BaselineSettings:
    """Parameters of the 7-D baselines (the suite's ``baselines`` section)."""

    motion_resolution: float = 0.02
    ompl_range: float | None = 0.5
    numik_max_attempts: int = 1000
    ik_limit_margin: float = 0.01
    ladder: dict[str, Any] = field(default_factory=dict)
    greedy: dict[str, Any] = field(default_factory=dict)
    tracik: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class TaskDef:
    """One benchmark task (picklable: workers rebuild the models from it)."""

    name: str
    scene: Path
    kind: str  # "path" or "reach"
    goal: list[list[float]] | None = None  # (4, 4) for reach tasks
    start: dict[str, Any] | None = None


@dataclass(frozen=True)
class Suite:
    """A parsed benchmark suite."""

    name: str
    description: str
    source: Path
    seeds: tuple[int, ...]
    time_limit: float
    baselines: BaselineSettings
    path_methods: tuple[str, ...]
    reach_methods: tuple[str, ...]
    tasks: tuple[TaskDef, ...]
    quick: dict[str, Any] | None = None


def suite_error(field_: str, message: str) -> SceneError:
    return SceneError(message, field=field_)


def _seeds(value: Any, field_: str) -> tuple[int, ...]:
    if isinstance(value, bool):
        raise suite_error(field_, f"expected a count or a list of seeds, got {value!r}")
    if isinstance(value, int):
        if value < 1:
            raise suite_error(field_, f"expected at least 1 seed, got {value}")
        return tuple(range(value))
    if (
        isinstance(value, list)
        and value
        and all(isinstance(v, int) and not isinstance(v, bool) and v >= 0 for v in value)
    ):
        return tuple(value)
    raise suite_error(field_, f"expected a count or a list of integers >= 0, got {value!r}")


def _positive(value: Any, field_: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
        raise suite_error(field_, f"expected a positive number, got {value!r}")
    return float(value)


def _nonnegative(value: Any, field_: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value >= 0:
        raise suite_error(field_, f"expected a number >= 0, got {value!r}")
    return float(value)


def _keys(data: Any, field_: str, allowed: Iterable[str]) -> dict[str, Any]:
    if not isinstance(data, dict):
        raise suite_error(field_, f"expected a mapping, got {data!r}")
    allowed = tuple(allowed)
    unknown = [k for k in data if k not in allowed]
    if unknown:
        raise suite_error(
            field_, f"unknown key {unknown[0]!r} (expected one of {', '.join(allowed)})"
        )
    return data


def load_suite(path: Path) -> Suite:
    """Parse and validate a benchmark suite YAML.

    Raises:
        SceneError: a missing file, bad YAML or a field that does not fit (names the field).
    """
    from planner.app.scene import parse_pose

    path = Path(path).resolve()
    if not path.is_file():
        raise suite_error("suite", f"file not found: {path}")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise suite_error(
            "suite", f"{path}: YAML syntax error: {str(exc).splitlines()[0]}"
        ) from None
    data = _keys(
        data,
        "suite",
        ("name", "description", "seeds", "time_limit", "baselines", "methods", "tasks", "quick"),
    )
    b = _keys(
        data.get("baselines") or {},
        "baselines",
        (
            "motion_resolution",
            "ompl_range",
            "numik_max_attempts",
            "ik_limit_margin",
            "ladder",
            "greedy",
            "tracik",
        ),
    )
    rng_value = b.get("ompl_range", 0.5)
    baselines = BaselineSettings(
        motion_resolution=_positive(
            b.get("motion_resolution", 0.02), "baselines.motion_resolution"
        ),
        ompl_range=None if rng_value is None else _positive(rng_value, "baselines.ompl_range"),
        numik_max_attempts=int(
            _positive(b.get("numik_max_attempts", 1000), "baselines.numik_max_attempts")
        ),
        ik_limit_margin=_nonnegative(b.get("ik_limit_margin", 0.01), "baselines.ik_limit_margin"),
        ladder=dict(_keys(b.get("ladder") or {}, "baselines.ladder", _LADDER_KEYS)),
        greedy=dict(_keys(b.get("greedy") or {}, "baselines.greedy", _GREEDY_KEYS)),
        tracik=dict(_keys(b.get("tracik") or {}, "baselines.tracik", _TRACIK_KEYS)),
    )
    m = _keys(data.get("methods") or {}, "methods", ("path", "reach"))
    path_methods = tuple(m.get("path", PATH_METHODS))
    reach_methods = tuple(m.get("reach", REACH_METHODS))
    for kind, names, known in (
        ("path", path_methods, PATH_METHODS),
        ("reach", reach_methods, REACH_METHODS),
    ):
        for name in names:
            if name not in known:
                raise suite_error(
                    f"methods.{kind}",
                    f"unknown method {name!r} (expected one of {', '.join(known)})",
                )
    raw_tasks = data.get("tasks")
    if not isinstance(raw_tasks, list) or not raw_tasks:
        raise suite_error("tasks", "expected a non-empty list of tasks")
    tasks: list[TaskDef] = []
    for i, t in enumerate(raw_tasks):
        f = f"tasks[{i}]"
        t = _keys(t, f, ("name", "scene", "goal", "start"))
        name = t.get("name")
        if not isinstance(name, str) or not name:
            raise suite_error(f"{f}.name", f"expected a task name, got {name!r}")
        if any(x.name == name for x in tasks):
            raise suite_error(f"{f}.name", f"duplicate task name {name!r}")
        scene = t.get("scene")
        if not isinstance(scene, str):
            raise suite_error(f"{f}.scene", f"expected a scene file path, got {scene!r}")
        scene_path = (path.parent / scene).resolve()
        if not scene_path.is_file():
            raise suite_error(f"{f}.scene", f"file not found: {scene_path}")
        goal = None
        start = None
        if t.get("goal") is not None:
            goal = parse_pose(t["goal"], f"{f}.goal").tolist()
            start = _parse_start(t.get("start"), f"{f}.start")
        elif t.get("start") is not None:
            raise suite_error(f"{f}.start", "a start configuration needs a goal (reach task)")
        tasks.append(
            TaskDef(name, scene_path, "reach" if goal is not None else "path", goal, start)
        )
    quick = data.get("quick")
    if quick is not None:
        quick = _keys(quick, "quick", ("tasks", "seeds", "time_limit", "peer_tasks"))
        for key in ("tasks", "peer_tasks"):
            for name in quick.get(key, []):
                if not any(t.name == name for t in tasks):
                    raise suite_error(f"quick.{key}", f"unknown task {name!r}")
    return Suite(
        name=str(data.get("name", path.stem)),
        description=str(data.get("description", "")).strip(),
        source=path,
        seeds=_seeds(data.get("seeds", 5), "seeds"),
        time_limit=_positive(data.get("time_limit", 5.0), "time_limit"),
        baselines=baselines,
        path_methods=path_methods,
        reach_methods=reach_methods,
        tasks=tuple(tasks),
        quick=quick,
    )


_LADDER_KEYS = (
    "step_m",
    "step_rad",
    "n_min",
    "n_max",
    "random_samples",
    "rung_size",
    "fill_attempts",
    "max_joint_step",
    "max_repairs",
)

_GREEDY_KEYS = (
    "step_m",
    "step_rad",
    "n_min",
    "n_max",
    "jump_threshold",
    "start_attempts",
    "start_max_attempts",
)


_TRACIK_KEYS = (*_GREEDY_KEYS, "timeout", "eps")


def _parse_start(value: Any, field_: str) -> dict[str, Any]:
    from planner.app.scene import parse_pose

    if value is None:
        raise suite_error(
            field_, "a reach task needs a start configuration ({q: [...]} or {pose, gc})"
        )
    value = _keys(value, field_, ("q", "pose", "gc", "psi"))
    if "q" in value:
        q = value["q"]
        if not (
            isinstance(q, list) and len(q) == 7 and all(isinstance(v, (int, float)) for v in q)
        ):
            raise suite_error(f"{field_}.q", f"expected 7 joint angles [rad], got {q!r}")
        if len(value) > 1:
            raise suite_error(field_, "give either q or pose/gc/psi, not both")
        return {"q": [float(v) for v in q]}
    if "pose" not in value or "gc" not in value:
        raise suite_error(field_, "expected {q: [7]} or {pose: POSE, gc: [3], psi: optional}")
    gc = value["gc"]
    if not (isinstance(gc, list) and len(gc) == 3 and all(v in (1, -1) for v in gc)):
        raise suite_error(f"{field_}.gc", f"expected three signs +1 / -1, got {gc!r}")
    out: dict[str, Any] = {
        "pose": parse_pose(value["pose"], f"{field_}.pose").tolist(),
        "gc": [int(v) for v in gc],
    }
    if value.get("psi") is not None:
        psi = value["psi"]
        if isinstance(psi, bool) or not isinstance(psi, (int, float)) or abs(psi) > math.pi:
            raise suite_error(f"{field_}.psi", f"expected an arm angle in [-pi, pi], got {psi!r}")
        out["psi"] = float(psi)
    return out


def select(
    suite: Suite,
    *,
    quick: bool = False,
    seeds: int | None = None,
    tasks: Sequence[str] | None = None,
    methods: Sequence[str] | None = None,
) -> tuple[Suite, list[tuple[str, str, int]]]:
    """Apply --quick / --seeds / --tasks / --methods; return the suite and its jobs.

    Jobs are (task, method, seed), ordered seed-major so that a partial run covers every task.
    """
    if quick:
        q = suite.quick or {}  # without a quick section: every task, one seed
        keep = set(q.get("tasks", [t.name for t in suite.tasks]))
        suite = replace(
            suite,
            tasks=tuple(t for t in suite.tasks if t.name in keep),
            seeds=_seeds(q.get("seeds", 1), "quick.seeds"),
            time_limit=_positive(q.get("time_limit", suite.time_limit), "quick.time_limit"),
        )
    if seeds is not None:
        suite = replace(suite, seeds=tuple(range(seeds)))
    if tasks:
        unknown = [t for t in tasks if not any(x.name == t for x in suite.tasks)]
        if unknown:
            raise suite_error("--tasks", f"unknown task {unknown[0]!r}")
        suite = replace(suite, tasks=tuple(t for t in suite.tasks if t.name in tasks))
    if methods:
        unknown = [m for m in methods if m not in PATH_METHODS + REACH_METHODS]
        if unknown:
            raise suite_error("--methods", f"unknown method {unknown[0]!r}")
        suite = replace(
            suite,
            path_methods=tuple(m for m in suite.path_methods if m in methods),
            reach_methods=tuple(m for m in suite.reach_methods if m in methods),
        )
    jobs = [
        (t.name, m, seed)
        for seed in suite.seeds
        for t in suite.tasks
        for m in (suite.path_methods if t.kind == "path" else suite.reach_methods)
    ]
    if quick and suite.quick and "peer_tasks" in suite.quick:
        # --quick runs the peers' methods only on these tasks (a peer starts slowly)
        peer = {m for ms in PEER_METHODS.values() for m in ms}
        keep = set(suite.quick["peer_tasks"])
        jobs = [j for j in jobs if j[1] not in peer or j[0] in keep]
    return suite, jobs
