"""URDF -> Robot: Pinocchio model, SRS geometry derived from the URDF, FK and the arm-angle IK."""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable, Hashable, Mapping, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from planner.core.angles import wrap_angle
from planner.core.poses import invert_pose
from planner.core.types import FloatArray, real_scalar
from planner.errors import InputError
from planner.robot import ik as _ik
from planner.robot.ik import GC, ChainGeometry
from planner.robot.limits import LIMIT_SLACK, JointLimits
from planner.robot.loading import packaged_urdf as packaged_urdf
from planner.robot.loading import robot_fields
from planner.robot.polish import URDFChain
from planner.robot.self_motion import KernelView, SelfMotion, batch_ik, one_shot_ik
from planner.robot.srs import SRS_TOLERANCE, SRSDeviation, SRSMap

log = logging.getLogger(__name__)

_V = TypeVar("_V")


@dataclass(frozen=True, eq=False)
class Robot:
    """A 7-DOF SRS arm loaded from a URDF, with analytic arm-angle IK.

    Poses are 4x4 tip poses in the world frame [m]; the URDF root sits at `base` in the world
    (identity unless given). Joint vectors are the URDF's joint angles [rad], in chain order.

    Attributes:
        model: Pinocchio model of the 7-joint chain (other joints locked at zero).
        collision_model: Pinocchio collision GeometryModel of that chain.
        urdf_path: the URDF file.
        tip_frame: name of the frame that follows the path.
        joint_names: the seven joint names.
        lower, upper: joint position limits (7,) [rad].
        velocity_limits: (7,) [rad/s] from the URDF.
        base: (4, 4) URDF root in the world frame.
        srs: the map onto the canonical chain of the paper.
        collision_error: why the collision geometry could not be loaded ("" if it was).
        chain: the URDF's own chain, if it is only near-SRS (None for an exact SRS arm): the
            IK then solves the ideal SRS chain `srs` and polishes each solution on this chain
            (Newton steps), and `fk_batch` / `link_placements` use it.
        joint_margin: how far `lower` / `upper` lie inside the URDF's limits [rad]: 0 for a
            loaded robot; a robot with reduced limits
            (`planner.planning.objectives.objective.with_joint_margin`) carries its margin, and
            the margin objective measures joint distances to the URDF limits with it.

    Immutable: the arrays are read-only copies of those given (writing raises ValueError), and
    `model` / `collision_model` must not be modified. Thread-safe: every method may be called
    from several threads at once (each thread gets its own Pinocchio data). Picklable, for worker
    processes: the copy is rebuilt from the same fields (its `memo` starts empty).
    """

    model: Any
    collision_model: Any
    urdf_path: Path
    tip_frame: str
    joint_names: tuple[str, ...]
    lower: FloatArray
    upper: FloatArray
    velocity_limits: FloatArray
    base: FloatArray
    srs: SRSMap
    collision_error: str
    _tip_id: int = field(repr=False)
    chain: URDFChain | None = None
    joint_margin: float = 0.0
    _local: threading.local = field(init=False, repr=False)  # .data: this thread's pin.Data
    _memo: dict[Hashable, Any] = field(init=False, repr=False)
    _memo_lock: threading.Lock = field(init=False, repr=False)
    _memo_key_locks: dict[Hashable, threading.RLock] = field(init=False, repr=False)
    _pre: FloatArray = field(init=False, repr=False)
    _post: FloatArray = field(init=False, repr=False)
    _identity_maps: bool = field(init=False, repr=False)
    _joint_limits: JointLimits = field(init=False, repr=False)
    _root_from_world: FloatArray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        # Read-only copies: a robot is shared by threads, workers' caches and every caller.
        for name in ("lower", "upper", "velocity_limits", "base"):
            a = np.array(getattr(self, name), dtype=float)
            a.setflags(write=False)
            object.__setattr__(self, name, a)
        pre = invert_pose(self.base @ self.srs.T_root_base)
        post = invert_pose(self.srs.T_flange_tip)
        pre.setflags(write=False)
        post.setflags(write=False)
        object.__setattr__(self, "_pre", pre)
        object.__setattr__(self, "_post", post)
        ident = bool(np.array_equal(pre, np.eye(4)) and np.array_equal(post, np.eye(4)))
        object.__setattr__(self, "_identity_maps", ident)
        srs = self.srs
        limits = JointLimits(
            tuple(self.lower), tuple(self.upper), tuple(srs.sign), tuple(srs.offset)
        )
        object.__setattr__(self, "_joint_limits", limits)
        object.__setattr__(self, "_root_from_world", invert_pose(self.base))
        object.__setattr__(self, "_local", threading.local())
        object.__setattr__(self, "_memo", {})
        object.__setattr__(self, "_memo_lock", threading.Lock())
        object.__setattr__(self, "_memo_key_locks", {})

    def __reduce__(self) -> tuple[Any, ...]:
        # Rebuilt from the constructor's fields: thread-local data and locks do not pickle.
        return (type(self), tuple(getattr(self, f.name) for f in fields(self) if f.init))

    def memo(self, key: Hashable, make: Callable[[], _V]) -> _V:
        """Derived data of this robot, computed once per key by `make()` and kept with the robot.

        For data other layers derive from the robot (e.g. collision geometry in their own
        format), so that there is one cache per robot, living and dying with it. Thread-safe:
        concurrent calls with the same key run `make` once and all return its value; calls with
        other keys do not wait for it. If `make` raises, nothing is stored (the next call
        retries). Values must be immutable (they are shared by every caller and thread); keys
        should name their module, e.g. ``("planner.sets.collision", "world")``. A pickled copy
        starts with an empty memo.
        """
        try:
            return self._memo[key]  # type: ignore[no-any-return]
        except KeyError:
            pass
        with self._memo_lock:
            if key in self._memo:
                return self._memo[key]  # type: ignore[no-any-return]
            key_lock = self._memo_key_locks.setdefault(key, threading.RLock())
        with key_lock:  # one computation per key; a make() that recurses on its key fails loudly
            if key in self._memo:
                return self._memo[key]  # type: ignore[no-any-return]
            value = make()
            with self._memo_lock:
                self._memo[key] = value
                del self._memo_key_locks[key]
            return value

    def _pin_data(self) -> Any:
        """This thread's Pinocchio data (created on the thread's first call; ~70 us)."""
        try:
            return self._local.data
        except AttributeError:
            data = self._local.data = self.model.createData()
            return data

    # ------------------------------------------------------------------ kinematics
    @property
    def srs_deviation(self) -> SRSDeviation:
        """How far the URDF chain is from the ideal SRS chain the IK solves: (mm, rad)."""
        return self.srs.deviation

    @property
    def geometry(self) -> ChainGeometry:
        """Link lengths d_bs, d_se, d_ew, d_wt [m] of the canonical chain."""
        return self.srs.geometry

    def fk(self, q: ArrayLike) -> FloatArray:
        """Tip pose (4, 4) in the world frame by Pinocchio, for joint angles q (7,) [rad]."""
        q = self._check_q(q)
        data = self._pin_data()
        pin.framesForwardKinematics(self.model, data, q)
        return self.base @ data.oMf[self._tip_id].homogeneous

    def fk_batch(self, q: ArrayLike) -> FloatArray:
        """Tip poses (..., 4, 4) in the world frame, vectorised with numpy (= `fk`)."""
        if self.chain is not None:
            return self.base @ self.chain.fk(q)
        qc = self.srs.to_canonical(q)
        Tf = _ik.canonical_fk(qc, self.geometry)
        return self.base @ self.srs.T_root_base @ Tf @ self.srs.T_flange_tip

    def link_placements(self, q: ArrayLike) -> FloatArray:
        """World placements (..., 8, 4, 4) of the joint frames 0..7 (0 = root), vectorised."""
        if self.chain is not None:
            F = self.chain.frames(q)[..., :7, :, :]
            out = np.empty(F.shape[:-3] + (8, 4, 4))
            out[..., 0, :, :] = self.base
            out[..., 1:, :, :] = self.base @ F
            return out
        qc = self.srs.to_canonical(q)
        F = _ik.canonical_frames(qc, self.geometry)[..., :7, :, :]
        root = self.base @ self.srs.T_root_base
        out = np.empty(F.shape[:-3] + (8, 4, 4))
        out[..., 0, :, :] = self.base
        out[..., 1:, :, :] = root @ F @ self.srs.link_in_frame[1:]
        return out

    def to_canonical_pose(self, T: ArrayLike) -> FloatArray:
        """World tip pose(s) -> canonical flange pose(s) in canonical base frame 0."""
        return self._pre @ _ik.check_pose(T) @ self._post

    def self_motion(self, T: ArrayLike) -> SelfMotion:
        """The self-motion manifold of tip pose T (4, 4) [m, world frame], prepared once.

        ``sm.ik(psi, gc)`` and ``sm.joint_limit_intervals(gc)`` equal `ik` and
        `joint_limit_intervals` for this T, at a fraction of their cost per call.

        Raises:
            UnreachableError: the wrist centre is out of reach (says by how much).
            InputError: T is not a pose.
        """
        return SelfMotion(self, T)

    def ik(self, T: ArrayLike, psi: ArrayLike, gc: ArrayLike | GC) -> FloatArray:
        """Analytic IK (eqs. 1-24): joint angles for a tip pose at arm angle(s) psi.

        Args:
            T: (4, 4) tip pose in the world frame [m].
            psi: arm angle [rad], scalar or 1-D array (N,).
            gc: configuration (arm, elbow, wrist), each ±1.

        Returns:
            (7,) for scalar psi, (N, 7) for an array [rad]; URDF joint angles wrapped to
            [-pi, pi). Joint limits are not enforced (see `joint_limit_intervals`).

        Raises:
            UnreachableError: the wrist centre is out of reach (says by how much).
            InputError: T is not a pose.
        """
        return one_shot_ik(self, T, psi, gc)

    def canonical_pose_rows(self, T: ArrayLike) -> list[list[float]]:
        """One world tip pose -> canonical flange pose as nested lists (the scalar fast path)."""
        T = np.asarray(T, dtype=float)
        if T.shape != (4, 4) or not np.isfinite(T).all():
            return self.to_canonical_pose(T).tolist()  # raises the right InputError
        r = T.tolist()
        dev = 0.0
        for i in range(3):
            for j in range(i, 3):
                d = r[0][i] * r[0][j] + r[1][i] * r[1][j] + r[2][i] * r[2][j] - (i == j)
                dev = max(dev, abs(d))
        det = (
            r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1])
            - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
            + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0])
        )
        if dev > 1e-13 or det <= 0:
            return self.to_canonical_pose(T).tolist()  # projects or raises
        if self._identity_maps:
            return r
        return (self._pre @ T @ self._post).tolist()

    def ik_batch(
        self, T: ArrayLike, psi: ArrayLike, gc: ArrayLike | GC, *, on_unreachable: str = "raise"
    ) -> FloatArray:
        """Vectorised IK over poses and arm angles.

        Args:
            T: (..., 4, 4) tip poses in the world frame (batch shape P).
            psi: arm angles broadcastable to P + (N,) (N angles per pose) or P (one per pose).
            gc: configuration (arm, elbow, wrist).
            on_unreachable: "raise", or "nan" to return NaN joints for unreachable poses.

        Returns:
            Joint angles of shape psi.shape + (7,) [rad] (URDF convention).
        """
        return batch_ik(self, T, psi, gc, on_unreachable)

    def ik_all(self, T: ArrayLike, psi: float) -> list[tuple[GC, FloatArray]]:
        """All eight IK solutions at one arm angle: list of (GC, q (7,)), (+1, +1, +1) first.

        Solutions that coincide (e.g. both elbow signs with the arm stretched) are all listed.
        """
        if type(psi) is not float:
            psi = real_scalar(psi)  # type: ignore[assignment]  # once, not per configuration
        return [(g, self.ik(T, psi, g)) for g in GC.all()]

    def arm_angle(self, q: ArrayLike) -> tuple[Any, Any]:
        """Arm angle Ψ [rad] and configuration of joint vector(s) q (..., 7).

        Returns:
            (psi, GC) for a single (7,) vector; (psi (N,), gc (N, 3) int array) for a batch.
            ``ik(fk(q), *arm_angle(q))`` returns q (away from the singular sets of `robot.ik`).
        """
        q = np.asarray(q, dtype=float)
        if q.shape[-1:] != (7,):
            raise InputError(f"q: expected 7 joint angles, got shape {q.shape}")
        psi, gc = _ik.arm_angle_canonical(self.srs.to_canonical(q), self.geometry)
        if q.ndim == 1:
            return float(psi), GC(*(int(v) for v in gc))
        return psi, gc

    def reach_excess(self, T: ArrayLike) -> FloatArray:
        """Signed distance [m] of the wrist centre outside the reach shell (<= 0 reachable)."""
        return _ik.reach_excess(self.to_canonical_pose(T), self.geometry)

    # ------------------------------------------------------------------ limits
    def within_limits(self, q: ArrayLike, tol: float = 0.0) -> NDArray[np.bool_]:
        """Whether joint vector(s) (..., 7) lie within the position limits (to tol [rad])."""
        q = np.asarray(q, dtype=float)
        return np.all((q >= self.lower - tol) & (q <= self.upper + tol), axis=-1)

    def joint_limit_intervals(
        self, T: ArrayLike, gc: ArrayLike | GC, per_joint: bool = False
    ) -> Any:
        """Exact arm-angle set keeping every joint within its limits (paper section III).

        Args:
            T: (4, 4) tip pose in the world frame [m].
            gc: configuration (arm, elbow, wrist).
            per_joint: if True, return {1: IntervalSet, ..., 7: IntervalSet}.

        Returns:
            IntervalSet of Ψ [rad] (eq. 34), or the per-joint dict.

        Raises:
            UnreachableError: the pose is out of reach.
        """
        return SelfMotion(self, T).joint_limit_intervals(gc, per_joint=per_joint)

    def kernel_view(self) -> KernelView:
        """What the compiled IK and limit kernels need of this robot (`robot.self_motion`):
        its SRS map, the fixed transforms of the ideal chain, the limits and the polish hook."""
        return KernelView(
            srs=self.srs,
            pre=self._pre,
            post=self._post,
            lower=self.lower,
            upper=self.upper,
            joint_limits=self._joint_limits,
            exact=self.chain is None,
            polish=self._finish,
        )

    # ------------------------------------------------------------------ helpers
    def _finish(self, T: ArrayLike, q: FloatArray) -> FloatArray:
        """IK joints (..., 7) of the ideal chain -> polished on the URDF, snapped to limits.

        T (..., 4, 4) are the world tip poses q was solved for (broadcast against q's batch).
        A joint within `LIMIT_SLACK` beyond a limit is set onto it (rounding, not motion).
        """
        if self.chain is not None:
            Tw = _ik.check_pose(T)
            if q.ndim > Tw.ndim - 1:  # N arm angles per pose
                Tw = Tw[..., None, :, :]
            q = wrap_angle(self.chain.polish(self._root_from_world @ Tw, q))
        e = LIMIT_SLACK
        lo, hi = self.lower, self.upper
        q = np.where((q < lo) & (q >= lo - e), lo, q)
        return np.where((q > hi) & (q <= hi + e), hi, q)

    def _check_q(self, q: ArrayLike) -> FloatArray:
        q = np.asarray(q, dtype=float)
        if q.shape != (7,) or not np.all(np.isfinite(q)):
            raise InputError(f"q: expected 7 finite joint angles, got {np.asarray(q).tolist()}")
        return q


def load_robot(
    urdf: str | Path | None = None,
    *,
    tip: str | None = None,
    base: ArrayLike | None = None,
    srs_tolerance: SRSDeviation | tuple[float, float] = SRS_TOLERANCE,
    package_paths: Sequence[str | Path] = (),
    xacro_args: Mapping[str, str] | None = None,
) -> Robot:
    """Load a 7-DOF SRS arm from a URDF and derive its canonical-chain geometry.

    Args:
        urdf: URDF or xacro file path, a packaged model name (``"iiwa14"``), or None (packaged
            iiwa 14). Xacro files need the ``xacro`` extra (xacrodoc).
        tip: frame that follows the path; default: the last body frame fixed to joint 7.
        base: (4, 4) placement of the URDF root in the world frame (default identity).
        srs_tolerance: (mm, rad): axes that miss each other by at most this many mm, and
            consecutive axes within this many rad of perpendicular, count as SRS. The IK of
            such an arm solves the nearest ideal SRS chain, then polishes each solution with
            Newton steps on the URDF's own chain (`Robot.srs_deviation` says how far it is).
        package_paths: folders holding ROS packages, for ``$(find pkg)`` and ``package://``
            (searched before ROS_PACKAGE_PATH and the folders above the file).
        xacro_args: ``<xacro:arg>`` values, name -> value (xacro files only).

    Raises:
        PlannerError: the file is missing or does not parse; the tip frame is unknown.
        InputError: a joint's limits or origin are unusable (zero velocity, lower > upper,
            NaN); a negative velocity limit is read as its magnitude (with a warning).
        NotSRSError: the chain to the tip is not 7 revolute joints in SRS arrangement.
    """
    fields = robot_fields(
        urdf,
        tip=tip,
        base=base,
        srs_tolerance=srs_tolerance,
        package_paths=package_paths,
        xacro_args=xacro_args,
    )
    return Robot(**fields)
