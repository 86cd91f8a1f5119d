"""Rotation and pose helpers: roll-pitch-yaw, quaternions, SO(3) projection, slerp, pose errors.

Conventions (docs/scenes.md): poses are 4x4 homogeneous matrices; roll-pitch-yaw is fixed-axis
(extrinsic x, then y, then z), ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)``; quaternions are stored
scalar-last ``[x, y, z, w]``. Every function accepts leading batch dimensions where noted.
"""

from __future__ import annotations

import logging

import numpy as np
from numpy.typing import ArrayLike

from planner.core.types import FloatArray
from planner.errors import InputError

logger = logging.getLogger(__name__)

#: Below this rotation angle [rad] the exponential/logarithm maps use Taylor series.
_SMALL_ANGLE = 1e-6


def _as_float_array(x: ArrayLike, name: str, trailing: tuple[int, ...]) -> FloatArray:
    """Convert to a float array whose last dimensions are ``trailing``; raise InputError if not."""
    try:
        arr = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: expected numbers, got {x!r}") from exc
    k = len(trailing)
    if arr.ndim < k or arr.shape[arr.ndim - k :] != trailing:
        raise InputError(
            f"{name}: expected shape (..., {', '.join(map(str, trailing))}), got {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name}: contains non-finite values")
    return arr


def skew(w: ArrayLike) -> FloatArray:
    """Skew-symmetric cross-product matrices: ``skew(w) @ v == cross(w, v)``.

    Args:
        w: vectors, shape (..., 3).

    Returns:
        Matrices, shape (..., 3, 3).
    """
    w = np.asarray(w, dtype=float)
    z = np.zeros(w.shape[:-1])
    x, y, zz = w[..., 0], w[..., 1], w[..., 2]
    return np.stack(
        [
            np.stack([z, -zz, y], axis=-1),
            np.stack([zz, z, -x], axis=-1),
            np.stack([-y, x, z], axis=-1),
        ],
        axis=-2,
    )


def rpy_to_matrix(rpy: ArrayLike) -> FloatArray:
    """Fixed-axis roll-pitch-yaw [rad] to rotation matrix ``Rz(yaw) @ Ry(pitch) @ Rx(roll)``.

    Args:
        rpy: ``[roll, pitch, yaw]`` [rad], shape (..., 3).

    Returns:
        Rotation matrices, shape (..., 3, 3).
    """
    rpy = _as_float_array(rpy, "rpy", (3,))
    cr, cp, cy = np.cos(rpy[..., 0]), np.cos(rpy[..., 1]), np.cos(rpy[..., 2])
    sr, sp, sy = np.sin(rpy[..., 0]), np.sin(rpy[..., 1]), np.sin(rpy[..., 2])
    return np.stack(
        [
            np.stack([cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr], axis=-1),
            np.stack([sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr], axis=-1),
            np.stack([-sp, cp * sr, cp * cr], axis=-1),
        ],
        axis=-2,
    )


def matrix_to_rpy(R: ArrayLike) -> FloatArray:
    """Rotation matrix to fixed-axis roll-pitch-yaw [rad], the inverse of :func:`rpy_to_matrix`.

    Pitch is returned in [-pi/2, pi/2], roll and yaw in [-pi, pi]. At the gimbal lock
    (|pitch| = pi/2) roll is set to 0 and the whole rotation about z is put into yaw.

    Args:
        R: rotation matrices, shape (..., 3, 3).

    Returns:
        ``[roll, pitch, yaw]``, shape (..., 3).
    """
    R = _as_float_array(R, "R", (3, 3))
    cp = np.hypot(R[..., 0, 0], R[..., 1, 0])
    pitch = np.arctan2(-R[..., 2, 0], cp)
    locked = cp < 1e-9
    roll = np.where(locked, 0.0, np.arctan2(R[..., 2, 1], R[..., 2, 2]))
    # At the lock, R = Rz(yaw) Ry(+-pi/2): R[0,1] = -sin(yaw), R[1,1] = cos(yaw).
    yaw = np.where(
        locked,
        np.arctan2(-R[..., 0, 1], R[..., 1, 1]),
        np.arctan2(R[..., 1, 0], R[..., 0, 0]),
    )
    return np.stack([roll, pitch, yaw], axis=-1)


def quat_to_matrix(quat: ArrayLike) -> FloatArray:
    """Quaternion ``[x, y, z, w]`` (normalised here) to rotation matrix.

    Args:
        quat: quaternions, shape (..., 4); any nonzero norm.

    Returns:
        Rotation matrices, shape (..., 3, 3).

    Raises:
        InputError: a quaternion has (near) zero norm.
    """
    q = _as_float_array(quat, "quat", (4,))
    n = np.linalg.norm(q, axis=-1)
    if np.any(n < 1e-12):
        raise InputError(f"quat: quaternion has zero norm, got {q.tolist()}")
    q = q / n[..., None]
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], axis=-1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], axis=-1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], axis=-1),
        ],
        axis=-2,
    )


def matrix_to_quat(R: ArrayLike) -> FloatArray:
    """Rotation matrix to unit quaternion ``[x, y, z, w]`` with ``w >= 0``.

    Args:
        R: rotation matrices, shape (..., 3, 3).

    Returns:
        Quaternions, shape (..., 4).
    """
    from scipy.spatial.transform import Rotation

    R = _as_float_array(R, "R", (3, 3))
    flat = R.reshape(-1, 3, 3)
    q = Rotation.from_matrix(flat).as_quat()
    q = np.where(q[:, 3:4] < 0.0, -q, q)
    return q.reshape((*R.shape[:-2], 4))


def make_pose(xyz: ArrayLike, R: ArrayLike | None = None) -> FloatArray:
    """Homogeneous pose from a translation [m] and a rotation matrix.

    Args:
        xyz: translation, shape (..., 3).
        R: rotation, shape (..., 3, 3); None for the identity.

    Returns:
        Poses, shape (broadcast leading dims..., 4, 4).
    """
    p = _as_float_array(xyz, "xyz", (3,))
    Rm = np.eye(3) if R is None else _as_float_array(R, "R", (3, 3))
    lead = np.broadcast_shapes(p.shape[:-1], Rm.shape[:-2])
    T = np.zeros((*lead, 4, 4))
    T[..., :3, :3] = Rm
    T[..., :3, 3] = p
    T[..., 3, 3] = 1.0
    return T


def pose_from_xyz_rpy(xyz: ArrayLike, rpy: ArrayLike) -> FloatArray:
    """Homogeneous pose from a translation [m] and fixed-axis roll-pitch-yaw [rad].

    Args:
        xyz: translation, shape (..., 3).
        rpy: ``[roll, pitch, yaw]``, shape (..., 3).

    Returns:
        Poses, shape (..., 4, 4).
    """
    return make_pose(xyz, rpy_to_matrix(rpy))


def invert_pose(T: ArrayLike) -> FloatArray:
    """Inverse of rigid transforms, shape (..., 4, 4) -> (..., 4, 4)."""
    T = _as_float_array(T, "T", (4, 4))
    Rt = np.swapaxes(T[..., :3, :3], -1, -2)
    # matmul rather than einsum: the same rounding as the single-pose R.T @ p, bit for bit.
    return make_pose(-(Rt @ T[..., :3, 3, None])[..., 0], Rt)


def project_to_so3(R: ArrayLike, tol: float = 1e-3) -> FloatArray:
    """Check that ``R`` is (nearly) a rotation and return the nearest exact rotation.

    The nearest rotation in the Frobenius sense is ``U @ V^T`` from the SVD ``R = U S V^T``.

    Args:
        R: matrix, shape (..., 3, 3).
        tol: allowed orthonormality deviation ``||R^T R - I||_F``.

    Returns:
        Rotation matrices, shape (..., 3, 3), orthonormal to machine precision with det +1.

    Raises:
        InputError: a matrix deviates from orthonormality by more than ``tol`` or has a
            negative determinant (a reflection).
    """
    R = _as_float_array(R, "R", (3, 3))
    dev = np.linalg.norm(np.swapaxes(R, -1, -2) @ R - np.eye(3), axis=(-2, -1))
    worst = float(np.max(dev)) if dev.size else 0.0
    if worst > tol:
        raise InputError(
            f"R: not a rotation matrix, ||R^T R - I|| = {worst:.3g} exceeds tolerance {tol:.3g}"
        )
    det = np.linalg.det(R)
    if np.any(det < 0.0):
        raise InputError(
            f"R: not a rotation matrix, determinant {float(np.min(det)):.3g} < 0 (a reflection)"
        )
    U, _, Vt = np.linalg.svd(R)
    return U @ Vt


def so3_exp(rotvec: ArrayLike) -> FloatArray:
    """Exponential map: rotation vectors (axis * angle [rad]), shape (..., 3) -> (..., 3, 3)."""
    w = np.asarray(rotvec, dtype=float)
    theta = np.linalg.norm(w, axis=-1)
    small = theta < _SMALL_ANGLE
    safe = np.where(small, 1.0, theta)
    a = np.where(small, 1.0 - theta**2 / 6.0, np.sin(theta) / safe)
    b = np.where(small, 0.5 - theta**2 / 24.0, (1.0 - np.cos(theta)) / safe**2)
    K = skew(w)
    return np.eye(3) + a[..., None, None] * K + b[..., None, None] * (K @ K)


def so3_log(R: ArrayLike) -> FloatArray:
    """Logarithm map: rotations (..., 3, 3) -> rotation vectors (..., 3), angle in [0, pi]."""
    from scipy.spatial.transform import Rotation

    R = _as_float_array(R, "R", (3, 3))
    flat = R.reshape(-1, 3, 3)
    return Rotation.from_matrix(flat).as_rotvec().reshape((*R.shape[:-2], 3))


def rotation_distance(R1: ArrayLike, R2: ArrayLike) -> FloatArray | float:
    """Geodesic angle [rad] between rotations, in [0, pi].

    Uses ``atan2(|vee(R - R^T)| / 2, (tr R - 1) / 2)`` on ``R = R1^T R2``, accurate for small
    and large angles alike.

    Args:
        R1: rotations, shape (..., 3, 3).
        R2: rotations, shape (..., 3, 3), broadcast against ``R1``.

    Returns:
        Angles, shape (broadcast leading dims...); a float for single matrices.
    """
    A = _as_float_array(R1, "R1", (3, 3))
    B = _as_float_array(R2, "R2", (3, 3))
    R = np.swapaxes(A, -1, -2) @ B
    v = np.stack(
        [R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]],
        axis=-1,
    )
    s = 0.5 * np.linalg.norm(v, axis=-1)
    c = 0.5 * (np.trace(R, axis1=-2, axis2=-1) - 1.0)
    ang = np.arctan2(s, c)
    return float(ang) if ang.ndim == 0 else ang


def slerp(R0: ArrayLike, R1: ArrayLike, t: ArrayLike) -> FloatArray:
    """Spherical linear interpolation ``R0 @ exp(t * log(R0^T R1))`` at constant angular rate.

    Args:
        R0: start rotation, shape (3, 3).
        R1: end rotation, shape (3, 3).
        t: interpolation parameter(s), scalar or any shape; 0 gives R0, 1 gives R1
            (values outside [0, 1] extrapolate along the same geodesic).

    Returns:
        Shape (3, 3) for scalar ``t``, else ``t.shape + (3, 3)``. For rotations exactly pi
        apart the geodesic is not unique; the one chosen by scipy's logarithm is used.
    """
    A = _as_float_array(R0, "R0", (3, 3))
    B = _as_float_array(R1, "R1", (3, 3))
    if A.shape != (3, 3) or B.shape != (3, 3):
        raise InputError(
            f"slerp: R0 and R1 must be single (3, 3) matrices, got {A.shape}, {B.shape}"
        )
    tt = np.asarray(t, dtype=float)
    w = so3_log(A.T @ B)
    return A @ so3_exp(tt[..., None] * w)


def pose_error(T1: ArrayLike, T2: ArrayLike) -> tuple[FloatArray | float, FloatArray | float]:
    """Position and orientation error between poses.

    Args:
        T1: poses, shape (..., 4, 4).
        T2: poses, shape (..., 4, 4), broadcast against ``T1``.

    Returns:
        ``(position error [m], rotation error [rad])``: Euclidean distance of the origins and
        geodesic angle between the rotations; floats for single poses.
    """
    A = _as_float_array(T1, "T1", (4, 4))
    B = _as_float_array(T2, "T2", (4, 4))
    dp = np.linalg.norm(A[..., :3, 3] - B[..., :3, 3], axis=-1)
    dr = rotation_distance(A[..., :3, :3], B[..., :3, :3])
    return (float(dp) if dp.ndim == 0 else dp), dr
