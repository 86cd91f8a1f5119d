"""Scene YAML -> validated, immutable :class:`Scene` (robot placement, obstacles, task, settings).

The schema is the "Scene YAML" section of DESIGN.md. Rules applied everywhere:

- Unknown keys are errors at every level; a key whose value is ``null`` counts as omitted.
- Numbers must be finite ints or floats (booleans are not numbers); ``1e-3`` is read as a
  float (YAML 1.2 rule, PyYAML alone would read a string); duplicate keys are errors.
- Every error is a :class:`~planner.errors.SceneError` whose ``field`` is the dotted path of the
  offending value (``obstacles[2].radius``, ``task.path.axes[1]``) and whose message says what
  was expected; YAML syntax errors give the file and line.
- Frames: obstacle poses, path poses and ``task.goal`` are in the world frame; ``robot.base``
  is the pose of the robot's URDF root in the world.
- Obstacle shapes (coal conventions): ``box.size`` = full side lengths; ``cylinder`` and
  ``capsule`` are centred and along the local z axis, ``length`` = length of the cylindrical part
  (a capsule extends ``length / 2 + radius`` either side of its centre); ``mesh.file`` is read
  with trimesh (any format it knows: STL, OBJ, PLY, ...) and scaled by ``scale`` in its own frame.

Extensions to the DESIGN.md schema (all optional, defaults in brackets):

- ``robot.allowed_collision_pairs: [[linkA, linkB], ...]`` [null]: link pairs never checked for
  self-collision; when given (even empty) it replaces the automatic choice of skipped pairs.
- ``robot.self_collision: bool`` [true]: check self-collisions at all.
- ``task.goal: POSE``: reach task, the alternative to ``task.path`` (exactly one is required).
- ``task.start_psi`` must lie in [-pi, pi] (values within 1e-9 outside are clipped).
- ``planner.max_dpsi_ds`` [20.0]: largest allowed |dΨ/ds| [rad per unit s] of a plan.
- ``planner.s_resolution`` [0.01]: step in ``s`` for feasibility maps and motion checks, in (0, 1].
- ``planner.seed`` must be an integer >= 0.
- ``limits.control_rate`` [100.0]: trajectory sampling rate [Hz].
- In a POSE, ``xyz`` defaults to zeros; ``rpy`` together with ``quat`` is an error; a quaternion
  is normalised (zero norm is an error). ``ROT`` (path orientations) is a POSE without ``xyz``.
- ``robot`` may be omitted (packaged ``iiwa14``, identity base); ``robot.urdf`` defaults to
  ``iiwa14``. A value ending in ``.urdf`` or containing a path separator is a file path
  (relative to the YAML file, must exist); any other value is a packaged model name, kept as
  given and resolved by the robot loader.
"""

from __future__ import annotations

import logging
import math
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NoReturn

import numpy as np
import yaml
from numpy.typing import NDArray

from planner.core.data import data_path
from planner.core.poses import make_pose, quat_to_matrix, rpy_to_matrix
from planner.errors import InputError, PlannerError, SceneError
from planner.planning.paths import PATH_TYPES, PathInputError, PathSpec
from planner.planning.search import available_algorithms
from planner.sets.obstacles import OBSTACLE_TYPES, Obstacle, load_mesh

logger = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

#: OMPL geometric planners accepted by ``planner.algorithm``: those `planning.search` drives and
#: the installed ``ompl.geometric`` offers.
KNOWN_PLANNERS: tuple[str, ...] = available_algorithms()

#: Default joint acceleration limits [rad/s^2] (DESIGN.md).
DEFAULT_ACCELERATION: tuple[float, ...] = (8.57, 8.57, 8.74, 11.36, 12.23, 15.72, 15.72)

#: Default robot model (packaged name).
DEFAULT_ROBOT = "iiwa14"


_OBSTACLE_COMMON = ("name", "type", "pose")
_OBSTACLE_FIELDS: dict[str, tuple[str, ...]] = {
    "box": ("size",),
    "cylinder": ("radius", "length"),
    "sphere": ("radius",),
    "capsule": ("radius", "length"),
    "mesh": ("file", "scale"),
}
_OBSTACLE_REQUIRED: dict[str, tuple[str, ...]] = {
    "box": ("size",),
    "cylinder": ("radius", "length"),
    "sphere": ("radius",),
    "capsule": ("radius", "length"),
    "mesh": ("file",),
}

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


# --------------------------------------------------------------------------- value helpers


def _show(value: Any) -> str:
    """Short YAML-flavoured rendering of a value for error messages."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, Mapping):
        text = "a mapping"
    elif isinstance(value, (list, tuple)):
        text = repr(list(value))
    else:
        text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _items(n: int) -> str:
    return f"{n} item" if n == 1 else f"{n} items"


def _err(field_: str, message: str) -> NoReturn:
    raise SceneError(message, field=field_)


def _join(field_: str, key: str) -> str:
    return f"{field_}.{key}" if field_ else key


def _mapping(value: Any, field_: str) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        _err(field_, f"expected a mapping, got {_show(value)}")
    return value


def _check_keys(
    data: Mapping[Any, Any], field_: str, allowed: Sequence[str], required: Sequence[str] = ()
) -> None:
    for key in data:
        if key not in allowed:
            _err(_join(field_, str(key)), f"unknown key (expected one of: {', '.join(allowed)})")
    for key in required:
        if data.get(key) is None:
            _err(_join(field_, key), "required key is missing")


def _number(
    value: Any,
    field_: str,
    *,
    gt: float | None = None,
    ge: float | None = None,
    le: float | None = None,
) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(
        value, (int, float, np.integer, np.floating)
    ):
        _err(field_, f"expected a number, got {_show(value)}")
    x = float(value)
    if not math.isfinite(x):
        _err(field_, f"must be finite, got {x}")
    if gt is not None and not x > gt:
        _err(field_, f"must be > {gt:g}, got {x:g}")
    if ge is not None and not x >= ge:
        _err(field_, f"must be >= {ge:g}, got {x:g}")
    if le is not None and not x <= le:
        _err(field_, f"must be <= {le:g}, got {x:g}")
    return x


def _integer(value: Any, field_: str, *, ge: int | None = None) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        _err(field_, f"expected an integer, got {_show(value)}")
    n = int(value)
    if ge is not None and n < ge:
        _err(field_, f"must be >= {ge}, got {n}")
    return n


def _boolean(value: Any, field_: str) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        _err(field_, f"expected true or false, got {_show(value)}")
    return bool(value)


def _string(value: Any, field_: str) -> str:
    if not isinstance(value, str) or not value.strip():
        _err(field_, f"expected a non-empty string, got {_show(value)}")
    return value


def _list(value: Any, field_: str, what: str) -> Sequence[Any]:
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, (list, tuple)):
        _err(field_, f"expected a list of {what}, got {_show(value)}")
    return value


def _vector(value: Any, field_: str, n: int, **bounds: float) -> FloatArray:
    items = _list(value, field_, f"{n} numbers")
    if len(items) != n:
        _err(field_, f"expected a list of {n} numbers, got {_items(len(items))}")
    v = np.array([_number(x, f"{field_}[{i}]", **bounds) for i, x in enumerate(items)])
    v.flags.writeable = False
    return v


def _rotation_entries(data: Mapping[str, Any], field_: str) -> FloatArray:
    rpy, quat = data.get("rpy"), data.get("quat")
    if rpy is not None and quat is not None:
        _err(field_, "give either rpy or quat, not both")
    if rpy is not None:
        return rpy_to_matrix(_vector(rpy, _join(field_, "rpy"), 3))
    if quat is not None:
        q = _vector(quat, _join(field_, "quat"), 4)
        try:
            return quat_to_matrix(q)
        except InputError:
            _err(_join(field_, "quat"), f"quaternion has zero norm, got {q.tolist()}")
    return np.eye(3)


def parse_pose(value: Any, field_: str) -> FloatArray:
    """POSE ``{xyz: [3], rpy: [3]}`` or ``{xyz: [3], quat: [x, y, z, w]}`` -> read-only (4, 4).

    Raises:
        SceneError: naming ``field_`` (or a sub-field) and the problem.
    """
    data = _mapping(value, field_)
    _check_keys(data, field_, ("xyz", "rpy", "quat"))
    xyz = data.get("xyz")
    p = np.zeros(3) if xyz is None else _vector(xyz, _join(field_, "xyz"), 3)
    T = make_pose(p, _rotation_entries(data, field_))
    T.flags.writeable = False
    return T


def parse_rotation(value: Any, field_: str) -> FloatArray:
    """ROT ``{rpy: [3]}`` or ``{quat: [x, y, z, w]}`` -> read-only (3, 3) rotation matrix."""
    data = _mapping(value, field_)
    _check_keys(data, field_, ("rpy", "quat"))
    R = np.array(_rotation_entries(data, field_))
    R.flags.writeable = False
    return R


def _identity_pose() -> FloatArray:
    T = np.eye(4)
    T.flags.writeable = False
    return T


def _resolve_file(value: Any, field_: str, base_dir: Path) -> Path:
    name = _string(value, field_)
    path = Path(name).expanduser()
    if not path.is_absolute():
        path = base_dir / path
    path = path.resolve()
    if not path.is_file():
        _err(field_, f"file not found: {path}")
    return path


# --------------------------------------------------------------------------- dataclasses


@dataclass(frozen=True, eq=False)
class RobotSpec:
    """Which robot and where it stands.

    Attributes:
        urdf: packaged model name (``str``, e.g. ``"iiwa14"``) or an absolute URDF ``Path``.
        tip: frame that follows the path; None for the chain's last link.
        base: pose of the URDF root in the world (4, 4).
        margin: required clearance to obstacles [m].
        allowed_collision_pairs: link pairs never checked for self-collision (replaces the
            automatic choice); None for automatic.
        self_collision: whether self-collisions are checked.
    """

    urdf: str | Path = DEFAULT_ROBOT
    tip: str | None = None
    base: FloatArray = field(default_factory=_identity_pose)
    margin: float = 0.0
    allowed_collision_pairs: tuple[tuple[str, str], ...] | None = None
    self_collision: bool = True

    @property
    def is_packaged(self) -> bool:
        """True if ``urdf`` names a packaged model rather than a file."""
        return isinstance(self.urdf, str)


@dataclass(frozen=True, eq=False)
class TaskSpec:
    """What the tool must do: follow ``path`` or reach ``goal`` (exactly one is set).

    Attributes:
        path: tool path description; build it with ``path.build()``.
        goal: goal tool pose in the world (4, 4) for reach tasks.
        gc: fixed configuration (arm, elbow, wrist), each +1 or -1; None to try all 8.
        start_psi: arm angle at the start [rad] in [-pi, pi]; None for free.
    """

    path: PathSpec | None = None
    goal: FloatArray | None = None
    gc: tuple[int, int, int] | None = None
    start_psi: float | None = None

    @property
    def kind(self) -> str:
        """``"path"`` or ``"goal"``."""
        return "path" if self.path is not None else "goal"


@dataclass(frozen=True, eq=False)
class PlannerSettings:
    """Search settings.

    Attributes:
        time_limit: planning time budget [s].
        algorithm: OMPL geometric planner name, one of :data:`KNOWN_PLANNERS`.
        seed: random seed (>= 0).
        max_dpsi_ds: largest allowed |dΨ/ds| [rad per unit s].
        s_resolution: step in ``s`` for feasibility maps and motion checks.
    """

    time_limit: float = 5.0
    algorithm: str = "RRTConnect"
    seed: int = 0
    max_dpsi_ds: float = 20.0
    s_resolution: float = 0.01


@dataclass(frozen=True, eq=False)
class LimitSettings:
    """Timing limits.

    Attributes:
        velocity_scale: fraction of the URDF joint velocity limits, in (0, 1].
        acceleration: joint acceleration limits [rad/s^2], one per joint.
        control_rate: trajectory sampling rate [Hz].
    """

    velocity_scale: float = 1.0
    acceleration: tuple[float, ...] = DEFAULT_ACCELERATION
    control_rate: float = 100.0


@dataclass(frozen=True, eq=False)
class Scene:
    """A validated scene.

    Attributes:
        robot: robot model and placement.
        obstacles: static obstacles (unique names).
        task: the task, or None if the file has none.
        planner: search settings.
        limits: timing limits.
        source: the YAML file it came from (absolute), None if parsed from a mapping.
    """

    robot: RobotSpec = field(default_factory=RobotSpec)
    obstacles: tuple[Obstacle, ...] = ()
    task: TaskSpec | None = None
    planner: PlannerSettings = field(default_factory=PlannerSettings)
    limits: LimitSettings = field(default_factory=LimitSettings)
    source: Path | None = None

    def obstacle(self, name: str) -> Obstacle:
        """The obstacle called ``name``.

        Raises:
            SceneError: no such obstacle.
        """
        for obs in self.obstacles:
            if obs.name == name:
                return obs
        names = ", ".join(o.name for o in self.obstacles) or "none"
        raise SceneError(f"no obstacle named {name!r} (have: {names})", field="obstacles")


# --------------------------------------------------------------------------- section parsers


def _looks_like_path(value: str) -> bool:
    seps = {"/", "\\", os.sep} | ({os.altsep} if os.altsep else set())
    return value.lower().endswith(".urdf") or any(sep in value for sep in seps)


def _parse_robot(value: Any, base_dir: Path) -> RobotSpec:
    f = "robot"
    if value is None:
        return RobotSpec()
    data = _mapping(value, f)
    _check_keys(
        data, f, ("urdf", "tip", "base", "margin", "allowed_collision_pairs", "self_collision")
    )
    urdf: str | Path = DEFAULT_ROBOT
    if data.get("urdf") is not None:
        name = _string(data["urdf"], "robot.urdf")
        urdf = _resolve_file(name, "robot.urdf", base_dir) if _looks_like_path(name) else name
    tip = None if data.get("tip") is None else _string(data["tip"], "robot.tip")
    base = _identity_pose() if data.get("base") is None else parse_pose(data["base"], "robot.base")
    margin = 0.0 if data.get("margin") is None else _number(data["margin"], "robot.margin", ge=0.0)
    pairs: tuple[tuple[str, str], ...] | None = None
    raw_pairs = data.get("allowed_collision_pairs")
    if raw_pairs is not None:
        fp = "robot.allowed_collision_pairs"
        items = _list(raw_pairs, fp, "[linkA, linkB] pairs")
        out = []
        for i, pair in enumerate(items):
            fi = f"{fp}[{i}]"
            two = _list(pair, fi, "2 link names")
            if len(two) != 2:
                _err(fi, f"expected a list of 2 link names, got {_items(len(two))}")
            a, b = _string(two[0], f"{fi}[0]"), _string(two[1], f"{fi}[1]")
            if a == b:
                _err(fi, f"a link cannot be paired with itself, got {a!r} twice")
            out.append((a, b))
        pairs = tuple(out)
    self_collision = (
        True
        if data.get("self_collision") is None
        else _boolean(data["self_collision"], "robot.self_collision")
    )
    return RobotSpec(urdf, tip, base, margin, pairs, self_collision)


def _parse_obstacle(value: Any, f: str, base_dir: Path) -> Obstacle:
    data = _mapping(value, f)
    otype = data.get("type")
    if otype is None:
        union = list(_OBSTACLE_COMMON)
        for names in _OBSTACLE_FIELDS.values():
            union += [n for n in names if n not in union]
        _check_keys(data, f, union)
        _err(_join(f, "type"), f"required key is missing (one of: {', '.join(OBSTACLE_TYPES)})")
    if not isinstance(otype, str) or otype not in OBSTACLE_TYPES:
        _err(
            _join(f, "type"),
            f"unknown obstacle type {_show(otype)} (expected one of: {', '.join(OBSTACLE_TYPES)})",
        )
    _check_keys(
        data, f, _OBSTACLE_COMMON + _OBSTACLE_FIELDS[otype], ("name", *_OBSTACLE_REQUIRED[otype])
    )
    name = _string(data["name"], _join(f, "name"))
    pose = (
        _identity_pose() if data.get("pose") is None else parse_pose(data["pose"], _join(f, "pose"))
    )
    kw: dict[str, Any] = {}
    if otype == "box":
        sz = _vector(data["size"], _join(f, "size"), 3, gt=0.0)
        kw["size"] = (float(sz[0]), float(sz[1]), float(sz[2]))
    if otype in ("cylinder", "sphere", "capsule"):
        kw["radius"] = _number(data["radius"], _join(f, "radius"), gt=0.0)
    if otype in ("cylinder", "capsule"):
        kw["length"] = _number(data["length"], _join(f, "length"), gt=0.0)
    if otype == "mesh":
        path = _resolve_file(data["file"], _join(f, "file"), base_dir)
        raw = data.get("scale")
        if raw is None:
            scale = (1.0, 1.0, 1.0)
        elif isinstance(raw, (list, tuple, np.ndarray)):
            sv = _vector(raw, _join(f, "scale"), 3, gt=0.0)
            scale = (float(sv[0]), float(sv[1]), float(sv[2]))
        else:
            k = _number(raw, _join(f, "scale"), gt=0.0)
            scale = (k, k, k)
        try:
            vertices, faces = load_mesh(path, scale)
        except InputError as exc:
            _err(_join(f, "file"), str(exc))
        kw.update(file=path, scale=scale, vertices=vertices, faces=faces)
    return Obstacle(name=name, type=otype, pose=pose, **kw)


def _parse_obstacles(value: Any, base_dir: Path) -> tuple[Obstacle, ...]:
    if value is None:
        return ()
    items = _list(value, "obstacles", "obstacles")
    out: list[Obstacle] = []
    seen: dict[str, int] = {}
    for i, item in enumerate(items):
        obs = _parse_obstacle(item, f"obstacles[{i}]", base_dir)
        if obs.name in seen:
            _err(
                f"obstacles[{i}].name",
                f"duplicate obstacle name {obs.name!r} (also obstacles[{seen[obs.name]}])",
            )
        seen[obs.name] = i
        out.append(obs)
    return tuple(out)


def _angles(value: Any, f: str) -> tuple[float, float]:
    a = _vector(value, f, 2)
    return float(a[0]), float(a[1])


def parse_path_spec(value: Any, field_: str = "task.path") -> PathSpec:
    """Validate a ``task.path`` mapping (see :mod:`planning.paths`) into a :class:`PathSpec`.

    The path object is built once here, so geometric errors (parallel ellipse axes, identical
    line endpoints, ...) surface as SceneErrors too; ``spec.build()`` returns it.

    Raises:
        SceneError: naming ``field_.<key>`` and the problem.
    """
    data = _mapping(value, field_)
    ptype = data.get("type")
    if ptype is None:
        union = ["type"]
        for names in _PATH_FIELDS.values():
            union += [n for n in names if n not in union]
        _check_keys(data, field_, union)
        _err(_join(field_, "type"), f"required key is missing (one of: {', '.join(PATH_TYPES)})")
    if not isinstance(ptype, str) or ptype not in PATH_TYPES:
        _err(
            _join(field_, "type"),
            f"unknown path type {_show(ptype)} (expected one of: {', '.join(PATH_TYPES)})",
        )
    _check_keys(data, field_, ("type", *_PATH_FIELDS[ptype]), _PATH_REQUIRED[ptype])

    def sub(key: str) -> str:
        return _join(field_, key)

    params: dict[str, Any] = {}
    if ptype == "line":
        params["start"] = parse_pose(data["from"], sub("from"))
        params["end"] = parse_pose(data["to"], sub("to"))
    elif ptype in ("circle", "ellipse"):
        params["center"] = _vector(data["center"], sub("center"), 3)
        if ptype == "circle":
            params["normal"] = _vector(data["normal"], sub("normal"), 3)
            params["radius"] = _number(data["radius"], sub("radius"), gt=0.0)
        else:
            axes = _list(data["axes"], sub("axes"), "two 3-vectors [u, v]")
            if len(axes) != 2:
                _err(sub("axes"), f"expected two 3-vectors [u, v], got {_items(len(axes))}")
            params["axes"] = np.stack(
                [_vector(axes[i], f"{sub('axes')}[{i}]", 3) for i in range(2)]
            )
        if data.get("angles") is not None:
            params["angles"] = _angles(data["angles"], sub("angles"))
        if data.get("orientation") is not None:
            params["orientation"] = parse_rotation(data["orientation"], sub("orientation"))
    else:
        poses = _list(data["poses"], sub("poses"), "poses")
        if len(poses) < 2:
            _err(sub("poses"), f"need at least 2 poses, got {len(poses)}")
        params["poses"] = np.stack(
            [parse_pose(p, f"{sub('poses')}[{i}]") for i, p in enumerate(poses)]
        )
    try:
        path = PATH_TYPES[ptype](**params)
    except PathInputError as exc:
        _err(_join(field_, exc.key) if exc.key else field_, exc.detail)
    return PathSpec(ptype, params, path)


def _parse_task(value: Any) -> TaskSpec | None:
    f = "task"
    if value is None:
        return None
    data = _mapping(value, f)
    _check_keys(data, f, ("path", "goal", "gc", "start_psi"))
    has_path, has_goal = data.get("path") is not None, data.get("goal") is not None
    if has_path == has_goal:
        _err(
            f,
            "give exactly one of 'path' (path following) or 'goal' (reach)"
            + (", not both" if has_path else ""),
        )
    path = parse_path_spec(data["path"], "task.path") if has_path else None
    goal = parse_pose(data["goal"], "task.goal") if has_goal else None
    gc: tuple[int, int, int] | None = None
    if data.get("gc") is not None:
        items = _list(data["gc"], "task.gc", "3 signs (+1 or -1)")
        if len(items) != 3:
            _err("task.gc", f"expected a list of 3 signs (+1 or -1), got {_items(len(items))}")
        signs = []
        for i, x in enumerate(items):
            v = _number(x, f"task.gc[{i}]")
            if v not in (1.0, -1.0):
                _err(f"task.gc[{i}]", f"must be 1 or -1, got {_show(x)}")
            signs.append(int(v))
        gc = (signs[0], signs[1], signs[2])
    start_psi = None
    if data.get("start_psi") is not None:
        psi = _number(data["start_psi"], "task.start_psi")
        if abs(psi) > math.pi + 1e-9:
            _err("task.start_psi", f"must be in [-pi, pi], got {psi:g}")
        start_psi = min(max(psi, -math.pi), math.pi)
    return TaskSpec(path=path, goal=goal, gc=gc, start_psi=start_psi)


def _parse_planner(value: Any) -> PlannerSettings:
    f = "planner"
    if value is None:
        return PlannerSettings()
    data = _mapping(value, f)
    _check_keys(data, f, ("time_limit", "algorithm", "seed", "max_dpsi_ds", "s_resolution"))
    kw: dict[str, Any] = {}
    if data.get("time_limit") is not None:
        kw["time_limit"] = _number(data["time_limit"], "planner.time_limit", gt=0.0)
    if data.get("algorithm") is not None:
        alg = _string(data["algorithm"], "planner.algorithm")
        if alg not in KNOWN_PLANNERS:
            _err(
                "planner.algorithm",
                f"unknown planner {alg!r} (expected one of: {', '.join(KNOWN_PLANNERS)})",
            )
        kw["algorithm"] = alg
    if data.get("seed") is not None:
        kw["seed"] = _integer(data["seed"], "planner.seed", ge=0)
    if data.get("max_dpsi_ds") is not None:
        kw["max_dpsi_ds"] = _number(data["max_dpsi_ds"], "planner.max_dpsi_ds", gt=0.0)
    if data.get("s_resolution") is not None:
        kw["s_resolution"] = _number(data["s_resolution"], "planner.s_resolution", gt=0.0, le=1.0)
    return PlannerSettings(**kw)


def _parse_limits(value: Any) -> LimitSettings:
    f = "limits"
    if value is None:
        return LimitSettings()
    data = _mapping(value, f)
    _check_keys(data, f, ("velocity_scale", "acceleration", "control_rate"))
    kw: dict[str, Any] = {}
    if data.get("velocity_scale") is not None:
        kw["velocity_scale"] = _number(
            data["velocity_scale"], "limits.velocity_scale", gt=0.0, le=1.0
        )
    if data.get("acceleration") is not None:
        acc = _vector(data["acceleration"], "limits.acceleration", 7, gt=0.0)
        kw["acceleration"] = tuple(float(x) for x in acc)
    if data.get("control_rate") is not None:
        kw["control_rate"] = _number(data["control_rate"], "limits.control_rate", gt=0.0)
    return LimitSettings(**kw)


def parse_scene(data: Any, base_dir: Path | str, source: Path | None = None) -> Scene:
    """Validate a scene mapping (as loaded from YAML) into a :class:`Scene`.

    Args:
        data: the top-level mapping.
        base_dir: folder that relative file names (URDF, meshes) are resolved against.
        source: file the mapping came from, stored in :attr:`Scene.source`.

    Raises:
        SceneError: naming the offending field and the problem.
    """
    if not isinstance(data, Mapping):
        raise SceneError(f"top level of a scene must be a mapping, got {_show(data)}")
    top: Mapping[str, Any] = data
    _check_keys(top, "", ("robot", "obstacles", "task", "planner", "limits"))
    base = Path(base_dir).expanduser().resolve()
    return Scene(
        robot=_parse_robot(top.get("robot"), base),
        obstacles=_parse_obstacles(top.get("obstacles"), base),
        task=_parse_task(top.get("task")),
        planner=_parse_planner(top.get("planner")),
        limits=_parse_limits(top.get("limits")),
        source=source,
    )


# --------------------------------------------------------------------------- YAML loading


class _SceneLoader(yaml.SafeLoader):
    """Safe loader with YAML 1.2 floats (``1e-3``) and duplicate-key detection."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        seen: set[Any] = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)  # type: ignore[no-untyped-call]
            try:
                dup = key in seen
            except TypeError:
                continue
            if dup:
                raise yaml.constructor.ConstructorError(
                    "while constructing a mapping",
                    node.start_mark,
                    f"found duplicate key {key!r}",
                    key_node.start_mark,
                )
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


_SceneLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def _yaml_error_line(exc: yaml.YAMLError) -> str:
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or str(exc)
    where = (
        f"line {mark.line + 1}, column {mark.column + 1}" if mark is not None else "unknown line"
    )
    return f"{where}: {' '.join(str(problem).split())}"


def load_scene(path: Path | str) -> Scene:
    """Read and validate a scene YAML file.

    Args:
        path: the file; relative URDF and mesh names inside are resolved against its folder.

    Raises:
        SceneError: missing/unreadable/empty file, YAML syntax error (with line number), or
            an invalid field (naming it).
    """
    p = Path(path).expanduser().resolve()
    if not p.is_file():
        raise SceneError(f"scene file not found: {p}")
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise SceneError(f"cannot read scene file {p}: {exc}") from None
    try:
        data = yaml.load(text, Loader=_SceneLoader)  # a SafeLoader subclass
    except yaml.YAMLError as exc:
        raise SceneError(f"{p}: YAML syntax error at {_yaml_error_line(exc)}") from None
    if data is None:
        raise SceneError(f"{p}: empty scene file")
    if not isinstance(data, Mapping):
        raise SceneError(f"{p}: top level of a scene must be a mapping, got {_show(data)}")
    return parse_scene(data, p.parent, source=p)


# --------------------------------------------------------------------------- packaged scenes


def _scenes_dir() -> Path | None:
    try:
        return data_path("configs", "scenes")
    except PlannerError:
        return None


def packaged_scenes() -> tuple[str, ...]:
    """Names (file stems) of the scenes shipped in ``configs/scenes/``, sorted."""
    folder = _scenes_dir()
    if folder is None:
        return ()
    return tuple(sorted(p.stem for p in folder.iterdir() if p.suffix in (".yaml", ".yml")))


def packaged_scene_path(name: str) -> Path:
    """Path of a packaged scene by name (``"default"`` or ``"default.yaml"``).

    Raises:
        SceneError: no such packaged scene (the message lists those available).
    """
    folder = _scenes_dir()
    if folder is not None and Path(name).name == name:
        for candidate in (name, f"{name}.yaml", f"{name}.yml"):
            p = folder / candidate
            if p.suffix in (".yaml", ".yml") and p.is_file():
                return p
    available = ", ".join(packaged_scenes()) or "none"
    raise SceneError(f"unknown packaged scene {name!r} (available: {available})")
