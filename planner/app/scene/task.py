"""The `task` section of a scene YAML -> planner.planning.task.spec.TaskSpec.

Schema (docs/scenes.md, "task"): exactly one of ``path`` (follow a Cartesian path), ``goal``
(a reach task: a POSE) or ``segments`` (a non-empty list, each entry exactly one of
``{goal: POSE}``, ``{path: {...}}``, ``{joints: [7]}``, with an optional ``name``), plus the
optional ``gc`` (3 signs), ``start_psi`` (in [-pi, pi]) and ``start: {q: [7]}`` (the robot's
current configuration [rad]; limits and collisions are checked when the robot is loaded, at
planning time). Unknown keys are errors; every error names its field.
"""

from __future__ import annotations

import math
from typing import Any

from planner.core.schema import (
    as_list,
    as_mapping,
    as_number,
    as_string,
    as_vector,
    check_keys,
    count_items,
    fail,
    parse_pose,
    show_value,
)
from planner.planning.paths.spec import parse_path_spec
from planner.planning.task.spec import (
    GoalSegment,
    JointsSegment,
    PathSegment,
    Segment,
    TaskSpec,
)

__all__ = ["parse_task"]

_KINDS = ("goal", "path", "joints")


def _parse_segment(value: Any, f: str) -> Segment:
    data = as_mapping(value, f)
    check_keys(data, f, (*_KINDS, "name"))
    given = [k for k in _KINDS if data.get(k) is not None]
    if len(given) != 1:
        got = f", got {' and '.join(given)}" if given else ""
        fail(f, f"give exactly one of 'goal' (POSE), 'path' ({{type: ...}}) or 'joints' ([7]){got}")
    name = "" if data.get("name") is None else as_string(data["name"], f"{f}.name")
    kind = given[0]
    if kind == "goal":
        return GoalSegment(parse_pose(data["goal"], f"{f}.goal"), name)
    if kind == "path":
        return PathSegment(parse_path_spec(data["path"], f"{f}.path"), name)
    return JointsSegment(as_vector(data["joints"], f"{f}.joints", 7), name)


def _parse_segments(value: Any) -> tuple[Segment, ...]:
    f = "task.segments"
    items = as_list(value, f, "segments ({goal: ...}, {path: ...} or {joints: ...})")
    if not items:
        fail(f, "expected at least one segment, got an empty list")
    segs = tuple(_parse_segment(x, f"{f}[{i}]") for i, x in enumerate(items))
    seen: dict[str, int] = {}
    for i, s in enumerate(segs):
        if s.name in seen:
            fail(f"{f}[{i}].name", f"duplicate segment name {s.name!r} (also {f}[{seen[s.name]}])")
        if s.name:
            seen[s.name] = i
    return segs


def _parse_gc(value: Any) -> tuple[int, int, int]:
    items = as_list(value, "task.gc", "3 signs (+1 or -1)")
    if len(items) != 3:
        fail("task.gc", f"expected a list of 3 signs (+1 or -1), got {count_items(len(items))}")
    signs = []
    for i, x in enumerate(items):
        v = as_number(x, f"task.gc[{i}]")
        if v not in (1.0, -1.0):
            fail(f"task.gc[{i}]", f"must be 1 or -1, got {show_value(x)}")
        signs.append(int(v))
    return (signs[0], signs[1], signs[2])


def parse_task(value: Any) -> TaskSpec | None:
    """Validate the ``task`` mapping (None when the scene has no task).

    Raises:
        SceneError: naming the offending field (``task.segments[2].joints``) and the problem.
    """
    f = "task"
    if value is None:
        return None
    data = as_mapping(value, f)
    check_keys(data, f, ("path", "goal", "segments", "gc", "start_psi", "start"))
    given = [k for k in ("path", "goal", "segments") if data.get(k) is not None]
    if len(given) != 1:
        fail(
            f,
            "give exactly one of 'path' (path following), 'goal' (reach) or 'segments' (a "
            "sequence)" + {0: "", 2: ", not both"}.get(len(given), ", not all three"),
        )
    path = parse_path_spec(data["path"], "task.path") if "path" in given else None
    goal = parse_pose(data["goal"], "task.goal") if "goal" in given else None
    segments = _parse_segments(data["segments"]) if "segments" in given else None
    gc = None if data.get("gc") is None else _parse_gc(data["gc"])
    start_psi = None
    if data.get("start_psi") is not None:
        psi = as_number(data["start_psi"], "task.start_psi")
        if abs(psi) > math.pi + 1e-9:
            fail("task.start_psi", f"must be in [-pi, pi], got {psi:g}")
        start_psi = min(max(psi, -math.pi), math.pi)
    start = None
    if data.get("start") is not None:
        sd = as_mapping(data["start"], "task.start")
        check_keys(sd, "task.start", ("q",), ("q",))
        start = as_vector(sd["q"], "task.start.q", 7)
    return TaskSpec(
        path=path, goal=goal, gc=gc, start_psi=start_psi, start=start, segments=segments
    )
