"""The robot's 7-R chain for the compiled forward kinematics of `chain_kernels`.

`chain_of` reads the reduced Pinocchio model (joint placements, revolute axes) and the base, and
checks the compiled frames against `Robot.link_placements` once, so that the clearance queries
(`checker`) and the witness bounds built on them (planner.planning.strategies.margin.witness) place
the geometry as Pinocchio does.
"""

from __future__ import annotations

import logging
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from planner.core.types import FloatArray
from planner.errors import InternalError

log = logging.getLogger(__name__)

__all__ = ["Chain", "chain_of"]

#: Largest difference [m] allowed between the compiled frames and `Robot.link_placements`.
FK_TOL = 1e-9


class Chain(NamedTuple):
    """A 7-R serial chain (world frames of joints 0..7: `chain_kernels.chain_placements`).

    Attributes:
        base: (4, 4) the root (joint 0) in the world frame.
        placements: (7, 4, 4) joint j's frame in joint j-1's frame at q_j = 0.
        axes: (7, 3) unit rotation axis of joint j in its own frame.
    """

    base: FloatArray
    placements: FloatArray
    axes: FloatArray

    def frames(self, q: FloatArray) -> FloatArray:
        """World frames (M, 8, 3, 4) of joints 0..7 at joint angles q (M, 7) [rad]."""
        none = np.zeros(0, dtype=np.int64)
        return self.placements_of(q, none, np.zeros((0, 4, 4)))[0]

    def placements_of(
        self, q: FloatArray, joint: NDArray[np.int64], local: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """(frames (M, 8, 3, 4), world placements (M, G, 4, 4)) of geometries placed at local
        (G, 4, 4) in joint frames joint (G,), at joint angles q (M, 7) [rad]."""
        from planner.sets.collision.chain_kernels import chain_placements

        got: tuple[FloatArray, FloatArray] = chain_placements(
            self.base, self.placements, self.axes, _rows(q), joint, local
        )
        return got


def _rows(q: FloatArray) -> FloatArray:
    """q as a C-contiguous, writable (M, 7) float array: one compiled specialisation."""
    out = np.asarray(q, dtype=np.float64).reshape(-1, 7)
    if not (out.flags.c_contiguous and out.flags.writeable):
        out = np.array(out, dtype=np.float64, order="C")
    return out


def chain_of(robot: Any) -> Chain | None:
    """The chain of a robot whose Pinocchio model is 7 revolute joints in series (else None:
    the callers then use `Robot.link_placements`).

    Raises:
        InternalError: the compiled frames differ from `Robot.link_placements` by more than
            FK_TOL at seeded random joint vectors (a bug, not a robot property).
    """
    model = robot.model
    if model.njoints != 8 or model.nq != 7 or list(model.parents)[1:] != list(range(7)):
        log.debug("chain: not a serial 7-joint model; numpy link placements are used")
        return None
    placements = np.stack([np.asarray(model.jointPlacements[j].homogeneous) for j in range(1, 8)])
    axes = np.empty((7, 3))
    for j in range(1, 8):
        jm = model.joints[j]
        jd = jm.createData()
        jm.calc(jd, np.zeros(model.nq))
        S = np.asarray(jd.S, dtype=float).reshape(6, -1)
        if S.shape[1] != 1 or np.linalg.norm(S[:3, 0]) > 1e-12 or jm.nq != 1:
            log.debug("chain: joint %d is not revolute; numpy link placements are used", j)
            return None
        axes[j - 1] = S[3:, 0] / np.linalg.norm(S[3:, 0])
    chain = Chain(np.ascontiguousarray(robot.base, dtype=np.float64), placements, axes)
    for a in chain:
        a.setflags(write=False)
    q = np.random.default_rng(0).uniform(robot.lower, robot.upper, size=(8, 7))
    err = float(np.abs(chain.frames(q) - robot.link_placements(q)[..., :3, :]).max())
    if err > FK_TOL:
        raise InternalError(f"chain: compiled frames differ from the model's by {err:.2g} m")
    return chain
