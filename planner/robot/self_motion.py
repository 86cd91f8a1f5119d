"""SelfMotion: one tip pose's self-motion manifold, prepared once, with compiled IK and limit sets.

For a tool pose the elbow swings on a circle (the arm angle Ψ); everything about the pose that
does not depend on Ψ or on the arm / wrist signs (the wrist centre, the reach check, q4 and the
eq. 27 terms A, B, C of both elbow signs) is computed once here, by a compiled kernel
(`planner.robot.kernels_ik`), and every `SelfMotion.ik` / `SelfMotion.joint_limit_intervals`
call reuses it. `Robot.ik`, `Robot.ik_batch` and `Robot.joint_limit_intervals` go through the
same kernels. Numba is imported on the first SelfMotion, not at ``import planner``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from planner.core.intervals import IntervalSet
from planner.core.types import FloatArray, real_scalar
from planner.errors import InputError, PlannerError, UnreachableError
from planner.robot import kernels_layout as _lay
from planner.robot.ik import GC, REACH_TOL, ChainGeometry

if TYPE_CHECKING:
    from planner.robot.model import Robot

#: gc (any hashable spelling: GC, tuple of ±1) -> its index in GC.all() (the kernels' gc).
GC_INDEX: dict[Any, int] = {g: i for i, g in enumerate(GC.all())}
_GC_ROWS = {g: (0 if g.elbow > 0 else 1, float(g.arm), float(g.wrist)) for g in GC.all()}
_empty = np.empty
_ONE: Any = None  # compiled entry of kernels_ik.joints_one (see _joints_one_entry)
_KI: Any = None  # planner.robot.kernels_ik, imported on first use (it imports numba)
_KL: Any = None  # planner.robot.kernels_limits
_MEMO_KEY = ("planner.robot.self_motion", "constants")


def ik_kernels() -> Any:
    """The IK kernel module `planner.robot.kernels_ik` (imports numba on the first call)."""
    global _KI
    if _KI is None:
        from planner.robot import kernels_ik

        _KI = kernels_ik
    return _KI


def _joints_one_entry(P: FloatArray) -> Any:
    """`kernels_ik.joints_one` without numba's type dispatch, for (P, int, float, (7,) out)."""
    global _ONE
    if _ONE is None:
        K = ik_kernels()
        _ONE = K.entry_point(K.joints_one, P, 0, 0.0, np.empty(7))
    return _ONE


def limit_kernels() -> Any:
    """The limit-set kernel module `planner.robot.kernels_limits` (imports numba)."""
    global _KL
    if _KL is None:
        from planner.robot import kernels_limits

        _KL = kernels_limits
    return _KL


def compile_kernels() -> float:
    """Compile (or load from numba's on-disk cache) every kernel now; returns the seconds taken.

    The first IK of a process pays this anyway (about 1 s with a warm cache; the first run after
    installing compiles, once per machine); call it where that cost is better paid up front,
    e.g. in a container build step (``python -c "from planner.robot.self_motion import
    compile_kernels; compile_kernels()"``).
    """
    import time

    from planner.robot.limits import JointLimits

    t0 = time.perf_counter()
    K, KL = ik_kernels(), limit_kernels()
    geo = ChainGeometry(0.36, 0.42, 0.4, 0.126)
    eye, zero, one = np.eye(4), np.zeros(7), np.ones(7)
    lim = JointLimits(tuple(-2.0 * one), tuple(2.0 * one), tuple(one), tuple(zero))
    C = _lay.ik_constants(geo, eye, eye, one, zero, -2.0 * one, 2.0 * one, snap=True)
    L = _lay.limit_constants(lim)
    T = np.eye(4)
    T[:3, 3] = (0.4, 0.1, 0.6)
    P = np.empty((2, _lay.ROW))
    K.prepare_pose(T, C, False, P)
    K.joints_one(P, 0, 0.1, np.empty(7))
    K.joints_many(P, 0, np.zeros(2), np.empty((2, 7)))
    K.ik_pose(T, C, 0, 0.1, np.empty(7))
    Pm = K.prepare_flanges(T[None].copy(), C, 1.0)
    K.joints_indexed(Pm, np.zeros(2, dtype=np.int64), 1.0, 1.0, np.zeros(2))
    KL.joint_limit_sets(P, 0, 1.0, 1.0, L, np.empty((8, _lay.SET_W)))
    return time.perf_counter() - t0


@dataclass(frozen=True, eq=False)
class KernelView:
    """What the compiled IK and joint-limit kernels need of a robot (`Robot.kernel_view`).

    Attributes:
        srs: the robot's SRS map (the ideal chain's geometry, joint signs and offsets).
        pre, post: (4, 4) fixed transforms: the ideal chain's pose is pre @ T @ post for a
            tip pose T in the world frame.
        lower, upper: (7,) joint limits [rad].
        joint_limits: the same limits in the form the limit kernels take.
        exact: whether the ideal SRS chain is the URDF chain (no polish needed).
        polish: (T (..., 4, 4) world tip poses [m], q (..., 7) [rad]) -> the ideal chain's IK
            joints polished on the URDF chain and snapped onto the limits.
    """

    srs: Any
    pre: FloatArray
    post: FloatArray
    lower: FloatArray
    upper: FloatArray
    joint_limits: Any
    exact: bool
    polish: Callable[[ArrayLike, FloatArray], FloatArray]


class RobotConstants:
    """A robot's kernel constants: ``C`` (IK) and ``L`` (limits), layouts in `kernels_layout`,
    and its polish hook (`KernelView.polish`).

    The arrays are private to the kernels and never written after construction; they are kept
    writable only because numba dispatches writable arrays about 1 µs faster per call.
    """

    __slots__ = ("C", "L", "polish")

    C: FloatArray
    L: FloatArray
    polish: Callable[[ArrayLike, FloatArray], FloatArray]

    def __init__(self, view: KernelView) -> None:
        srs = view.srs
        C = _lay.ik_constants(
            srs.geometry,
            np.asarray(view.pre),
            np.asarray(view.post),
            srs.sign,
            srs.offset,
            view.lower,
            view.upper,
            snap=view.exact,
        )
        object.__setattr__(self, "C", C)
        object.__setattr__(self, "L", _lay.limit_constants(view.joint_limits))
        object.__setattr__(self, "polish", view.polish)

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError("RobotConstants is immutable")


def robot_constants(robot: Robot) -> RobotConstants:
    """The kernel constants of a robot (from its public `Robot.kernel_view`), computed once
    and kept in its memo."""
    return robot.memo(_MEMO_KEY, lambda: RobotConstants(robot.kernel_view()))


def unreachable_error(excess: float, d_sw: float, geo: ChainGeometry) -> UnreachableError:
    """The UnreachableError of a wrist centre `excess` [m] outside the shell at |SW| = d_sw."""
    side = "beyond" if d_sw - (geo.d_se + geo.d_ew) > REACH_TOL else "inside"
    return UnreachableError(
        f"pose out of reach: the wrist centre lies {excess * 1000:.1f} mm {side} the "
        f"reachable shell (|SW| in [{abs(geo.d_se - geo.d_ew):.3f}, "
        f"{geo.d_se + geo.d_ew:.3f}] m)",
        distance_m=excess,
    )


def gc_index(gc: Any) -> int:
    """Index of a configuration in `GC.all()` (raises InputError for a bad gc)."""
    try:
        return GC_INDEX[gc]
    except (KeyError, TypeError):
        return GC_INDEX[GC.coerce(gc)]


def one_shot_ik(robot: Robot, T: ArrayLike, psi: ArrayLike, gc: ArrayLike | GC) -> FloatArray:
    """`Robot.ik`: ``SelfMotion(robot, T).ik(psi, gc)``, fused into one kernel call for a
    scalar float psi on an exact SRS robot (same kernels, same result)."""
    if type(psi) is not float:
        psi = real_scalar(psi)  # type: ignore[assignment]  # a NumPy scalar: the fused kernel
    if type(psi) is float and robot.chain is None and math.isfinite(psi):
        try:
            gi = GC_INDEX[gc]
        except (KeyError, TypeError):
            gi = -1
        Ta = kernel_array(T)
        if gi >= 0 and Ta.shape == (4, 4):
            K = _KI if _KI is not None else ik_kernels()
            q = np.empty(7)
            K.ik_pose(Ta, robot_constants(robot).C, gi, psi, q)
            if not math.isnan(q[0]):
                return q  # type: ignore[no-any-return]
    return SelfMotion(robot, T).ik(psi, gc)  # validates, raises or projects


def batch_ik(
    robot: Robot, T: ArrayLike, psi: ArrayLike, gc: ArrayLike | GC, on_unreachable: str
) -> FloatArray:
    """`Robot.ik_batch`: IK over poses T (..., 4, 4) and arm angles psi, through the kernels."""
    g = GC.coerce(gc)
    Tf = robot.to_canonical_pose(T)
    batch = Tf.shape[:-2]
    K = ik_kernels()
    consts = robot_constants(robot)
    P = K.prepare_flanges(kernel_array(Tf.reshape(-1, 4, 4)), consts.C, float(g.elbow))
    bad = P[:, _lay.STATUS] != 0.0
    if on_unreachable == "raise" and bad.any():
        worst = int(np.argmax(P[:, _lay.EXCESS]))
        far = P[:, _lay.D_SW] - (robot.geometry.d_se + robot.geometry.d_ew) > REACH_TOL
        d_sw = float(P[worst, _lay.D_SW]) if not far.any() else float(P[far, _lay.D_SW][0])
        raise unreachable_error(float(P[worst, _lay.EXCESS]), d_sw, robot.geometry)
    psi = np.asarray(psi, dtype=float)
    rows = np.arange(P.shape[0]).reshape(batch + (1,) * max(psi.ndim - len(batch), 0))
    shape = np.broadcast_shapes(rows.shape, psi.shape)
    q = K.joints_indexed(
        P,
        np.array(np.broadcast_to(rows, shape).ravel(), dtype=np.int64),
        float(g.arm),
        float(g.wrist),
        kernel_array(np.broadcast_to(psi, shape).ravel()),
    ).reshape(shape + (7,))
    return consts.polish(T, q) if robot.chain is not None else q


def kernel_array(a: ArrayLike) -> FloatArray:
    """a as a C-contiguous, writable float64 array (a copy only if it is not one already)."""
    out = np.asarray(a, dtype=np.float64)
    if not (out.flags.c_contiguous and out.flags.writeable):
        out = np.array(out, dtype=np.float64, order="C")
    return out


def _interval_set(block: FloatArray) -> IntervalSet:
    """IntervalSet of a kernel set block (count, then pieces): already canonical."""
    n = int(block[0])
    if n == 0:
        return IntervalSet.empty()
    v = block[1 : 1 + 2 * n].tolist()
    return IntervalSet.from_canonical(tuple(zip(v[::2], v[1::2], strict=True)))


class SelfMotion:
    """The self-motion manifold of one tip pose: IK at any Ψ and the joint-limit Ψ sets.

    Made by `Robot.self_motion(T)`. Equivalent to `Robot.ik(T, psi, gc)` and
    `Robot.joint_limit_intervals(T, gc)` for this T, but the pose is validated, mapped into the
    canonical chain and its arm-angle terms computed once, so each call costs only the Ψ part.

    Attributes:
        robot: the robot.
        T: (4, 4) tip pose in the world frame [m] (a read-only copy).
        reach_excess: signed distance [m] of the wrist centre outside the reachable shell
            (<= 0 inside; at most `planner.robot.ik.REACH_TOL` for a SelfMotion to exist).

    Immutable (attributes cannot be set; the prepared terms are private); thread-safe (calls
    share no scratch state); picklable (rebuilt from the robot and T).

    Raises:
        InputError: T is not a pose.
        UnreachableError: the wrist centre is out of reach (says by how much).
    """

    __slots__ = ("T", "_P", "_exact", "_one", "_polish", "reach_excess", "robot")

    robot: Robot
    T: FloatArray
    reach_excess: float
    _P: FloatArray
    _exact: bool  # an exact SRS robot: no polish on the URDF chain
    _polish: Callable[[ArrayLike, FloatArray], FloatArray]  # the robot's (KernelView.polish)
    _one: Any  # kernels_ik.joints_one's compiled entry: (P, int, float, out (7,)) only

    def __init__(self, robot: Robot, T: ArrayLike) -> None:
        Tw = np.asarray(T, dtype=np.float64)
        if Tw.shape != (4, 4):
            raise InputError(f"pose: expected a 4x4 homogeneous matrix, got shape {Tw.shape}")
        K = ik_kernels()
        consts = robot_constants(robot)
        C = consts.C
        P = np.empty((2, _lay.ROW))
        K.prepare_pose(kernel_array(Tw), C, False, P)
        if P[0, _lay.STATUS] == 1.0:  # validate (raises) or project as Robot.to_canonical_pose
            K.prepare_pose(kernel_array(robot.to_canonical_pose(Tw)), C, True, P)
        if P[0, _lay.STATUS] == 2.0:
            raise unreachable_error(
                float(P[0, _lay.EXCESS]), float(P[0, _lay.D_SW]), robot.geometry
            )
        Tc = np.array(Tw)
        Tc.setflags(write=False)
        object.__setattr__(self, "robot", robot)
        object.__setattr__(self, "T", Tc)
        object.__setattr__(self, "reach_excess", float(P[0, _lay.EXCESS]))
        object.__setattr__(self, "_P", P)
        object.__setattr__(self, "_exact", robot.chain is None)
        object.__setattr__(self, "_polish", consts.polish)
        object.__setattr__(self, "_one", _ONE if _ONE is not None else _joints_one_entry(P))

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError("SelfMotion is immutable")

    def __delattr__(self, name: str) -> None:
        raise AttributeError("SelfMotion is immutable")

    def __reduce__(self) -> tuple[Any, ...]:
        return (SelfMotion, (self.robot, self.T))

    def __repr__(self) -> str:
        p = self.T[:3, 3]
        return f"SelfMotion(tip at [{p[0]:.4f}, {p[1]:.4f}, {p[2]:.4f}] m)"

    def q4(self, elbow: int) -> float:
        """The Ψ-independent canonical elbow angle q4 [rad] for an elbow sign ±1."""
        if elbow not in (1, -1):
            raise InputError(f"elbow: expected +1 or -1, got {elbow!r}")
        return float(self._P[0 if elbow > 0 else 1, 0])

    def ik(self, psi: ArrayLike, gc: ArrayLike | GC) -> FloatArray:
        """Joint angles at arm angle(s) psi: as `Robot.ik(T, psi, gc)` for this pose.

        Args:
            psi: arm angle [rad], scalar or 1-D array (N,).
            gc: configuration (arm, elbow, wrist), each ±1.

        Returns:
            (7,) for scalar psi, (N, 7) for an array [rad]: URDF joint angles wrapped to
            [-pi, pi), a joint within LIMIT_SLACK beyond a limit set onto it. Joint limits are
            not enforced (see `joint_limit_intervals`).

        Raises:
            InputError: psi is not finite or not a scalar / 1-D array; gc is not three ±1.
        """
        try:
            gi = GC_INDEX[gc]
        except (KeyError, TypeError):
            gi = gc_index(gc)
        if type(psi) is not float:
            psi = real_scalar(psi)  # type: ignore[assignment]  # a NumPy scalar: the hot path too
        if type(psi) is float and psi - psi == 0.0:  # a finite float (the hot path)
            q = _empty(7)
            self._one(self._P, gi, psi, q)
            if self._exact:
                return q
        else:
            p = np.asarray(psi, dtype=np.float64)
            if p.ndim > 1 or not np.all(np.isfinite(p)):
                raise InputError("psi: expected a finite scalar or 1-D array of arm angles [rad]")
            if p.ndim == 0:
                q = np.empty(7)
                self._one(self._P, gi, float(p), q)
            else:
                q = np.empty((p.shape[0], 7))
                _KI.joints_many(self._P, gi, kernel_array(p), q)
        if self._exact:
            return q
        return self._polish(self.T, q)

    def joint_limit_intervals(self, gc: ArrayLike | GC, per_joint: bool = False) -> Any:
        """Exact Ψ set keeping every joint within its limits (paper section III, eq. 34).

        As `Robot.joint_limit_intervals(T, gc, per_joint)` for this pose.

        Args:
            gc: configuration (arm, elbow, wrist).
            per_joint: if True, return {1: IntervalSet, ..., 7: IntervalSet}.

        Returns:
            IntervalSet of Ψ [rad], or the per-joint dict.
        """
        row, arm, wrist = _GC_ROWS[GC.all()[gc_index(gc)]]
        KL = _KL if _KL is not None else limit_kernels()
        S = np.empty((8, _lay.SET_W))
        KL.joint_limit_sets(self._P, row, arm, wrist, robot_constants(self.robot).L, S)
        if not S[7, 0] >= 0.0:
            raise PlannerError(
                f"joint-limit sets: a set has more than {_lay.MAX_PIECES} pieces (kernel limit)"
            )
        if per_joint:
            return {j + 1: _interval_set(S[j]) for j in range(7)}
        return _interval_set(S[7])
