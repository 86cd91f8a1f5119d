"""What one tip pose and configuration fix for the scan, and placements at any Ψ from them.

For the swing geometries a placement at Ψ is one rotation of the Ψ = 0 placement about the
shoulder-wrist line (eqs. 10-11); geometries on a general carrier go through the IK. The pose
also fixes the weights of the per-pair speed bounds (`planner.sets.collision.scan.motion`).
"""

from __future__ import annotations

import threading
import weakref
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from planner.core.types import FloatArray
from planner.robot import ik as _ik
from planner.robot.ik import GC
from planner.robot.ik_scalar import terms_scalar
from planner.sets.collision.checker import distances_at
from planner.sets.collision.geometry import world_frames
from planner.sets.collision.scan.motion import (
    GROUP,
    PairForms,
    RateAngles,
    form_weights,
    pair_forms,
    rate_angles,
)
from planner.sets.collision.scan.radii import (
    ShapeArrays,
    ShapeInfo,
    radius_table,
    shape_arrays,
    shape_info,
)

if TYPE_CHECKING:
    from planner.sets.collision.tables import CollisionData


class ScanForms(NamedTuple):
    """What the speed bounds need of a model, fixed once per model.

    Attributes:
        shapes: `ShapeInfo` per robot geometry; groups: motion group per object; arrays:
            the shapes and groups of the robot geometries as `radii.ShapeArrays`; carriers,
            placements: (G,) carrier links and (G, 4, 4) set-equivalent placements in them.
        forms: `PairForms` of ``model.tables.scan_pairs`` (columns in that order).
        kernel: constant arguments of `kernels.general_placements` (d_bs, d_se, d_ew; root;
            carriers; local placements), None when no geometry has a general carrier or the
            arm is only near-SRS (its links do not follow the ideal chain exactly).
    """

    shapes: tuple[ShapeInfo, ...]
    groups: tuple[str, ...]
    arrays: ShapeArrays
    forms: PairForms
    carriers: np.ndarray
    placements: FloatArray
    kernel: tuple[FloatArray, FloatArray, np.ndarray, FloatArray] | None


_AXIS_FRAME = np.array([0, 1, 2, 4, 5, 6])[:, None]
_AXIS_COLUMN = np.array([2, 1, 2, 2, 1, 2])[:, None]
_XYZ = np.arange(3)[None, :]

_FORMS: weakref.WeakKeyDictionary[Any, ScanForms] = weakref.WeakKeyDictionary()
_FORMS_LOCK = threading.Lock()


def scan_forms(model: CollisionData) -> ScanForms:
    """The model's `ScanForms` (computed on first use, kept while the model lives)."""
    with _FORMS_LOCK:
        got = _FORMS.get(model)
    if got is not None:
        return got
    gobj = model.robot.collision_model.geometryObjects
    G = len(model.geometries)
    shapes = tuple(shape_info(gobj[g.index].geometry) for g in model.geometries)
    groups = tuple(GROUP[g.carrier] for g in model.geometries) + ("F",) * len(model.parts)
    members = [(model.pairs[i].a, model.pairs[i].b) for i in model.tables.scan_pairs]
    kernel = None
    robot = model.robot
    if model.tables.general and robot.chain is None:
        geo = robot.geometry
        gen = [model.geometries[k] for k in model.tables.general]
        kernel = (
            np.array([geo.d_bs, geo.d_se, geo.d_ew], dtype=float),
            np.ascontiguousarray(robot.base @ robot.srs.T_root_base, dtype=float),
            np.array([g.carrier for g in gen], dtype=np.int64),
            np.ascontiguousarray([robot.srs.link_in_frame[g.carrier] @ g.placement for g in gen]),
        )
    arrays = shape_arrays(shapes, groups[:G])
    forms = pair_forms(groups, members, G)
    carriers = np.array([g.carrier for g in model.geometries], dtype=np.int64)
    placements = np.array([g.placement for g in model.geometries]).reshape(-1, 4, 4)
    got = ScanForms(shapes, groups, arrays, forms, carriers, placements, kernel)
    with _FORMS_LOCK:
        _FORMS[model] = got
    return got


@dataclass(frozen=True, eq=False)
class PoseContext:
    """What one (pose, configuration) fixes: S, u, reference placements, constant distances.

    Attributes:
        T: (4, 4) tip pose in the world frame [m]; gc: the configuration.
        terms: arm-angle terms of the IK (`planner.robot.ik.arm_angle_terms`) when some
            geometry has a general carrier and the compiled kernel does not apply, else None
            (`placements` computes them when asked for the numpy path); kernel_terms: the
            kernel's (6, 3, 3) As, Bs, Cs, Aw, Bw, Cw (`ik_scalar.terms_scalar`), else None;
            q4: the elbow angle [rad] (0 without general carriers).
        S: (3,) shoulder centre [m], world frame; u: (3,) unit S->W direction.
        X0: (G, 4, 4) set-equivalent world placements of the robot geometries at Ψ = 0.
        const_dist: pair index -> distance [m], for the pairs that do not vary with Ψ.
        forms: the model's `PairForms`; weights: (F, 7) their weights at this pose [m]
            (`motion.form_weights`); angles: the pose's `RateAngles`.
        pair_speed: per pair, its speed bound [m/rad] when no geometry has a general carrier
            (then it does not depend on Ψ), else None.
        n_queries: coal queries made to build the context (the constant distances).
    """

    T: FloatArray
    gc: GC
    terms: Any
    kernel_terms: FloatArray | None
    q4: float
    S: FloatArray
    u: FloatArray
    X0: FloatArray
    const_dist: dict[int, float]
    forms: PairForms
    weights: FloatArray
    angles: RateAngles
    pair_speed: list[float] | None
    n_queries: int


def pose_context(model: CollisionData, T: ArrayLike, gc: ArrayLike | GC) -> PoseContext:
    """The `PoseContext` of a tip pose (4, 4) [m, world frame] and configuration.

    Raises:
        UnreachableError: the pose is out of reach.
    """
    robot = model.robot
    tables = model.tables
    geoms = model.geometries
    g = GC.coerce(gc)
    T = _ik.check_pose(T)
    q0 = robot.ik(T, 0.0, g)  # raises UnreachableError
    sf = scan_forms(model)
    if robot.chain is None:  # one pass over the canonical frames for links and joint axes
        root = robot.base @ robot.srs.T_root_base
        Fw = root @ _ik.canonical_frames(robot.srs.to_canonical(q0), robot.geometry)
        L0 = np.concatenate([robot.base[None], Fw[:7] @ robot.srs.link_in_frame[1:]])
    else:
        L0 = robot.link_placements(q0)
        Fw = world_frames(robot, q0)
    S, W = Fw[0, :3, 3], Fw[4, :3, 3]
    u = (W - S) / np.linalg.norm(W - S)
    X0 = L0[sf.carriers] @ sf.placements if geoms else np.zeros((0, 4, 4))
    # joint axes at Ψ = 0: z of F1, F3, F5, F7 and y of F2, F6 (lines of `motion.LINES`)
    dirs = np.empty((7, 3))
    dirs[:6] = Fw[_AXIS_FRAME, _XYZ, _AXIS_COLUMN]
    dirs[6] = u
    origins = np.empty((7, 3))
    origins[[0, 1, 2, 6]] = S
    origins[3:6] = W
    radii = radius_table(sf.arrays, X0, S, W, origins, dirs, sf.forms.lines)
    weights = form_weights(sf.forms, radii)
    angles = rate_angles(u, dirs[0], dirs[2], dirs[3], dirs[5])
    terms = kernel_terms = None
    q4 = 0.0
    pair_speed: list[float] | None = None
    if tables.general:
        Tf = robot.to_canonical_pose(T)
        if sf.kernel is not None:  # the scalar terms (cheap for one pose) feed the kernel
            st = terms_scalar(Tf.tolist(), robot.geometry, g.elbow)
            q4 = st.q4
            kernel_terms = np.ascontiguousarray(st.matrices(), dtype=float)
        else:
            terms, _ = _ik.arm_angle_terms(Tf, robot.geometry, g.elbow)
            q4 = float(terms.q4)
    else:  # only the swing rate (1) moves anything: the bounds do not depend on Ψ
        pair_speed = [0.0] * len(model.pairs)
        if weights.shape[0]:
            u_w = np.minimum.reduceat(weights[:, 0], sf.forms.starts).tolist()
            for c, i in enumerate(tables.scan_pairs):
                pair_speed[i] = u_w[c]
    const = [i for i, c in enumerate(tables.constant) if c]
    const_dist = dict(zip(const, distances_at(model, const, X0), strict=True)) if const else {}
    return PoseContext(
        T,
        g,
        terms,
        kernel_terms,
        q4,
        S,
        u,
        X0,
        const_dist,
        sf.forms,
        weights,
        angles,
        pair_speed,
        len(const),
    )


def _rodrigues(u: FloatArray, psi: FloatArray) -> FloatArray:
    """Rotations (M, 3, 3) by angles psi [rad] about unit axis u."""
    K = np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
    s, c = np.sin(psi)[:, None, None], np.cos(psi)[:, None, None]
    return np.eye(3) + s * K + (1.0 - c) * (K @ K)


def placements(
    model: CollisionData, pose: PoseContext, psi: FloatArray, *, compiled: bool = True
) -> tuple[FloatArray, FloatArray | None, FloatArray | None]:
    """Set-equivalent world placements and singular angles at arm angles psi (M,) [rad].

    General carriers go through `kernels.general_placements` (compiled) unless ``compiled`` is
    False or the arm is only near-SRS; the numpy path (IK, then `Robot.link_placements`) is
    the reference it is tested against.

    Returns:
        X (M, n_moving, 4, 4), columns in the order of ``model.tables.moving``; θ_s = |q2| and
        θ_w = |q6| (M,) [rad] when some geometry has a general carrier, else None.
    """
    tables = model.tables
    M = psi.shape[0]
    X = np.empty((M, len(tables.moving), 4, 4))
    if tables.swing:
        R = _rodrigues(pose.u, psi)
        X0 = pose.X0[tables.swing]
        Xs = X if tables.all_swing else np.empty((M, len(tables.swing), 4, 4))
        Xs[:, :, :3, :3] = R[:, None] @ X0[None, :, :3, :3]
        Xs[:, :, :3, 3] = pose.S + np.einsum("mij,kj->mki", R, X0[:, :3, 3] - pose.S)
        Xs[:, :, 3, :] = (0.0, 0.0, 0.0, 1.0)
        if not tables.all_swing:
            X[:, [tables.slot[k] for k in tables.swing]] = Xs
    th_s = th_w = None
    kern = scan_forms(model).kernel if compiled else None
    if tables.general and kern is not None and pose.kernel_terms is not None:
        from planner.sets.collision.scan.kernels import general_placements

        Xg, th_s, th_w = general_placements(
            pose.kernel_terms, pose.q4, pose.gc.arm, pose.gc.wrist, kern[0],
            np.ascontiguousarray(psi, dtype=float), *kern[1:],
        )  # fmt: skip
        X[:, [tables.slot[k] for k in tables.general]] = Xg
    elif tables.general:
        robot = model.robot
        terms = pose.terms
        if terms is None:
            Tf = robot.to_canonical_pose(pose.T)
            terms, _ = _ik.arm_angle_terms(Tf, robot.geometry, pose.gc.elbow)
        qc = _ik.joints_from_terms(terms, psi, pose.gc.arm, pose.gc.wrist)
        L = robot.link_placements(robot.srs.from_canonical(qc))
        for k in tables.general:
            gi = model.geometries[k]
            X[:, tables.slot[k]] = L[:, gi.carrier] @ gi.placement
        th_s, th_w = np.abs(qc[:, 1]), np.abs(qc[:, 5])
    return X, th_s, th_w
