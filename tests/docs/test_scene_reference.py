"""docs/scenes.md and the scene validator agree on the keys, both ways.

The validators call :func:`planner.core.schema.check_keys` with the keys they accept at each
level. The test records every call while it parses scenes that reach every branch (each
obstacle type, path type, task kind, objective type, POSE and ROT form), normalises list
indices (``obstacles[2]`` -> ``obstacles[]``), and compares the accepted keys with the rows of
the reference's tables: a row's first cell is the dotted key in backticks, optionally followed
by the obstacle or path types it applies to in brackets, e.g. ``obstacles[].radius`` (cylinder,
sphere, capsule). POSE and ROT values are documented once (``POSE.xyz``, ``ROT.quat``); a
segment's path has the keys of ``task.path``.

It also checks that every function of ``planner/`` that calls ``check_keys`` was reached, so a
new section of the schema cannot escape the comparison.
"""

from __future__ import annotations

import ast
import inspect
import math
import re
import sys
from collections import defaultdict
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import pytest

import planner.core.schema as schema
from planner.app.scene import parse_scene

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "scenes.md"
PACKAGE = ROOT / "planner"

POSE_KEYS = ("xyz", "rpy", "quat")
ROT_KEYS = ("rpy", "quat")
#: Mappings whose keys depend on their ``type`` (the types a row applies to are given with it).
TYPED = ("obstacles[]", "task.path")
#: Where a segment's path is documented: by the keys of ``task.path``.
SEGMENT_PATH = "task.segments[].path"

PI = math.pi
DOWN = {"rpy": [PI, 0, 0]}
ROW = re.compile(r"^\|\s*`([^`]+)`\s*(?:\(([^)]*)\))?\s*\|(.*)$")


def _pose(x: float, y: float, z: float, **rot: Any) -> dict[str, Any]:
    return {"xyz": [x, y, z], **(rot or DOWN)}


def _scenes(tmp: Path) -> Iterator[tuple[str, dict[str, Any]]]:
    """Scenes that reach every branch of the validator (every type, kind and form)."""
    (tmp / "ws").mkdir(exist_ok=True)
    (tmp / "cloud.xyz").write_text("1.5 0 0.2\n1.5 0.1 0.2\n")
    mesh = ROOT / "configs" / "scenes" / "meshes" / "bin.stl"
    robot = {
        "urdf": "iiwa14",
        "tip": "iiwa_link_ee",
        "base": {"xyz": [0, 0, 0.1], "rpy": [0, 0, 0.5]},
        "margin": 0.02,
        "allowed_collision_pairs": [["iiwa_link_5", "iiwa_link_7"]],
        "self_collision": True,
        "package_paths": ["ws"],
    }
    obstacles = [
        {"name": "b", "type": "box", "size": [1, 1, 0.1], "pose": {"xyz": [0.6, 0, 0]}},
        {"name": "c", "type": "cylinder", "radius": 0.05, "length": 0.5, "pose": _pose(1, 1, 0)},
        {"name": "s", "type": "sphere", "radius": 0.1, "pose": {"quat": [0, 0, 0, 1]}},
        {"name": "k", "type": "capsule", "radius": 0.03, "length": 0.4},
        {"name": "m", "type": "mesh", "file": str(mesh), "scale": [1, 1, 1]},
        {"name": "p", "type": "pointcloud", "file": "cloud.xyz", "resolution": 0.02},
    ]
    paths = {
        "line": {"type": "line", "from": _pose(0.5, -0.2, 0.5), "to": _pose(0.5, 0.2, 0.5)},
        "circle": {
            "type": "circle",
            "center": [0.55, 0, 0.5],
            "normal": [1, 0, 0],
            "radius": 0.1,
            "angles": [0, PI],
            "orientation": {"rpy": [PI, 0, 0]},
        },
        "ellipse": {
            "type": "ellipse",
            "center": [0.55, 0, 0.5],
            "axes": [[0, 0.2, 0], [0, 0, 0.1]],
            "angles": [-PI, PI],
            "orientation": {"quat": [1, 0, 0, 0]},
        },
        "waypoints": {
            "type": "waypoints",
            "poses": [_pose(0.5, 0, 0.5), _pose(0.5, 0.1, 0.5, quat=[1, 0, 0, 0])],
        },
    }
    planner_ = {
        "time_limit": 5.0,
        "algorithm": "RRTConnect",
        "seed": 1,
        "max_dpsi_ds": 20.0,
        "s_resolution": 0.01,
    }
    limits = {
        "velocity_scale": 1.0,
        "acceleration": [8.0] * 7,
        "control_rate": 100.0,
        "joint_margin": 0.0,
    }
    start = {"q": [0, 0.5, 0, -1.2, 0, 0.9, 0]}
    for kind, path in paths.items():
        yield (
            f"path {kind}",
            {
                "robot": robot,
                "obstacles": obstacles,
                "task": {"path": path, "gc": [1, 1, -1], "start_psi": 0.5, "start": start},
                "planner": planner_,
                "limits": limits,
            },
        )
    segments = [
        {"name": "approach", "goal": _pose(0.5, -0.2, 0.5)},
        *({"name": k, "path": p} for k, p in paths.items()),
        {"name": "home", "joints": start["q"]},
    ]
    yield "segments", {"task": {"start": start, "segments": segments}}
    yield "goal", {"task": {"goal": _pose(0.5, 0, 0.4), "start": start}}
    for kind in ("margin", "length", "feasible"):
        objective = {"type": kind, "joint_scale": 0.1, "clearance_scale": 0.02}
        yield f"objective {kind}", {"planner": {"objective": objective}}
    placement = {"x": [-0.2, 0.2], "y": [-0.2, 0.2], "yaw": [-0.5, 0.5], "evaluate": 4,
                 "refine": 1, "resolution": {"xy": 0.1, "yaw": 0.25}}  # fmt: skip
    yield "placement", {"task": {"path": paths["line"]}, "placement": placement}


def _field_pattern(field: str) -> str:
    return re.sub(r"\[\d+\]", "[]", field)


class Recorder:
    """Wraps check_keys: (field pattern, type selector) -> accepted keys, and the callers."""

    def __init__(self, real: Any) -> None:
        self.real = real
        self.accepted: dict[tuple[str, str | None], set[str]] = defaultdict(set)
        self.poses: set[tuple[str, str]] = set()  # (field pattern, POSE | ROT)
        self.callers: set[tuple[str, str]] = set()  # (file relative to ROOT, function)

    def __call__(
        self,
        data: Mapping[Any, Any],
        field_: str,
        allowed: Sequence[str],
        required: Sequence[str] = (),
    ) -> None:
        caller = inspect.currentframe().f_back  # type: ignore[union-attr]
        assert caller is not None
        where = Path(caller.f_code.co_filename).resolve().relative_to(ROOT).as_posix()
        self.callers.add((where, caller.f_code.co_name))
        pattern = _field_pattern(field_)
        keys = tuple(allowed)
        if pattern.startswith(SEGMENT_PATH):
            self.poses.add((SEGMENT_PATH, "PATH"))
            pattern = "task.path" + pattern.removeprefix(SEGMENT_PATH)
        if keys in (POSE_KEYS, ROT_KEYS):
            kind = "POSE" if keys == POSE_KEYS else "ROT"
            self.poses.add((pattern, kind))
            pattern = kind
        selector = None
        if pattern in TYPED:
            selector = data.get("type")
            if not isinstance(selector, str):
                # the type is missing: this call checks the union of every type's keys
                return self.real(data, field_, allowed, required)
        self.accepted[(pattern, selector)].update(keys)
        return self.real(data, field_, allowed, required)


def _documented() -> tuple[dict[tuple[str, str], set[str] | None], dict[str, str]]:
    """Rows of the reference: (pattern, key) -> the types it applies to (None: all); key -> type."""
    rows: dict[tuple[str, str], set[str] | None] = {}
    types: dict[str, str] = {}
    in_table = False
    for line in PAGE.read_text().splitlines():
        if line.startswith("| key |"):
            in_table = True
            continue
        if not line.startswith("|"):
            in_table = False
            continue
        m = ROW.match(line) if in_table else None
        if m is None:
            continue
        dotted, applies, rest = m.group(1), m.group(2), m.group(3)
        pattern, _, key = dotted.rpartition(".")
        selector = {t.strip() for t in applies.split(",")} if applies else None
        assert (pattern, key) not in rows, f"{dotted} is documented twice"
        rows[(pattern, key)] = selector
        types[dotted] = rest.split("|")[0].strip()
    return rows, types


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> Recorder:
    tmp = tmp_path_factory.mktemp("scenes")
    rec = Recorder(schema.check_keys)
    patched = pytest.MonkeyPatch()
    # the validators import check_keys by name: patch it in every module that holds it
    holders = [m for m in list(sys.modules.values()) if getattr(m, "check_keys", None) is rec.real]
    for module in holders:
        patched.setattr(module, "check_keys", rec)
    try:
        for name, data in _scenes(tmp):
            try:
                parse_scene(data, tmp)
            except Exception as exc:  # pragma: no cover - the test's own scenes must be valid
                raise AssertionError(f"test scene {name!r} is refused: {exc}") from exc
    finally:
        patched.undo()
    return rec


def test_every_accepted_key_is_documented_and_every_documented_key_accepted(
    recorded: Recorder,
) -> None:
    rows, _ = _documented()
    assert rows, f"no key tables found in {PAGE}"
    problems = []
    for (pattern, selector), keys in sorted(recorded.accepted.items(), key=str):
        documented = {
            k for (p, k), sel in rows.items() if p == pattern and (sel is None or selector in sel)
        }
        where = f"{pattern or 'top level'}" + (f" (type {selector})" if selector else "")
        for key in sorted(keys - documented):
            problems.append(f"accepted but not documented: {where}: {key}")
        for key in sorted(documented - keys):
            problems.append(f"documented but not accepted: {where}: {key}")
    seen_patterns = {p for p, _ in recorded.accepted}
    seen_types = {p: {s for q, s in recorded.accepted if q == p} for p in seen_patterns}
    for (pattern, key), sel in sorted(rows.items(), key=str):
        if pattern not in seen_patterns:
            problems.append(f"documented but the validator has no such mapping: {pattern}.{key}")
        elif sel is not None and not sel <= seen_types[pattern]:
            problems.append(f"{pattern}.{key}: unknown types {sorted(sel - seen_types[pattern])}")
    assert not problems, "docs/scenes.md and the validator disagree:\n" + "\n".join(problems)


def test_pose_rot_and_path_values_are_documented_as_such(recorded: Recorder) -> None:
    _, types = _documented()
    problems = []
    for pattern, kind in sorted(recorded.poses):
        row = pattern.removesuffix("[]")  # task.path.poses[] is a "list of POSE"
        if row not in types:
            problems.append(f"{row} is parsed as a {kind} but has no row")
        elif kind not in types[row]:
            problems.append(f"{row} is parsed as a {kind}, documented as {types[row]!r}")
    assert not problems, "\n".join(problems)


def _check_keys_callers() -> set[tuple[str, str]]:
    """(file, function) of every call of check_keys in planner/ (from the source)."""
    out = set()
    for path in PACKAGE.rglob("*.py"):
        tree = ast.parse(path.read_text(), filename=str(path))
        for fn in ast.walk(tree):
            if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            for node in ast.walk(fn):
                if isinstance(node, ast.Call):
                    f = node.func
                    name = f.id if isinstance(f, ast.Name) else getattr(f, "attr", None)
                    if name == "check_keys":
                        out.add((path.relative_to(ROOT).as_posix(), fn.name))
    return out


def test_the_test_scenes_reach_every_validator(recorded: Recorder) -> None:
    missed = _check_keys_callers() - recorded.callers
    assert not missed, (
        "these validators call check_keys but the test's scenes never reach them; extend "
        f"_scenes() (and docs/scenes.md): {sorted(missed)}"
    )


#: Rows whose range lists every accepted value, and a scene that makes the validator list them.
ENUMERATIONS = {
    "planner.algorithm": {"planner": {"algorithm": "no-such-value"}},
    "planner.objective.type": {"planner": {"objective": {"type": "no-such-value"}}},
    "obstacles[].type": {"obstacles": [{"name": "x", "type": "no-such-value"}]},
    "task.path.type": {"task": {"path": {"type": "no-such-value"}}},
}


@pytest.mark.parametrize("key", sorted(ENUMERATIONS))
def test_enumerated_values_are_those_the_validator_accepts(key: str, tmp_path: Path) -> None:
    from planner.errors import SceneError

    with pytest.raises(SceneError) as info:
        parse_scene(ENUMERATIONS[key], tmp_path)
    m = re.search(r"expected one of:? ([\w-]+(?:, (?!got\b)[\w-]+)*)", str(info.value))
    assert m, str(info.value)
    accepted = [v.strip() for v in m.group(1).split(",") if v.strip()]
    cells = {}
    for line in PAGE.read_text().splitlines():
        row = ROW.match(line)
        if row:
            cells[row.group(1)] = row.group(3)
    cell = cells[key].split("|")[3]  # the range column: type | unit | default | range
    listed = re.findall(r"`([\w-]+)`", cell)
    assert sorted(listed) == sorted(accepted), (
        f"docs/scenes.md lists {listed} for {key}; the validator: {accepted}"
    )
