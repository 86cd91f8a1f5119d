"""The 3-D view of a plan (or of a failed plan) as a self-contained ``scene.html``.

The scene is built with Pinocchio's MeshcatVisualizer (the robot's collision geometry, the
geometry the planner checks; obstacles as Pinocchio geometry objects of their coal shapes) and
meshcat's animation (one keyframe per control step, at most `MAX_FPS` a second, played in real
time), recorded by `planner.app.outputs.view_html.SceneRecorder` and written with meshcat's viewer
inlined. Shown: the obstacles, the tool path (orange line), the robot moving, its start and end
configurations as transparent ghosts (green, blue). A failed plan shows the blocking pose at the
failing s, with the colliding robot link and obstacle (or self-colliding links) in red.
"""

from __future__ import annotations

import logging
import math
import warnings
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from planner.app.outputs.failure_pose import shown_pose
from planner.app.outputs.view_cloud import draw_cloud
from planner.app.outputs.view_html import (
    PageInfo,
    SceneRecorder,
    import_meshcat,
    meshcat_visualizer_class,
)

if TYPE_CHECKING:
    from planner.app.result import PlanResult
    from planner.app.scene import Scene
    from planner.errors import NoPlanError
    from planner.robot.model import Robot

log = logging.getLogger(__name__)

__all__ = ["MAX_FPS", "failure_page", "plan_page", "write_failure_view", "write_view"]

#: Most keyframes per second of motion (the viewer interpolates between them).
MAX_FPS = 50.0
ROBOT_RGBA = (0.80, 0.82, 0.88, 1.0)
START_RGBA = (0.20, 0.80, 0.30, 0.30)
END_RGBA = (0.25, 0.45, 0.95, 0.30)
OBSTACLE_RGBA = (0.70, 0.55, 0.40, 1.0)
HIT_RGBA = (0.95, 0.10, 0.10, 1.0)
PATH_COLOR = 0xFF8800
#: Samples of the tool path drawn as a line.
PATH_SAMPLES = 400


def write_view(result: PlanResult, path: Path) -> Path:
    """Write the view of a plan to ``path`` (folders created); return ``path``."""
    return _write(plan_page(result), path)


def write_failure_view(
    scene: Scene, error: NoPlanError, path: Path, *, robot: Robot | None = None
) -> Path:
    """Write the view of a failed plan to ``path`` (folders created); return ``path``.

    Args:
        scene: the scene that failed.
        error: the failure; its ``s``, ``gc``, ``psi``, ``blocker`` and ``segment`` (each may be
            missing or None) say what to show.
        path: the HTML file to write.
        robot: the scene's robot if already loaded.
    """
    return _write(failure_page(scene, error, robot=robot), path)


def plan_page(result: PlanResult) -> str:
    """The HTML of a plan's view: the motion animated, start and end shown, segments named."""
    scene, robot, traj = result.scene, result.robot, result.trajectory
    t = np.asarray(traj.t, dtype=float)
    q = np.asarray(traj.q, dtype=float)
    segments = _segments(result, t)
    tool = _tool_line(scene, robot, q, several=len(segments) > 1)
    duration = float(t[-1])
    page = PageInfo(
        title=f"{_scene_name(scene)}: plan found",
        lines=(
            f"gc {tuple(int(v) for v in result.gc)}, {result.planner_name}; "
            f"motion {duration:.2f} s, min clearance {result.min_clearance_m * 1000:.1f} mm",
            "green: start, blue: end, orange: tool path",
        ),
        duration=duration,
        segments=segments,
        camera=_camera(robot, tool, scene),
    )
    b = _Builder(page)
    b.obstacles(scene.obstacles)
    b.line("tool_path", tool)
    b.robot(robot, "start", q[0], START_RGBA)
    b.robot(robot, "end", q[-1], END_RGBA)
    viz = b.robot(robot, "robot", q[0], ROBOT_RGBA)
    b.animate(viz, t, q)
    return b.html()


def failure_page(scene: Scene, error: NoPlanError, *, robot: Robot | None = None) -> str:
    """The HTML of a failed plan's view: the blocking pose at the failing s, the pair in red."""
    from planner.app.scene import robot_for_scene

    robot = robot or robot_for_scene(scene)
    s = getattr(error, "s", float("nan"))
    gc, psi = getattr(error, "gc", None), getattr(error, "psi", None)
    blocker, segment = getattr(error, "blocker", None), getattr(error, "segment", None)
    names = tuple(getattr(blocker, "names", None) or ())
    obstacle_names = {o.name for o in scene.obstacles}
    hit_obstacles = {n for n in names if n in obstacle_names}
    hit_links = {n for n in names if n not in obstacle_names}
    joint = getattr(blocker, "joint", None)
    if joint is not None:
        hit_links |= {_joint_link(robot, int(joint))}
    path = scene.task.path.build() if scene.task and scene.task.path else None
    tool = path.position(np.linspace(0.0, 1.0, PATH_SAMPLES)) if path else np.zeros((0, 3))

    first = str(error).splitlines()[0] if str(error) else type(error).__name__
    lines = [first]
    where = f"segment {segment}, " if segment is not None else ""
    T = getattr(error, "pose", None)
    if path is not None and s is not None and math.isfinite(s):
        T = path.pose(min(max(float(s), 0.0), 1.0))
        where += f"s = {float(s):.4f}, "
    shown = shown_pose(scene, robot, T, gc, psi, where)
    if shown is not None:
        lines.append(shown.label)
        hit_links |= {n for n in shown.pair if n not in obstacle_names}
        hit_obstacles |= {n for n in shown.pair if n in obstacle_names}
    else:
        lines.append("no robot pose to show (the tool pose is out of reach)")
    if blocker is not None:
        lines.append(f"blocked by {blocker}" + (f": red {', '.join(names)}" if names else ""))
    lines.append("orange: tool path; yellow sphere: the failing tool pose")

    page = PageInfo(
        title=f"{_scene_name(scene)}: no plan",
        lines=tuple(lines),
        camera=_camera(robot, tool, scene),
        failed=True,
    )
    b = _Builder(page)
    b.obstacles(scene.obstacles, hit=hit_obstacles)
    b.line("tool_path", tool)
    if T is not None:
        b.marker("failing_pose", T)
    if shown is not None:
        b.robot(robot, "robot", shown.q, ROBOT_RGBA, hit_links=hit_links)
    return b.html()


class _Builder:
    """Puts robots, obstacles, lines and the animation into one recorded meshcat scene."""

    def __init__(self, page: PageInfo) -> None:
        meshcat = import_meshcat()
        self.recorder = SceneRecorder(page)
        self.vis = meshcat.Visualizer(window=self.recorder)

    def obstacles(
        self, obstacles: Iterable[Any], hit: set[str] | frozenset[str] = frozenset()
    ) -> None:
        """Static obstacles (their coal shapes via Pinocchio's converter), ``hit`` in red."""
        import pinocchio as pin

        obstacles = list(obstacles)
        for ob in obstacles:
            if getattr(ob, "type", None) == "pointcloud":
                draw_cloud(self.vis, ob, HIT_RGBA if ob.name in hit else OBSTACLE_RGBA)
        obstacles = [ob for ob in obstacles if getattr(ob, "type", None) != "pointcloud"]
        if not obstacles:
            return
        gm = pin.GeometryModel()
        for ob in obstacles:
            T = np.asarray(ob.placement, dtype=float)
            go = pin.GeometryObject(ob.name, 0, pin.SE3(T[:3, :3], T[:3, 3]), ob.geometry())
            go.meshColor = np.array(HIT_RGBA if ob.name in hit else OBSTACLE_RGBA)
            gm.addGeometryObject(go)
        viz = self._visualizer(pin.Model(), gm, "obstacles")
        viz.display(np.zeros(0))

    def robot(
        self,
        robot: Robot,
        root: str,
        q: ArrayLike,
        rgba: Sequence[float],
        *,
        hit_links: set[str] | frozenset[str] = frozenset(),
    ) -> Any:
        """The robot's collision geometry under node ``root``, at ``q``; ``hit_links`` in red."""
        gm = robot.collision_model.copy()  # the robot's own model stays untouched
        frames = robot.model.frames
        for go in gm.geometryObjects:
            link = str(frames[int(go.parentFrame)].name)
            go.meshColor = np.array(HIT_RGBA if link in hit_links else rgba)
        self.vis[root].set_transform(np.asarray(robot.base, dtype=float))
        viz = self._visualizer(robot.model, gm, root)
        viz.display(np.asarray(q, dtype=float))
        return viz

    def _visualizer(self, model: Any, geometry: Any, root: str) -> Any:
        viz = meshcat_visualizer_class()(model, None, geometry)
        viz.initViewer(viewer=self.vis)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            viz.loadViewerModel(rootNodeName=root)
        for w in caught:  # a geometry Pinocchio cannot draw is left out, not fatal
            log.warning("3-D view: %s", w.message)
        return viz

    def line(self, name: str, points: np.ndarray) -> None:
        """A polyline through ``points`` (N, 3) [m, world]."""
        import meshcat.geometry as mg

        if len(points) < 2:
            return
        geom = mg.PointsGeometry(np.ascontiguousarray(np.asarray(points, dtype=np.float32).T))
        self.vis[name].set_object(mg.Line(geom, mg.LineBasicMaterial(color=PATH_COLOR)))

    def marker(self, name: str, T: np.ndarray) -> None:
        """A small yellow sphere and a frame triad at pose ``T`` (4, 4)."""
        import meshcat.geometry as mg

        self.vis[name]["ball"].set_object(mg.Sphere(0.02), mg.MeshLambertMaterial(color=0xFFD000))
        self.vis[name]["axes"].set_object(mg.triad(0.08))
        self.vis[name].set_transform(np.asarray(T, dtype=float))

    def animate(self, viz: Any, t: np.ndarray, q: np.ndarray) -> None:
        """Keyframes of ``viz``'s robot at times ``t`` [s] for joints ``q`` (N, 7)."""
        from meshcat.animation import Animation

        if len(t) < 2:
            return
        rate = (len(t) - 1) / max(float(t[-1] - t[0]), 1e-9)
        stride = max(1, math.ceil(rate / MAX_FPS))
        idx = sorted(set(range(0, len(t), stride)) | {len(t) - 1})
        fps = 100.0  # frame numbers are t * fps: any fps plays in real time
        anim = Animation(default_framerate=fps)
        try:
            for k in idx:
                viz.viewer = anim.at_frame(self.vis, float(t[k]) * fps)
                viz.display(q[k])
        finally:
            viz.viewer = self.vis
        self.vis.set_animation(anim, play=True, repetitions=1)

    def html(self) -> str:
        """The self-contained page (meshcat's static export of the recorded scene)."""
        return str(self.vis.static_html())


def _write(html: str, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(html, encoding="utf-8")
    log.info("3-D view: %s (%.1f MB)", path, len(html) / 1e6)
    return path


def _segments(result: Any, t: np.ndarray) -> tuple[tuple[float, str], ...]:
    """(start time, name) per named segment; one unnamed segment when the result has none."""
    names = getattr(result, "segment_names", None)
    index = getattr(result, "segment_index", None)
    if not names:
        return ()
    names = [str(n) for n in names]
    if index is None or len(index) != len(t):
        return ((0.0, names[0]),) if len(names) == 1 else ((0.0, " / ".join(names)),)
    index = np.asarray(index, dtype=int)
    starts = [0, *np.flatnonzero(np.diff(index) != 0) + 1]
    return tuple(
        (float(t[k]), names[index[k]] if 0 <= index[k] < len(names) else str(index[k]))
        for k in starts
    )


def _tool_line(scene: Scene, robot: Robot, q: np.ndarray, *, several: bool) -> np.ndarray:
    """The scene's tool path (N, 3), or the tool's trace along q for reach / several segments."""
    if not several and scene.task is not None and scene.task.path is not None:
        return scene.task.path.build().position(np.linspace(0.0, 1.0, PATH_SAMPLES))
    return np.asarray(robot.fk_batch(q)[:, :3, 3], dtype=float)


def _camera(
    robot: Robot, tool: np.ndarray, scene: Scene
) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Camera position and target [m, world]: in front of the arm, slightly to its right."""
    base = np.asarray(robot.base, dtype=float)[:3, 3]
    pts = [base, base + [0.0, 0.0, 1.0]]
    if len(tool):
        pts.extend(np.asarray(tool, dtype=float))
    pts.extend(np.asarray(o.placement, dtype=float)[:3, 3] for o in scene.obstacles)
    P = np.asarray(pts)
    target = 0.5 * (P.min(axis=0) + P.max(axis=0))
    extent = max(float(np.linalg.norm(P - target, axis=1).max()), 0.5)
    fwd = target[:2] - base[:2]
    fwd = fwd / np.linalg.norm(fwd) if np.linalg.norm(fwd) > 1e-6 else np.array([1.0, 0.0])
    c, s_ = math.cos(-0.9), math.sin(-0.9)
    side = np.array([c * fwd[0] - s_ * fwd[1], s_ * fwd[0] + c * fwd[1]])
    direction = np.array([side[0], side[1], 0.6])
    direction /= np.linalg.norm(direction)
    eye = target + 2.3 * extent * direction
    return (
        (float(eye[0]), float(eye[1]), float(eye[2])),
        (float(target[0]), float(target[1]), float(target[2])),
    )


def _joint_link(robot: Robot, joint: int) -> str:
    """Name of the link moved by joint ``joint`` (1..7)."""
    from planner.sets.collision.geometry import joint_link_names

    return joint_link_names(robot).get(joint, f"joint {joint}")


def _scene_name(scene: Scene) -> str:
    source = getattr(scene, "source", None)
    return source.name if source is not None else "scene"
