"""Scene YAML -> validated, immutable :class:`Scene` (robot placement, obstacles, task, settings).

The schema is documented key by key in docs/scenes.md (this module is a little over 400 lines
because this docstring restates the schema's rules, which users read here). Rules applied
everywhere:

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

Keys beyond the basic schema (all optional, defaults in brackets):

- ``robot.allowed_collision_pairs: [[linkA, linkB], ...]`` [null]: link pairs never checked for
  self-collision; when given (even empty) it replaces the automatic choice of skipped pairs.
- ``robot.self_collision: bool`` [true]: check self-collisions at all.
- ``robot.package_paths: [DIR, ...]`` [[]]: folders holding ROS packages, for a xacro
  ``robot.urdf``'s ``$(find pkg)`` and ``package://`` (relative to the YAML file, must exist).
- ``task``: parsed by `planner.app.scene.task` (``path``, ``goal`` or ``segments``; ``start``).
- ``planner.max_dpsi_ds`` [20.0]: largest allowed |dΨ/ds| [rad per unit s] of a plan.
- ``planner.s_resolution`` [0.01]: step in ``s`` for feasibility maps and motion checks, in (0, 1].
- ``planner.seed`` must be an integer >= 0.
- ``limits.control_rate`` [100.0]: trajectory sampling rate [Hz].
- ``limits.jerk`` [`DEFAULT_JERK`]: joint jerk limits [rad/s^3], one number for all joints or
  seven, in [0.1, 1e6]; the jerk of every control step (the difference of consecutive
  accelerations over the step) stays within them (docs/trajectories.md).
- Bounds (values that would allocate or compute without limit are refused, naming the bound):
  ``planner.time_limit`` <= 3600 s, ``planner.s_resolution`` >= 1e-4, ``planner.seed`` <
  2^32, ``limits.velocity_scale`` >= 1e-3, ``limits.acceleration`` in [1e-3, 1e3] rad/s^2,
  ``limits.control_rate`` in [1, 1e4] Hz, ``robot.margin`` <= 1 m, positions and sizes within
  1e4 m; a trajectory of more than 100,000 samples is refused when timed.
- In a POSE, ``xyz`` defaults to zeros; ``rpy`` together with ``quat`` is an error; a quaternion
  is normalised (zero norm is an error). ``ROT`` (path orientations) is a POSE without ``xyz``.
- ``robot`` may be omitted (packaged ``iiwa14``, identity base); ``robot.urdf`` defaults to
  ``iiwa14``. A value ending in ``.urdf`` or ``.xacro`` or containing a path separator is a file
  path (relative to the YAML file, must exist); any other value is a packaged model name, kept
  as given and resolved by the robot loader.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from planner.app.scene.obstacles import MAX_OBSTACLES, parse_obstacles
from planner.app.scene.packaged import packaged_scene_path, packaged_scenes
from planner.app.scene.placement import PlacementSpec, parse_placement
from planner.app.scene.task import parse_task
from planner.app.scene.yaml_loader import YamlLimitError, load_yaml_file, yaml_error_line
from planner.core.schema import (
    as_bool,
    as_integer,
    as_list,
    as_mapping,
    as_number,
    as_string,
    as_vector,
    check_keys,
    count_items,
    fail,
    identity_pose,
    parse_pose,
    parse_rotation,
    resolve_file,
    show_value,
)
from planner.core.types import FloatArray
from planner.errors import SceneError
from planner.planning.paths.spec import parse_path_spec
from planner.planning.search.types import OBJECTIVE_TYPES, SUPPORTED_ALGORITHMS
from planner.planning.task.spec import TaskSpec
from planner.sets.obstacles import Obstacle

logger = logging.getLogger(__name__)

if TYPE_CHECKING:
    from planner.robot.model import Robot

__all__ = [
    "DEFAULT_ACCELERATION",
    "DEFAULT_JERK",
    "DEFAULT_ROBOT",
    "KNOWN_PLANNERS",
    "LimitSettings",
    "PlannerSettings",
    "RobotSpec",
    "Scene",
    "TaskSpec",
    "load_scene",
    "packaged_scene_path",
    "packaged_scenes",
    "parse_path_spec",
    "parse_pose",
    "parse_rotation",
    "parse_scene",
    "robot_for_scene",
]


#: OMPL geometric planners accepted by ``planner.algorithm``: those `planning.search.psi_search`
#: drives (a
#: constant, so that reading a scene imports no OMPL; the search reports one the installed
#: bindings lack when it runs).
KNOWN_PLANNERS: tuple[str, ...] = SUPPORTED_ALGORITHMS

#: Default joint acceleration limits [rad/s^2] (docs/scenes.md, ``limits.acceleration``).
DEFAULT_ACCELERATION: tuple[float, ...] = (8.57, 8.57, 8.74, 11.36, 12.23, 15.72, 15.72)

#: Default joint jerk limits [rad/s^3]: DEFAULT_ACCELERATION reached from rest in 0.05 s (KUKA
#: publishes no jerk limit for the iiwa; docs/trajectories.md says why this ramp).
DEFAULT_JERK: tuple[float, ...] = tuple(round(a / 0.05, 6) for a in DEFAULT_ACCELERATION)
#: Accepted range of ``limits.jerk`` [rad/s^3].
JERK_RANGE = (0.1, 1e6)

#: Default robot model (packaged name).
DEFAULT_ROBOT = "iiwa14"

# Bounds on values that would otherwise allocate or compute without limit (hostile input):
# time_limit [s], s_resolution, velocity_scale, acceleration [rad/s^2], control_rate [Hz],
# margin [m].
MAX_TIME_LIMIT_S, MIN_S_RESOLUTION, MIN_VELOCITY_SCALE = 3600.0, 1e-4, 1e-3
ACCELERATION_RANGE, CONTROL_RATE_RANGE, MAX_MARGIN_M = (1e-3, 1e3), (1.0, 1e4), 1.0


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
        package_paths: absolute folders holding ROS packages (for xacro files).
    """

    urdf: str | Path = DEFAULT_ROBOT
    tip: str | None = None
    base: FloatArray = field(default_factory=identity_pose)
    margin: float = 0.0
    allowed_collision_pairs: tuple[tuple[str, str], ...] | None = None
    self_collision: bool = True
    package_paths: tuple[Path, ...] = ()

    @property
    def is_packaged(self) -> bool:
        """True if ``urdf`` names a packaged model rather than a file."""
        return isinstance(self.urdf, str)


@dataclass(frozen=True, eq=False)
class PlannerSettings:
    """Search settings.

    Attributes:
        time_limit: planning time budget [s].
        algorithm: OMPL geometric planner name, one of :data:`KNOWN_PLANNERS`.
        seed: random seed (>= 0).
        max_dpsi_ds: largest allowed |dΨ/ds| [rad per unit s].
        s_resolution: step in ``s`` for feasibility maps and motion checks.
        objective: ``(type, joint_scale [rad], clearance_scale [m])``; type ``margin``,
            ``length`` or ``feasible`` (planner.planning.objectives.objective.Objective).
    """

    time_limit: float = 5.0
    algorithm: str = "RRTConnect"
    seed: int = 0
    max_dpsi_ds: float = 20.0
    s_resolution: float = 0.01
    objective: tuple[str, float, float] = ("margin", 0.1, 0.02)


@dataclass(frozen=True, eq=False)
class LimitSettings:
    """Timing limits.

    Attributes:
        velocity_scale: fraction of the URDF joint velocity limits, in (0, 1].
        acceleration: joint acceleration limits [rad/s^2], one per joint.
        control_rate: trajectory sampling rate [Hz].
        joint_margin: keep every joint this far inside its limits [rad] (hard constraint).
        jerk: joint jerk limits [rad/s^3], one per joint.
    """

    velocity_scale: float = 1.0
    acceleration: tuple[float, ...] = DEFAULT_ACCELERATION
    control_rate: float = 100.0
    joint_margin: float = 0.0
    jerk: tuple[float, ...] = DEFAULT_JERK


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
        placement: the region `planner place` searches for the base, or None.
    """

    robot: RobotSpec = field(default_factory=RobotSpec)
    obstacles: tuple[Obstacle, ...] = ()
    task: TaskSpec | None = None
    planner: PlannerSettings = field(default_factory=PlannerSettings)
    limits: LimitSettings = field(default_factory=LimitSettings)
    source: Path | None = None
    placement: PlacementSpec | None = None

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
    return value.lower().endswith((".urdf", ".xacro")) or any(sep in value for sep in seps)


def _parse_robot(value: Any, base_dir: Path) -> RobotSpec:
    f = "robot"
    if value is None:
        return RobotSpec()
    data = as_mapping(value, f)
    check_keys(
        data,
        f,
        (
            "urdf",
            "tip",
            "base",
            "margin",
            "allowed_collision_pairs",
            "self_collision",
            "package_paths",
        ),
    )
    urdf: str | Path = DEFAULT_ROBOT
    if data.get("urdf") is not None:
        name = as_string(data["urdf"], "robot.urdf")
        urdf = resolve_file(name, "robot.urdf", base_dir) if _looks_like_path(name) else name
    tip = None if data.get("tip") is None else as_string(data["tip"], "robot.tip")
    base = identity_pose() if data.get("base") is None else parse_pose(data["base"], "robot.base")
    margin = (
        0.0
        if data.get("margin") is None
        else as_number(data["margin"], "robot.margin", ge=0.0, le=MAX_MARGIN_M)
    )
    pairs: tuple[tuple[str, str], ...] | None = None
    raw_pairs = data.get("allowed_collision_pairs")
    if raw_pairs is not None:
        fp = "robot.allowed_collision_pairs"
        items = as_list(raw_pairs, fp, "[linkA, linkB] pairs")
        out = []
        for i, pair in enumerate(items):
            fi = f"{fp}[{i}]"
            two = as_list(pair, fi, "2 link names")
            if len(two) != 2:
                fail(fi, f"expected a list of 2 link names, got {count_items(len(two))}")
            a, b = as_string(two[0], f"{fi}[0]"), as_string(two[1], f"{fi}[1]")
            if a == b:
                fail(fi, f"a link cannot be paired with itself, got {a!r} twice")
            out.append((a, b))
        pairs = tuple(out)
    self_collision = (
        True
        if data.get("self_collision") is None
        else as_bool(data["self_collision"], "robot.self_collision")
    )
    dirs: list[Path] = []
    if data.get("package_paths") is not None:
        fp = "robot.package_paths"
        for i, item in enumerate(as_list(data["package_paths"], fp, "folders")):
            d = Path(as_string(item, f"{fp}[{i}]")).expanduser()
            d = (d if d.is_absolute() else base_dir / d).resolve()
            if not d.is_dir():
                fail(f"{fp}[{i}]", f"folder not found: {d}")
            dirs.append(d)
    return RobotSpec(urdf, tip, base, margin, pairs, self_collision, tuple(dirs))


def _parse_planner(value: Any) -> PlannerSettings:
    f = "planner"
    if value is None:
        return PlannerSettings()
    data = as_mapping(value, f)
    check_keys(
        data, f, ("time_limit", "algorithm", "seed", "max_dpsi_ds", "s_resolution", "objective")
    )
    kw: dict[str, Any] = {}
    if data.get("time_limit") is not None:
        kw["time_limit"] = as_number(
            data["time_limit"], "planner.time_limit", gt=0.0, le=MAX_TIME_LIMIT_S
        )
    if data.get("algorithm") is not None:
        alg = as_string(data["algorithm"], "planner.algorithm")
        if alg not in KNOWN_PLANNERS:
            fail(
                "planner.algorithm",
                f"unknown planner {alg!r} (expected one of: {', '.join(KNOWN_PLANNERS)})",
            )
        kw["algorithm"] = alg
    if data.get("seed") is not None:
        kw["seed"] = as_integer(data["seed"], "planner.seed", ge=0, le=2**32 - 1)
    if data.get("max_dpsi_ds") is not None:
        kw["max_dpsi_ds"] = as_number(data["max_dpsi_ds"], "planner.max_dpsi_ds", gt=0.0, le=1e4)
    if data.get("s_resolution") is not None:
        kw["s_resolution"] = as_number(
            data["s_resolution"], "planner.s_resolution", ge=MIN_S_RESOLUTION, le=1.0
        )
    if data.get("objective") is not None:
        kw["objective"] = _parse_objective(data["objective"])
    return PlannerSettings(**kw)


def _parse_objective(value: Any) -> tuple[str, float, float]:
    f = "planner.objective"
    data = as_mapping(value, f)
    check_keys(data, f, ("type", "joint_scale", "clearance_scale"))
    kind = "margin" if data.get("type") is None else as_string(data["type"], f"{f}.type")
    if kind not in OBJECTIVE_TYPES:
        fail(f"{f}.type", f"expected one of {', '.join(OBJECTIVE_TYPES)}, got {kind!r}")
    js = data.get("joint_scale")
    cs = data.get("clearance_scale")
    return (
        kind,
        0.1 if js is None else as_number(js, f"{f}.joint_scale", gt=0.0),
        0.02 if cs is None else as_number(cs, f"{f}.clearance_scale", gt=0.0),
    )


def _parse_limits(value: Any) -> LimitSettings:
    f = "limits"
    if value is None:
        return LimitSettings()
    data = as_mapping(value, f)
    check_keys(data, f, ("velocity_scale", "acceleration", "control_rate", "joint_margin", "jerk"))
    kw: dict[str, Any] = {}
    if data.get("velocity_scale") is not None:
        kw["velocity_scale"] = as_number(
            data["velocity_scale"], "limits.velocity_scale", ge=MIN_VELOCITY_SCALE, le=1.0
        )
    if data.get("acceleration") is not None:
        acc = as_vector(
            data["acceleration"],
            "limits.acceleration",
            7,
            ge=ACCELERATION_RANGE[0],
            le=ACCELERATION_RANGE[1],
        )
        kw["acceleration"] = tuple(float(x) for x in acc)
    if data.get("control_rate") is not None:
        kw["control_rate"] = as_number(
            data["control_rate"],
            "limits.control_rate",
            ge=CONTROL_RATE_RANGE[0],
            le=CONTROL_RATE_RANGE[1],
        )
    if data.get("joint_margin") is not None:
        kw["joint_margin"] = as_number(data["joint_margin"], "limits.joint_margin", ge=0.0, le=1.0)
    if data.get("jerk") is not None:
        kw["jerk"] = _parse_jerk(data["jerk"])
    return LimitSettings(**kw)


def _parse_jerk(value: Any) -> tuple[float, ...]:
    """``limits.jerk``: one number for all seven joints, or seven numbers [rad/s^3]."""
    f = "limits.jerk"
    lo, hi = JERK_RANGE
    if isinstance(value, (list, tuple)):
        if len(value) != 7:
            fail(f, f"expected a positive number or 7 numbers, got {count_items(len(value))}")
        return tuple(float(x) for x in as_vector(value, f, 7, ge=lo, le=hi))
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        fail(f, f"expected a positive number or 7 numbers, got {show_value(value)}")
    return (as_number(value, f, ge=lo, le=hi),) * 7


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
        raise SceneError(f"top level of a scene must be a mapping, got {show_value(data)}")
    top: Mapping[str, Any] = data
    check_keys(top, "", ("robot", "obstacles", "task", "planner", "limits", "placement"))
    base = Path(base_dir).expanduser().resolve()
    return Scene(
        robot=_parse_robot(top.get("robot"), base),
        obstacles=parse_obstacles(top.get("obstacles"), base),
        task=parse_task(top.get("task")),
        planner=_parse_planner(top.get("planner")),
        limits=_parse_limits(top.get("limits")),
        source=source,
        placement=parse_placement(top.get("placement")),
    )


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
        data = load_yaml_file(p, {"obstacles": MAX_OBSTACLES})
    except (OSError, UnicodeDecodeError) as exc:
        raise SceneError(f"cannot read scene file {p}: {exc}") from None
    except YamlLimitError as exc:
        raise SceneError(f"{p}: YAML refused at {yaml_error_line(exc)}") from None
    except yaml.YAMLError as exc:
        raise SceneError(f"{p}: YAML syntax error at {yaml_error_line(exc)}") from None
    if data is None:
        raise SceneError(f"{p}: empty scene file")
    if not isinstance(data, Mapping):
        raise SceneError(f"{p}: top level of a scene must be a mapping, got {show_value(data)}")
    return parse_scene(data, p.parent, source=p)


def robot_for_scene(scene: Scene) -> Robot:
    """Load the scene's robot (its URDF or xacro, tip and package paths), placed at its base."""
    from planner.robot.model import load_robot

    spec = scene.robot
    return load_robot(spec.urdf, tip=spec.tip, base=spec.base, package_paths=spec.package_paths)
