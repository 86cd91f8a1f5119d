"""Scene YAML ``obstacles`` -> the obstacle specs of the sets layer (validated, unique names)."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np

from planner.app.scene.pointcloud import parse_pointcloud
from planner.core.schema import (
    MAX_COORDINATE_M,
    as_list,
    as_mapping,
    as_number,
    as_string,
    as_vector,
    check_keys,
    fail,
    identity_pose,
    join_field,
    parse_pose,
    resolve_file,
    show_value,
)
from planner.errors import InputError
from planner.sets.obstacles import OBSTACLE_TYPES, Obstacle, load_mesh

__all__ = ["MAX_OBSTACLES", "MIN_SIZE_M", "parse_obstacles"]

#: Most obstacles in a scene (each is checked at every sample of the scans: 20,000 spheres,
#: even far from the arm, took more than 300 s to plan).
MAX_OBSTACLES = 1_000

#: Smallest accepted radius, length or box side [m] (1 µm, as for meshes: below it the
#: collision library's tolerances, not the shape, decide the distance).
MIN_SIZE_M = 1e-6

_OBSTACLE_COMMON = ("name", "type", "pose")
_OBSTACLE_FIELDS: dict[str, tuple[str, ...]] = {
    "box": ("size",),
    "cylinder": ("radius", "length"),
    "sphere": ("radius",),
    "capsule": ("radius", "length"),
    "mesh": ("file", "scale"),
    "pointcloud": ("file", "resolution"),
}
_OBSTACLE_REQUIRED: dict[str, tuple[str, ...]] = {
    "box": ("size",),
    "cylinder": ("radius", "length"),
    "sphere": ("radius",),
    "capsule": ("radius", "length"),
    "mesh": ("file",),
    "pointcloud": ("file",),
}


def _parse_obstacle(value: Any, f: str, base_dir: Path) -> Obstacle:
    data = as_mapping(value, f)
    otype = data.get("type")
    if otype is None:
        union = list(_OBSTACLE_COMMON)
        for names in _OBSTACLE_FIELDS.values():
            union += [n for n in names if n not in union]
        check_keys(data, f, union)
        fail(
            join_field(f, "type"), f"required key is missing (one of: {', '.join(OBSTACLE_TYPES)})"
        )
    if not isinstance(otype, str) or otype not in OBSTACLE_TYPES:
        fail(
            join_field(f, "type"),
            f"unknown obstacle type {show_value(otype)} (expected one of: "
            f"{', '.join(OBSTACLE_TYPES)})",
        )
    check_keys(
        data, f, _OBSTACLE_COMMON + _OBSTACLE_FIELDS[otype], ("name", *_OBSTACLE_REQUIRED[otype])
    )
    name = as_string(data["name"], join_field(f, "name"))
    pose = (
        identity_pose()
        if data.get("pose") is None
        else parse_pose(data["pose"], join_field(f, "pose"))
    )
    kw: dict[str, Any] = {}
    big, small = MAX_COORDINATE_M, MIN_SIZE_M
    if otype == "box":
        sz = as_vector(data["size"], join_field(f, "size"), 3, ge=small, le=big)
        kw["size"] = (float(sz[0]), float(sz[1]), float(sz[2]))
    if otype in ("cylinder", "sphere", "capsule"):
        kw["radius"] = as_number(data["radius"], join_field(f, "radius"), ge=small, le=big)
    if otype in ("cylinder", "capsule"):
        kw["length"] = as_number(data["length"], join_field(f, "length"), ge=small, le=big)
    if otype == "mesh":
        raw_file = data["file"]
        if isinstance(raw_file, str) and re.match(r"^[A-Za-z][A-Za-z0-9+.-]+://", raw_file):
            fail(
                join_field(f, "file"),
                f"expected a file path, not a URL, got {show_value(raw_file)}",
            )
        path = resolve_file(raw_file, join_field(f, "file"), base_dir)
        raw = data.get("scale")
        if raw is None:
            scale = (1.0, 1.0, 1.0)
        elif isinstance(raw, (list, tuple, np.ndarray)):
            sv = as_vector(raw, join_field(f, "scale"), 3, gt=0.0, le=big)
            scale = (float(sv[0]), float(sv[1]), float(sv[2]))
        else:
            k = as_number(raw, join_field(f, "scale"), gt=0.0, le=big)
            scale = (k, k, k)
        try:
            vertices, faces = load_mesh(path, scale)
        except InputError as exc:
            fail(join_field(f, "file"), str(exc))
        kw.update(file=path, scale=scale, vertices=vertices, faces=faces)
    if otype == "pointcloud":
        kw.update(parse_pointcloud(data, f, base_dir))
    return Obstacle(name=name, type=otype, pose=pose, **kw)


def parse_obstacles(value: Any, base_dir: Path) -> tuple[Obstacle, ...]:
    """Validate the ``obstacles`` list (None: no obstacles); names must be unique.

    Raises:
        SceneError: naming ``obstacles[i].<key>`` and the problem.
    """
    if value is None:
        return ()
    items = as_list(value, "obstacles", "obstacles")
    if len(items) > MAX_OBSTACLES:
        fail("obstacles", f"at most {MAX_OBSTACLES:,} obstacles, got {len(items):,}")
    out: list[Obstacle] = []
    seen: dict[str, int] = {}
    for i, item in enumerate(items):
        obs = _parse_obstacle(item, f"obstacles[{i}]", base_dir)
        if obs.name in seen:
            fail(
                f"obstacles[{i}].name",
                f"duplicate obstacle name {obs.name!r} (also obstacles[{seen[obs.name]}])",
            )
        seen[obs.name] = i
        out.append(obs)
    return tuple(out)
