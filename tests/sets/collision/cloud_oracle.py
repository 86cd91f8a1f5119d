"""Brute-force oracle of the point-cloud tests: robot-to-point distances from the URDF's shapes.

Independent of `planner.sets.collision.cloud`: every robot collision shape (cylinders and
spheres on the packaged iiwa, also capsules and boxes) is placed with Pinocchio's own forward
kinematics and its distance to every point is computed in NumPy.
"""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin

from planner.robot.model import Robot


def _shape_distance(shape: object, X: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Distance [m] (negative inside) of each point (N, 3) to a coal shape placed at X."""
    v = (pts - X[:3, 3]) @ X[:3, :3]  # shape frame
    if isinstance(shape, coal.Sphere):
        return np.linalg.norm(v, axis=1) - shape.radius
    if isinstance(shape, coal.Capsule):
        z = np.clip(v[:, 2], -shape.halfLength, shape.halfLength)
        return np.linalg.norm(v - np.c_[0 * z, 0 * z, z], axis=1) - shape.radius
    if isinstance(shape, coal.Cylinder):
        dr = np.hypot(v[:, 0], v[:, 1]) - shape.radius
        dz = np.abs(v[:, 2]) - shape.halfLength
        out = np.hypot(np.maximum(dr, 0), np.maximum(dz, 0))
        return np.where((dr <= 0) & (dz <= 0), np.maximum(dr, dz), out)
    if isinstance(shape, coal.Box):
        d = np.abs(v) - np.asarray(shape.halfSide)
        out = np.linalg.norm(np.maximum(d, 0), axis=1)
        return np.where(np.all(d <= 0, axis=1), d.max(axis=1), out)
    raise TypeError(f"oracle: no distance for {type(shape).__name__}")


def _bounding_radius(shape: object) -> float:
    if isinstance(shape, coal.Sphere):
        return float(shape.radius)
    if isinstance(shape, coal.Cylinder):
        return float(np.hypot(shape.radius, shape.halfLength))
    if isinstance(shape, coal.Capsule):
        return float(shape.radius + shape.halfLength)
    return float(np.linalg.norm(shape.halfSide))


def min_point_distance(
    robot: Robot,
    q: np.ndarray,
    pts: np.ndarray,
    skip: frozenset[int] = frozenset(),
    cap: float = 0.25,
) -> np.ndarray:
    """(M,) smallest distance [m] from any point (N, 3, world) to any robot collision shape
    but those fixed to the base and those of `skip` (indices), at each joint vector of q
    (M, 7); exact below `cap` [m], `cap` where every point is farther (a k-d tree finds the
    points within the shape's bounding ball plus cap; all of them are measured)."""
    from scipy.spatial import cKDTree

    tree = cKDTree(pts)
    model, gm = robot.model, robot.collision_model
    data, gd = model.createData(), gm.createData()
    out = np.full(len(q), cap)
    for m, qm in enumerate(np.atleast_2d(q)):
        pin.updateGeometryPlacements(model, data, gm, gd, qm)
        for k, go in enumerate(gm.geometryObjects):
            if go.parentJoint == 0 or k in skip:
                continue
            X = robot.base @ gd.oMg[k].homogeneous
            near = tree.query_ball_point(X[:3, 3], _bounding_radius(go.geometry) + cap)
            if near:
                d = float(_shape_distance(go.geometry, X, pts[near]).min())
                out[m] = min(out[m], d)
    return out
