"""What one tip pose and configuration fix for the scan, and placements at any Ψ from them.

For the swing geometries a placement at Ψ is one rotation of the Ψ = 0 placement about the
shoulder-wrist line (eqs. 10-11); geometries on a general carrier go through the IK.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from planner.robot import ik as _ik
from planner.robot.ik import GC, FloatArray
from planner.sets.collision.checker import distances_at
from planner.sets.collision.geometry import line_distance, world_frames

if TYPE_CHECKING:
    from planner.sets.collision.model import CollisionModel


@dataclass(frozen=True, eq=False)
class PoseContext:
    """What one (pose, configuration) fixes: S, u, reference placements, constant distances.

    Attributes:
        T: (4, 4) tip pose in the world frame [m]; gc: the configuration.
        terms: arm-angle terms of the IK (`planner.robot.ik.arm_angle_terms`) when some
            geometry has a general carrier, else None.
        S: (3,) shoulder centre [m], world frame; u: (3,) unit S->W direction.
        X0: (G, 4, 4) set-equivalent world placements of the robot geometries at Ψ = 0.
        speed: per robot geometry, its speed bound [m/rad] (swing) or term A (general).
        const_dist: pair index -> distance [m], for the pairs that do not vary with Ψ.
        pair_speed: per pair, its speed bound [m/rad] when that does not depend on Ψ.
        n_queries: coal queries made to build the context (the constant distances).
    """

    T: FloatArray
    gc: GC
    terms: Any
    S: FloatArray
    u: FloatArray
    X0: FloatArray
    speed: list[float]
    const_dist: dict[int, float]
    pair_speed: list[float]
    n_queries: int


def pose_context(model: CollisionModel, T: ArrayLike, gc: ArrayLike | GC) -> PoseContext:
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
    L0 = robot.link_placements(q0)
    Fw = world_frames(robot, q0)
    S, W = Fw[0, :3, 3], Fw[4, :3, 3]
    u = (W - S) / np.linalg.norm(W - S)
    X0 = np.array([L0[gi.carrier] @ gi.placement for gi in geoms]).reshape(-1, 4, 4)
    speed = [0.0] * len(geoms)
    for k in tables.swing:
        speed[k] = line_distance(X0[k, :3, 3], S, u) + geoms[k].radius
    for k in tables.general:
        speed[k] = geoms[k].speed_const
    terms = None
    if tables.general:
        terms, _ = _ik.arm_angle_terms(robot.to_canonical_pose(T), robot.geometry, g.elbow)
    G = len(speed)
    pair_speed = [speed[p.a] + (speed[p.b] if p.b < G else 0.0) for p in model.pairs]
    const = [i for i, c in enumerate(tables.constant) if c]
    const_dist = dict(zip(const, distances_at(model, const, X0), strict=True)) if const else {}
    return PoseContext(T, g, terms, S, u, X0, speed, const_dist, pair_speed, len(const))


def _rodrigues(u: FloatArray, psi: FloatArray) -> FloatArray:
    """Rotations (M, 3, 3) by angles psi [rad] about unit axis u."""
    K = np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
    s, c = np.sin(psi)[:, None, None], np.cos(psi)[:, None, None]
    return np.eye(3) + s * K + (1.0 - c) * (K @ K)


def placements(
    model: CollisionModel, pose: PoseContext, psi: FloatArray
) -> tuple[FloatArray, FloatArray | None, FloatArray | None]:
    """Set-equivalent world placements and singular angles at arm angles psi (M,) [rad].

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
    if tables.general:
        robot = model.robot
        qc = _ik.joints_from_terms(pose.terms, psi, pose.gc.arm, pose.gc.wrist)
        L = robot.link_placements(robot.srs.from_canonical(qc))
        for k in tables.general:
            gi = model.geometries[k]
            X[:, tables.slot[k]] = L[:, gi.carrier] @ gi.placement
        th_s, th_w = np.abs(qc[:, 1]), np.abs(qc[:, 5])
    return X, th_s, th_w
