"""Scene YAML -> validated, immutable :class:`Scene` (robot placement, obstacles, task, settings).

The schema is documented key by key in docs/scenes.md; this docstring restates its rules (the
types are in `planner.app.scene.types`, the robot, planner and limits sections are parsed by
`planner.app.scene.sections`). Rules applied everywhere:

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
  with trimesh (any format it knows: STL, OBJ, PLY, ...) and scaled by ``scale`` in its own frame;
  ``pointcloud.file`` (PLY, PCD, XYZ / CSV, ``.npy``) is downsampled to cubes of ``resolution``
  (`planner.app.scene.pointcloud`, `planner.sets.collision.cloud`).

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

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from planner.app.scene.obstacles import MAX_OBSTACLES, parse_obstacles
from planner.app.scene.packaged import packaged_scene_path, packaged_scenes
from planner.app.scene.placement import parse_placement
from planner.app.scene.sections import parse_limits, parse_planner, parse_robot
from planner.app.scene.task import parse_task
from planner.app.scene.types import (
    DEFAULT_ACCELERATION,
    DEFAULT_JERK,
    DEFAULT_ROBOT,
    KNOWN_PLANNERS,
    LimitSettings,
    PlannerSettings,
    RobotSpec,
    Scene,
)
from planner.app.scene.yaml_loader import YamlLimitError, load_yaml_file, yaml_error_line
from planner.core.schema import check_keys, parse_pose, parse_rotation, show_value
from planner.errors import SceneError
from planner.planning.paths.spec import parse_path_spec
from planner.planning.task.spec import TaskSpec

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
        robot=parse_robot(top.get("robot"), base),
        obstacles=parse_obstacles(top.get("obstacles"), base),
        task=parse_task(top.get("task")),
        planner=parse_planner(top.get("planner")),
        limits=parse_limits(top.get("limits")),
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
