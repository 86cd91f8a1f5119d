"""The URDF's own serial chain, vectorised: FK, joint frames, and Newton polish of IK solutions.

On a near-SRS arm (axes within `srs.SRS_TOLERANCE` of an SRS chain) the analytic IK solves the
ideal SRS chain nearest to the URDF; a few Newton steps on this chain then move each solution
onto the URDF itself. The chain is Pinocchio's reduced model written out: joint j's placement in
its parent joint's frame, then a rotation about its axis (in its own frame); the tip frame is
fixed to joint 7.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from planner.core.types import FloatArray

#: Newton steps at most; each squares the residual (4e-5 m -> 1e-9 -> 1e-18).
MAX_STEPS = 6
#: Damping of the normal equations (keeps a step finite at a singular configuration).
DAMPING = 1e-12
#: Residual [m, rad] below which a solution counts as polished.
RESIDUAL_TOL = 1e-13


class URDFChain(NamedTuple):
    """The 7-joint chain of a URDF, as Pinocchio's reduced model holds it.

    Attributes:
        placements: (7, 4, 4) joint j's frame in joint j-1's frame at q_j = 0 (j-1 = root for 1).
        axes: (7, 3) unit rotation axis of joint j in its own frame.
        tip: (4, 4) tip frame in joint 7's frame.
    """

    placements: FloatArray
    axes: FloatArray
    tip: FloatArray

    @classmethod
    def from_model(cls, model: Any, tip_id: int, axes_root: FloatArray) -> URDFChain:
        """The chain of a reduced Pinocchio model of 7 revolute joints.

        Args:
            model: the reduced model (joints 1..7, in chain order).
            tip_id: the tip frame's id in `model`.
            axes_root: (7, 3) joint axes in the root frame at q = 0.
        """
        import pinocchio as pin

        placements = np.stack([model.jointPlacements[j].homogeneous for j in range(1, 8)])
        data = model.createData()
        pin.forwardKinematics(model, data, np.zeros(model.nq))
        axes = np.stack([data.oMi[j].rotation.T @ axes_root[j - 1] for j in range(1, 8)])
        axes /= np.linalg.norm(axes, axis=-1, keepdims=True)
        for a in (placements, axes):
            a.setflags(write=False)
        tip = np.array(model.frames[tip_id].placement.homogeneous)
        tip.setflags(write=False)
        return cls(placements, axes, tip)

    def frames(self, q: ArrayLike) -> FloatArray:
        """Joint frames 1..7 and the tip, (..., 8, 4, 4), in the root frame."""
        q = np.asarray(q, dtype=float)
        rot = _axis_rotations(self.axes, q)  # (..., 7, 3, 3)
        out = np.zeros(q.shape[:-1] + (8, 4, 4))
        out[..., 3, 3] = 1.0
        R = np.broadcast_to(np.eye(3), q.shape[:-1] + (3, 3))
        p = np.zeros(q.shape[:-1] + (3,))
        for j in range(7):
            P = self.placements[j]
            p = p + R @ P[:3, 3]
            R = R @ P[:3, :3] @ rot[..., j, :, :]
            out[..., j, :3, :3] = R
            out[..., j, :3, 3] = p
        out[..., 7, :3, 3] = p + R @ self.tip[:3, 3]
        out[..., 7, :3, :3] = R @ self.tip[:3, :3]
        return out

    def fk(self, q: ArrayLike) -> FloatArray:
        """Tip pose(s) (..., 4, 4) in the root frame for joint angles q (..., 7) [rad]."""
        return self.frames(q)[..., 7, :, :]

    def polish(self, target: ArrayLike, q0: ArrayLike) -> FloatArray:
        """Newton steps from q0 (..., 7) until the tip reaches target (..., 4, 4) (root frame).

        Each step is the least-norm joint change J^+ e for the residual e = (position error,
        rotation error) in the root frame: it keeps the solution next to the analytic one (the
        seventh, redundant direction is not used). Rows with NaN stay NaN.

        Returns:
            (..., 7) joint angles [rad], unwrapped (next to q0).
        """
        q: FloatArray = np.array(q0, dtype=float)
        shape = q.shape
        target = np.broadcast_to(np.asarray(target, dtype=float), shape[:-1] + (4, 4))
        q, target = q.reshape(-1, 7), target.reshape(-1, 4, 4)
        bad = ~np.isfinite(q).all(axis=-1)
        q[bad] = 0.0
        for _ in range(MAX_STEPS):
            F = self.frames(q)
            tip = F[..., 7, :, :]
            e = np.empty(q.shape[:-1] + (6,))
            e[..., :3] = target[..., :3, 3] - tip[..., :3, 3]
            Re = target[..., :3, :3] @ np.swapaxes(tip[..., :3, :3], -1, -2)
            e[..., 3:] = 0.5 * np.stack(
                [Re[..., 2, 1] - Re[..., 1, 2], Re[..., 0, 2] - Re[..., 2, 0],
                 Re[..., 1, 0] - Re[..., 0, 1]], axis=-1,
            )  # fmt: skip
            err = np.abs(e).max(axis=-1)
            err[bad] = 0.0
            if not np.any(err > RESIDUAL_TOL):
                break
            z = np.einsum("...jab,jb->...ja", F[..., :7, :3, :3], self.axes)  # (..., 7, 3)
            lever = tip[..., None, :3, 3] - F[..., :7, :3, 3]
            J = np.concatenate([np.cross(z, lever), z], axis=-1)  # (..., 7, 6) = J^T
            JJt = np.swapaxes(J, -1, -2) @ J + DAMPING * np.eye(6)  # (..., 6, 6)
            y = np.linalg.solve(JJt, e[..., None])[..., 0]
            q = q + np.einsum("...jk,...k->...j", J, y)
        q[bad] = np.nan
        return q.reshape(shape)


def _axis_rotations(axes: FloatArray, q: FloatArray) -> FloatArray:
    """Rotations (..., 7, 3, 3) about the unit axes (7, 3) by angles q (..., 7) (Rodrigues)."""
    s, c = np.sin(q)[..., None, None], np.cos(q)[..., None, None]
    K = np.zeros((7, 3, 3))
    K[:, 0, 1], K[:, 0, 2], K[:, 1, 2] = -axes[:, 2], axes[:, 1], -axes[:, 0]
    K[:, 1, 0], K[:, 2, 0], K[:, 2, 1] = axes[:, 2], -axes[:, 1], axes[:, 0]
    return np.eye(3) + s * K + (1.0 - c) * (K @ K)
