"""Robot collision geometry: how each geometry's set moves with Ψ (carriers), bounding radii.

What moves with Ψ (for a fixed tip pose)
----------------------------------------
The shoulder centre S and the wrist centre W are fixed by the pose, and the canonical frames
satisfy R_S(Ψ) = Rot(u, Ψ) R_S(0) with u the unit S->W direction (eqs. 10-11). Hence:

* link 0 (base) never moves; link 7 (and everything fixed to it) is fixed by the tip pose;
* links 3 and 4 (upper arm after joint 3, forearm before joint 5) *swing* rigidly about the
  S-W line at unit angular rate: a point at distance r from the line moves at speed r;
* links 1, 2 and 5, 6 move too, with joint rates q1', q3', q5', q7' that are unbounded near the
  shoulder / wrist singularities (q2 = 0, q6 = 0).

A geometry whose shape is symmetric about a joint axis does not change as that joint turns
(a sphere centred on the axis, a cylinder / capsule / cone coaxial with it), so as a *set* it
rides on the neighbouring link. Every robot geometry is given a *carrier*: the first link among
0, 7 (fixed), 3, 4 (swing) and its own link relative to which its set is invariant (tested
numerically on random configurations). For the packaged iiwa all moving geometry swings rigidly
(link 1's and 2's spheres / cylinders are coaxial with joints 1 and 3, link 5's cylinder with
joint 5, link 6's sphere is centred at W), so placements at any Ψ are one rotation about S-W.

"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import coal
import numpy as np
from numpy.typing import ArrayLike

from planner.core.poses import invert_pose
from planner.core.types import FloatArray
from planner.errors import PlannerError
from planner.robot import ik as _ik
from planner.robot.ik import GC
from planner.sets.collision.memo import memo

#: Tolerance [m] of the numerical tests of set invariance (carrier detection).
INVARIANCE_TOL = 1e-9

_FIXED_CARRIERS = (0, 7)
_SWING_CARRIERS = (3, 4)
_MOTION = {
    0: "fixed",
    7: "fixed",
    3: "swing",
    4: "swing",
    1: "link1",
    2: "link2",
    5: "link5",
    6: "link6",
}


@dataclass(frozen=True, eq=False)
class GeometryInfo:
    """One robot collision geometry and how its set moves with Ψ.

    Attributes:
        index: index in ``robot.collision_model.geometryObjects``.
        name: geometry name.
        link: name of the link (body frame) it is attached to.
        joint: Pinocchio joint (link) index 0..7 it is attached to.
        carrier: link 0..7 relative to which its *set* is fixed (see module docstring).
        motion: "fixed", "swing", "link1", "link2", "link5" or "link6".
        placement: (4, 4) set-equivalent placement in the carrier's joint frame.
        radius: bounding radius of the shape about its local origin [m].
    """

    index: int
    name: str
    link: str
    joint: int
    carrier: int
    motion: str
    placement: FloatArray
    radius: float


def _symmetry(shape: Any) -> str:
    """ "point" (sphere), "axis" (about local z: cylinder, capsule, cone) or "none"."""
    if isinstance(shape, coal.Sphere):
        return "point"
    if isinstance(shape, (coal.Cylinder, coal.Capsule, coal.Cone)):
        return "axis"
    return "none"


def _bounding_radius(shape: Any) -> float:
    """Radius [m] of a ball about the shape's local origin that contains the shape."""
    if isinstance(shape, coal.Sphere):
        return float(shape.radius)
    if isinstance(shape, (coal.Cylinder, coal.Cone)):
        return math.hypot(float(shape.radius), float(shape.halfLength))
    if isinstance(shape, coal.Capsule):
        return float(shape.radius) + float(shape.halfLength)
    if isinstance(shape, coal.Box):
        return float(np.linalg.norm(np.asarray(shape.halfSide, dtype=float)))
    shape.computeLocalAABB()
    lo = np.asarray(shape.aabb_local.min_, dtype=float)
    hi = np.asarray(shape.aabb_local.max_, dtype=float)
    corners = np.array(
        [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    )
    return float(np.max(np.linalg.norm(corners, axis=1)))


def _invariant(Y: FloatArray, sym: str) -> bool:
    """Whether the shape set placed at Y (K, 4, 4) (relative to a candidate carrier) is fixed."""
    t = Y[:, :3, 3]
    if np.max(np.abs(t - t[0])) > INVARIANCE_TOL:
        return False
    if sym == "point":
        return True
    if sym == "axis":
        z = Y[:, :3, 2]
        return bool(np.max(np.linalg.norm(np.cross(z, z[0]), axis=1)) <= INVARIANCE_TOL)
    return bool(np.max(np.abs(Y[:, :3, :3] - Y[0, :3, :3])) <= INVARIANCE_TOL)


def random_configs(robot: Any, n: int, seed: int) -> FloatArray:
    """n seeded random joint vectors (n, 7) [rad] within the limits (±pi where unlimited)."""
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(robot.lower), robot.lower, -math.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, math.pi)
    return rng.uniform(lo, hi, size=(n, 7))


def world_frames(robot: Any, q: FloatArray) -> FloatArray:
    """Canonical frames F_1..F_7, flange (..., 8, 4, 4) in the world frame."""
    F = _ik.canonical_frames(robot.srs.to_canonical(q), robot.geometry)
    return robot.base @ robot.srs.T_root_base @ F


def arm_points(robot: Any, q: ArrayLike) -> FloatArray:
    """Shoulder S, elbow E, wrist W and tip positions (..., 4, 3) [m], world frame.

    Args:
        robot: the arm.
        q: URDF joint angles (..., 7) [rad].
    """
    q = np.asarray(q, dtype=float)
    F = world_frames(robot, q)
    tip = robot.fk_batch(q)[..., :3, 3]
    return np.stack([F[..., 0, :3, 3], F[..., 3, :3, 3], F[..., 4, :3, 3], tip], axis=-2)


def joint_link_names(robot: Any) -> dict[int, str]:
    """Name of each joint's body: its first body frame (the URDF child link of the joint)."""
    import pinocchio as pin

    names: dict[int, str] = {}
    for fr in robot.model.frames:
        if fr.type == pin.BODY and fr.parentJoint not in names:
            names[int(fr.parentJoint)] = str(fr.name)
    return names


def link_motion(robot: Any, n_poses: int = 6, seed: int = 0) -> tuple[bool, ...]:
    """Which links (joint frames 0..7) move when Ψ changes with the tip pose fixed.

    Derived numerically: for random in-limit configurations, the link placements at the
    configuration's own arm angle are compared with those at Ψ + 0.7 rad and Ψ - 1.3 rad.

    Returns:
        8 booleans, True for a link that moves (for an SRS arm: links 1-6).
    """
    q = random_configs(robot, n_poses, seed)
    T = robot.fk_batch(q)
    psi, gcs = robot.arm_angle(q)
    moved = np.zeros(8, dtype=bool)
    for k in range(n_poses):
        gc = GC(*(int(v) for v in gcs[k]))
        qs = robot.ik(T[k], np.array([psi[k], psi[k] + 0.7, psi[k] - 1.3]), gc)
        L = robot.link_placements(qs)
        moved |= np.max(np.abs(L[1:] - L[0]), axis=(0, 2, 3)) > 1e-9
    return tuple(bool(v) for v in moved)


def classify_geometry(
    robot: Any, n_configs: int = 16, seed: int = 12345
) -> tuple[GeometryInfo, ...]:
    """Carrier, motion class, bounding radius and speed constants of every robot geometry.

    Raises:
        PlannerError: the robot's collision geometry could not be loaded.
    """
    if getattr(robot, "collision_error", ""):
        raise PlannerError(
            f"collision geometry of {robot.urdf_path.name} could not be loaded: "
            f"{robot.collision_error}"
        )
    return memo(robot, ("classify", n_configs, seed), lambda: _classify(robot, n_configs, seed))


def _classify(robot: Any, n_configs: int, seed: int) -> tuple[GeometryInfo, ...]:
    Q = random_configs(robot, n_configs, seed)
    L = robot.link_placements(Q)  # (K, 8, 4, 4)
    Linv = invert_pose(L)
    link_names = joint_link_names(robot)
    frames = robot.model.frames
    out = []
    for k, go in enumerate(robot.collision_model.geometryObjects):
        j = int(go.parentJoint)
        P = np.asarray(go.placement.homogeneous, dtype=float)
        X = L[:, j] @ P
        sym = _symmetry(go.geometry)
        order = [e for e in (*_FIXED_CARRIERS, *_SWING_CARRIERS) if e != j] + [j]
        carrier = j
        for e in order:
            if _invariant(Linv[:, e] @ X, sym):
                carrier = e
                break
        Pc = Linv[0, carrier] @ X[0]
        rho = _bounding_radius(go.geometry)
        try:
            link = str(frames[int(go.parentFrame)].name)
        except (IndexError, AttributeError):  # pragma: no cover - Pinocchio always sets it
            link = link_names.get(j, f"link{j}")
        out.append(GeometryInfo(k, str(go.name), link, j, carrier, _MOTION[carrier], Pc, rho))
    return tuple(out)
