"""Tool paths by name: the path types, :class:`PathSpec` and its validation from a mapping.

Scene YAML (``task.path``), see docs/scenes.md; :func:`parse_path_spec` validates a mapping into a
:class:`PathSpec` (errors are SceneErrors naming the dotted field). The paths themselves
(parameterisation, frames, accuracy) are described in :mod:`planner.planning.paths.curves`.

- ``{type: line, from: POSE, to: POSE}``: endpoints must differ in position or orientation.
- ``{type: circle, center: [3], normal: [3], radius: r, angles: [a0, a1], orientation: ROT}``:
  ``radius > 0``, ``normal`` nonzero, ``angles`` default ``[-pi, pi]``, ``a0 != a1``.
- ``{type: ellipse, center: [3], axes: [[3], [3]], angles: [a0, a1], orientation: ROT}``:
  axes nonzero and not parallel (sine of their angle > 1e-6).
- ``{type: waypoints, poses: [POSE, ...]}``: at least 2 poses, consecutive poses differ.

``ROT`` is ``{rpy: [3]}`` or ``{quat: [x, y, z, w]}`` (default identity).
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

import numpy as np

from planner.core.schema import (
    as_list,
    as_mapping,
    as_number,
    as_vector,
    check_keys,
    count_items,
    fail,
    join_field,
    parse_pose,
    parse_rotation,
    show_value,
)
from planner.errors import InputError
from planner.planning.paths.base import (
    ROTATION_WEIGHT_M_PER_RAD,
    ZERO_LENGTH_M,
    CartesianPath,
    PathInputError,
)
from planner.planning.paths.curves import CirclePath, EllipsePath, LinePath, WaypointsPath

__all__ = [
    "PATH_TYPES",
    "ROTATION_WEIGHT_M_PER_RAD",
    "ZERO_LENGTH_M",
    "CartesianPath",
    "CirclePath",
    "EllipsePath",
    "LinePath",
    "PathInputError",
    "PathSpec",
    "WaypointsPath",
    "build_path",
    "parse_path_spec",
]

PATH_TYPES: Mapping[str, type[CartesianPath]] = MappingProxyType(
    {"line": LinePath, "circle": CirclePath, "ellipse": EllipsePath, "waypoints": WaypointsPath}
)


class PathSpec:
    """Validated description of a tool path, as parsed from a scene's ``task.path``.

    Attributes:
        type: one of ``line``, ``circle``, ``ellipse``, ``waypoints``.
        params: constructor arguments of the matching path class (read-only mapping).
    """

    __slots__ = ("_path", "params", "type")

    type: str
    params: Mapping[str, Any]
    _path: CartesianPath | None

    def __init__(self, type: str, params: Mapping[str, Any], path: CartesianPath | None = None):
        if type not in PATH_TYPES:
            raise InputError(
                f"type: unknown path type {type!r} (expected one of: {', '.join(PATH_TYPES)})"
            )
        object.__setattr__(self, "type", type)
        object.__setattr__(self, "params", MappingProxyType(dict(params)))
        object.__setattr__(self, "_path", path)

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError("PathSpec is immutable")

    def build(self) -> CartesianPath:
        """The path object (built once, then cached)."""
        path = self._path
        if path is None:
            path = PATH_TYPES[self.type](**self.params)
            object.__setattr__(self, "_path", path)
        return path

    @property
    def path(self) -> CartesianPath:
        """Same as :meth:`build`."""
        return self.build()

    def __repr__(self) -> str:
        return f"PathSpec(type={self.type!r}, keys={sorted(self.params)})"


def build_path(
    spec: PathSpec | Mapping[str, Any] | CartesianPath, field: str = "path"
) -> CartesianPath:
    """Path object from a :class:`PathSpec`, a scene-YAML style mapping, or a path (returned as is).

    Args:
        spec: what to build. A mapping is validated like a scene's ``task.path``.
        field: dotted field name used in error messages for a mapping.

    Raises:
        SceneError: the mapping is invalid (message names ``field.key``).
        InputError: ``spec`` is of an unsupported type.
    """
    if isinstance(spec, CartesianPath):
        return spec
    if isinstance(spec, PathSpec):
        return spec.build()
    if isinstance(spec, Mapping):
        return parse_path_spec(spec, field).build()
    raise InputError(
        f"{field}: expected a PathSpec, a mapping or a path, got {type(spec).__name__}"
    )


_PATH_FIELDS: dict[str, tuple[str, ...]] = {
    "line": ("from", "to"),
    "circle": ("center", "normal", "radius", "angles", "orientation"),
    "ellipse": ("center", "axes", "angles", "orientation"),
    "waypoints": ("poses",),
}
_PATH_REQUIRED: dict[str, tuple[str, ...]] = {
    "line": ("from", "to"),
    "circle": ("center", "normal", "radius"),
    "ellipse": ("center", "axes"),
    "waypoints": ("poses",),
}


def _angles(value: Any, f: str) -> tuple[float, float]:
    a = as_vector(value, f, 2)
    return float(a[0]), float(a[1])


def parse_path_spec(value: Any, field_: str = "task.path") -> PathSpec:
    """Validate a ``task.path`` mapping (see the module docstring) into a :class:`PathSpec`.

    The path object is built once here, so geometric errors (parallel ellipse axes, identical
    line endpoints, ...) surface as SceneErrors too; ``spec.build()`` returns it.

    Raises:
        SceneError: naming ``field_.<key>`` and the problem.
    """
    data = as_mapping(value, field_)
    ptype = data.get("type")
    if ptype is None:
        union = ["type"]
        for names in _PATH_FIELDS.values():
            union += [n for n in names if n not in union]
        check_keys(data, field_, union)
        types = ", ".join(PATH_TYPES)
        fail(join_field(field_, "type"), f"required key is missing (one of: {types})")
    if not isinstance(ptype, str) or ptype not in PATH_TYPES:
        fail(
            join_field(field_, "type"),
            f"unknown path type {show_value(ptype)} (expected one of: {', '.join(PATH_TYPES)})",
        )
    check_keys(data, field_, ("type", *_PATH_FIELDS[ptype]), _PATH_REQUIRED[ptype])

    def sub(key: str) -> str:
        return join_field(field_, key)

    params: dict[str, Any] = {}
    if ptype == "line":
        params["start"] = parse_pose(data["from"], sub("from"))
        params["end"] = parse_pose(data["to"], sub("to"))
    elif ptype in ("circle", "ellipse"):
        params["center"] = as_vector(data["center"], sub("center"), 3)
        if ptype == "circle":
            params["normal"] = as_vector(data["normal"], sub("normal"), 3)
            params["radius"] = as_number(data["radius"], sub("radius"), gt=0.0)
        else:
            axes = as_list(data["axes"], sub("axes"), "two 3-vectors [u, v]")
            if len(axes) != 2:
                fail(sub("axes"), f"expected two 3-vectors [u, v], got {count_items(len(axes))}")
            params["axes"] = np.stack(
                [as_vector(axes[i], f"{sub('axes')}[{i}]", 3) for i in range(2)]
            )
        if data.get("angles") is not None:
            params["angles"] = _angles(data["angles"], sub("angles"))
        if data.get("orientation") is not None:
            params["orientation"] = parse_rotation(data["orientation"], sub("orientation"))
    else:
        poses = as_list(data["poses"], sub("poses"), "poses")
        if len(poses) < 2:
            fail(sub("poses"), f"need at least 2 poses, got {len(poses)}")
        params["poses"] = np.stack(
            [parse_pose(p, f"{sub('poses')}[{i}]") for i, p in enumerate(poses)]
        )
    try:
        path = PATH_TYPES[ptype](**params)
    except PathInputError as exc:
        fail(join_field(field_, exc.key) if exc.key else field_, exc.detail)
    return PathSpec(ptype, params, path)
