"""The scene's frozen types (robot, planner and limit settings, the scene) and their defaults."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from planner.app.scene.placement import PlacementSpec
from planner.core.schema import (
    identity_pose,
)
from planner.core.types import FloatArray
from planner.errors import SceneError
from planner.planning.search.types import SUPPORTED_ALGORITHMS
from planner.planning.task.spec import TaskSpec
from planner.sets.obstacles import Obstacle

if TYPE_CHECKING:
    pass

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
