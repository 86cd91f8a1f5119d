"""The state of one task plan and its segments in turn: free motions, paths, goals (the
`SegmentPlanner` of `planner.planning.task.plan.plan_task`)."""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from dataclasses import replace
from typing import TYPE_CHECKING, Any

import numpy as np

from planner.core.angles import wrap_angle
from planner.core.poses import pose_error
from planner.core.types import FloatArray
from planner.errors import NoPlanError, SceneError
from planner.planning.task.spec import (
    GoalSegment,
    PathSegment,
    Segment,
    TaskSpec,
)
from planner.planning.task.types import Piece, SegmentPlan, TaskSettings
from planner.robot.ik import GC

if TYPE_CHECKING:
    from planner.planning.maps.feasibility import Progress
    from planner.planning.paths.spec import CartesianPath
    from planner.planning.search.types import SearchSettings
    from planner.planning.strategies.follow import PathFollow
    from planner.planning.strategies.problem import PathProblem
    from planner.planning.timing.trajectory import Trajectory
    from planner.robot.model import Robot

log = logging.getLogger(__name__)

__all__ = ["AT_POSE_TOL", "NEXT_PATH_TOL", "SAME_Q_TOL", "SegmentPlanner"]

#: The tool is "already at" a pose when it is this close (position [m] and rotation [rad]).
AT_POSE_TOL = 1e-9
#: A goal this close to the next path's first pose (position [m], rotation [rad]) is taken where
#: that path starts.
NEXT_PATH_TOL = 1e-6
#: Configurations closer than this [rad] (largest joint difference) are the same: no motion.
SAME_Q_TOL = 1e-9


class SegmentPlanner:
    """State of one task plan: where the robot is, the pieces so far, the stage times."""

    def __init__(
        self,
        robot: Robot,
        collision: Any,
        task: TaskSpec,
        settings: TaskSettings,
        progress: Progress | None,
    ) -> None:
        from planner.planning.motion.joint_motion import JointSpaceChecker

        self.robot, self.collision, self.task, self.settings = robot, collision, task, settings
        self.progress = progress
        self.gcs = (GC.coerce(task.gc),) if task.gc is not None else GC.all()
        self.checker = JointSpaceChecker(robot, collision, joint_margin=settings.joint_margin)
        self.times = dict.fromkeys(("map", "search", "goal", "motion", "timing", "check"), 0.0)
        self.pieces: list[Piece] = []
        self.q: FloatArray | None = None if task.start is None else np.array(task.start, float)
        self.first_path = True
        self.n_motions = 0
        #: what is being planned and at which s, for a failure message
        self.where: tuple[str, float] = ("", float("nan"))
        #: a path planned ahead (to choose the goal of the segment before it) and its plan
        self.pending: tuple[CartesianPath, PathFollow] | None = None

    # ------------------------------------------------------------------ pieces
    def free(self, segment: int, q_to: FloatArray, where: str) -> None:
        """Append a free motion from the current configuration to q_to (none if already there).

        Args:
            segment: the task segment it belongs to.
            q_to: (7,) the configuration to move to [rad].
            where: what the motion is, for a failure message ("the free motion to its goal").
        """
        from planner.planning.motion.free_motion import timed_free_motion

        q_from = self.q
        if q_from is None or float(np.max(np.abs(q_to - q_from))) <= SAME_Q_TOL:
            self.q = q_to
            return
        self.where = (where, float("nan"))
        search = self.settings.search
        options = replace(search, seed=search.seed + self.n_motions)
        self.n_motions += 1
        fm = timed_free_motion(
            self.checker, q_from, q_to, self.settings.motion, options,
            pos_lower=self.robot.lower, pos_upper=self.robot.upper,
        )  # fmt: skip
        self.times["motion"] += fm.plan_time
        self.times["timing"] += fm.timing_time
        traj = fm.trajectory
        psi = wrap_angle(self.robot.arm_angle(traj.q)[0])
        self._append(segment, "free", traj, psi, None, None, fm.motion.algorithm)
        self.q = q_to

    def path(self, segment: int, path: CartesianPath) -> None:
        """Append the path (after a free motion to its first configuration, if needed)."""
        from planner.planning.timing.parameterize import time_parameterize

        self.where = ("the path", float("nan"))
        if self.pending is not None and self.pending[0] is path:
            fol = self.pending[1]  # planned already, to choose the goal before it
        else:
            fol = self._follow(path)
        self.pending = None
        q_path = np.array(fol.q)
        if self.q is not None and float(np.max(np.abs(q_path[0] - self.q))) <= SAME_Q_TOL:
            q_path[0] = self.q  # the same configuration: join exactly
        self.free(segment, q_path[0], "the free motion to the path's first configuration")
        self.where = ("the path", float("nan"))
        m = self.settings.motion
        t0 = time.perf_counter()
        if m.jerk is not None:  # the polyline's corners would be a sawtooth of the joints
            from planner.planning.timing.psi_smoothing import smooth_follow

            fol = smooth_follow(self.robot, self.collision, path, fol, self.settings.joint_margin)
            q_path = np.array(fol.q)
            q_path[0] = self.q if self.q is not None else q_path[0]
        traj = time_parameterize(
            fol.s, q_path, m.velocity, m.acceleration, control_rate=m.control_rate,
            pos_lower=self.robot.lower, pos_upper=self.robot.upper, jerk_limits=m.jerk,
        )  # fmt: skip
        self.times["timing"] += time.perf_counter() - t0
        psi = wrap_angle(fol.psi_path.psi_at(traj.s))
        self._append(segment, "path", traj, psi, path, fol, fol.psi_path.planner_name)
        self.q = np.array(traj.q[-1])

    def _follow(self, path: CartesianPath) -> PathFollow:
        """Ψ(s) for the path: from the current configuration's GC and Ψ where that works."""
        from planner.planning.strategies.follow import plan_path
        from planner.sets.feasible import feasible_set

        s = self.settings.search
        start_psi = self.task.start_psi if self.first_path else None
        self.first_path = False
        if self.q is not None and start_psi is None:
            psi_q, g_q = self.robot.arm_angle(self.q)
            if g_q in self.gcs:
                t0 = time.perf_counter()
                fs = feasible_set(self.robot, self.collision, path.pose(0.0), g_q)
                self.times["map"] += time.perf_counter() - t0
                if not fs.is_empty:
                    feas = fs.feasible
                    psi0 = psi_q if feas.contains(psi_q) else feas.central_point(psi_q)
                    # half the budget: when the arc of psi0 pinches off before s = 1 the
                    # search runs until its time limit, and the fallback needs time too
                    half = replace(s, time_limit=0.5 * s.time_limit)
                    try:
                        fol = plan_path(self._problem(path, half, (g_q,), float(psi0)))
                        self._count(fol)
                        return fol
                    except NoPlanError as exc:
                        log.info("path from gc %s, psi %.4f failed: %s", tuple(g_q), psi0, exc)
        fol = plan_path(self._problem(path, s, self.gcs, start_psi))
        self._count(fol)
        return fol

    def _problem(
        self,
        path: CartesianPath,
        search: SearchSettings,
        gcs: Sequence[GC],
        start_psi: float | None,
    ) -> PathProblem:
        """The path to follow as a `PathProblem` (the task's objective, margin and progress)."""
        from planner.planning.strategies.problem import PathProblem

        return PathProblem(
            self.robot, self.collision, path, search, gcs=tuple(gcs),
            objective=self.settings.objective, start_psi=start_psi,
            joint_margin=self.settings.joint_margin, progress=self.progress,
        )  # fmt: skip

    def _count(self, fol: PathFollow) -> None:
        self.times["map"] += fol.stage_times["map"]
        self.times["search"] += fol.stage_times["search"]

    def _append(
        self,
        segment: int,
        kind: str,
        traj: Trajectory,
        psi: FloatArray,
        path: CartesianPath | None,
        fol: PathFollow | None,
        algorithm: str,
    ) -> None:
        from planner.planning.timing.verify import verify_trajectory

        m = self.settings.motion
        t0 = time.perf_counter()
        clear, err = verify_trajectory(
            self.robot, self.collision, path, traj, m.velocity, m.acceleration, m.jerk
        )
        self.times["check"] += time.perf_counter() - t0
        piece = Piece(segment, kind, traj, psi, path, fol, algorithm, clear, err)
        self.pieces.append(piece)

    # ------------------------------------------------------------------ segments
    def segment(self, k: int, seg: Segment, after: Segment | None) -> SegmentPlan:
        """Plan segment k from the current configuration (`after`: the segment that follows)."""
        n0 = len(self.pieces)
        goal_error = (0.0, 0.0)
        if isinstance(seg, PathSegment):
            self.path(k, seg.path.build())
        elif isinstance(seg, GoalSegment):
            q = self._current("a reach (goal) segment")
            pe, re = pose_error(self.robot.fk(q), seg.goal)
            if not (pe <= AT_POSE_TOL and re <= AT_POSE_TOL):
                self.free(k, self._goal_q(seg, after), "the free motion to its goal")
            pe, re = pose_error(self.robot.fk(self._current("")), seg.goal)
            goal_error = (float(pe), float(re))
        else:
            self._current("a joints segment")
            self.free(k, np.array(seg.joints, dtype=float), "the free motion to its configuration")
        q_end = self._current("")
        return SegmentPlan(
            k, seg.name, seg.kind, tuple(self.pieces[n0:]), np.array(q_end),
            self.robot.arm_angle(q_end)[1], goal_error,
        )  # fmt: skip

    def _goal_q(self, seg: GoalSegment, after: Segment | None) -> FloatArray:
        """The goal configuration: where the next path starts if it starts at this goal (the
        path planned first, so that it can be followed from there), else `reach_goal`'s."""
        from planner.planning.motion.reach import reach_goal

        if isinstance(after, PathSegment):
            path = after.path.build()
            pe, re = pose_error(path.pose(0.0), seg.goal)
            if pe <= NEXT_PATH_TOL and re <= NEXT_PATH_TOL:
                first = self.first_path
                try:
                    fol = self._follow(path)
                except NoPlanError as exc:  # the path segment reports it when it is planned
                    log.info("the next path cannot be followed (%s): a reach goal instead", exc)
                    self.first_path = first
                else:
                    self.pending = (path, fol)
                    return np.array(fol.q[0])
        self.where = ("its goal configuration", 1.0)
        t0 = time.perf_counter()
        q = self._current("")
        goal = reach_goal(self.robot, self.collision, seg.goal, q_start=q, gcs=self.gcs)
        self.times["goal"] += time.perf_counter() - t0
        return np.array(goal.q)

    def _current(self, what: str) -> FloatArray:
        """The current configuration (a start is required for `what` when there is none)."""
        if self.q is None:
            raise SceneError(f"required for {what or 'this task'}", field="task.start")
        return self.q
