"""IK contracts the mutation run showed unpinned: the rotation tolerance and zero-sign conventions.

* Input rotations within 1e-3 of orthonormal (||R^T R - I||, Frobenius) are projected onto SO(3),
  others refused (docs/how-it-works.md / `check_pose`): checked at 2x and 0.5x the documented
  value, through the scalar, array and batched entry points;
* `arm_angle` reads a zero sine (q2 = 0, q6 = 0) and q4 = 0 as +1 ("zero sines count as +1").
"""

from __future__ import annotations

import numpy as np
import pytest

from planner.errors import InputError
from planner.robot.ik import GC
from planner.robot.model import Robot

ORTHO_TOL = 1e-3  # documented, written out (reading it from the module would follow a mutant)
Q = np.array([0.3, 0.8, -0.4, 1.2, 0.5, -0.9, 0.2])


def _stretched(T: np.ndarray, dev: float) -> np.ndarray:
    """T with its rotation scaled by (1 + d) along its first column: ||R^T R - I|| = dev."""
    d = np.sqrt(1.0 + dev) - 1.0  # (1 + d)^2 - 1 = dev
    out = T.copy()
    out[:3, :3] = T[:3, :3] @ np.diag([1.0 + d, 1.0, 1.0])
    return out


@pytest.mark.parametrize("entry", ["scalar", "array", "batch", "limits"])
def test_rotation_tolerance_is_the_documented_one(iiwa: Robot, entry: str) -> None:
    T = iiwa.fk(Q)
    calls = {
        "scalar": lambda M: iiwa.ik(M, 0.4, (1, 1, 1)),
        "array": lambda M: iiwa.ik(M, np.array([0.4, -1.0]), (1, 1, 1)),
        "batch": lambda M: iiwa.ik_batch(M[None], np.array([0.4]), (1, 1, 1)),
        "limits": lambda M: iiwa.joint_limit_intervals(M, (1, 1, 1)),
    }
    call = calls[entry]
    with pytest.raises(InputError, match="not a rotation"):
        call(_stretched(T, 2.0 * ORTHO_TOL))
    accepted = call(_stretched(T, 0.5 * ORTHO_TOL))  # projected onto SO(3), solved
    assert accepted is not None
    if entry in ("scalar", "array", "batch"):
        q = np.atleast_2d(np.asarray(accepted)).reshape(-1, 7)
        for qk in q:  # the projection of R diag(1 + d, 1, 1) is R itself
            np.testing.assert_allclose(iiwa.fk(qk)[:3, :3], T[:3, :3], atol=1e-9)


def test_zero_signs_count_as_plus_one(iiwa: Robot) -> None:
    # the packaged iiwa's map onto the canonical chain is the identity, so a zero stays exactly
    # zero (Drake's offsets of ~1e-16 rad turn it into a signed rounding error)
    for robot in (iiwa,):
        for j in (1, 3, 5):  # canonical q2, q4, q6 exactly zero
            qc = np.array([0.4, 0.7, -0.3, -1.1, 0.5, -0.8, 0.2])
            qc[j] = 0.0
            q = robot.srs.from_canonical(qc)
            _, gc = robot.arm_angle(q)
            want = [-1 if v < 0 else 1 for v in (qc[1], qc[3], qc[5])]
            want[(j - 1) // 2] = 1
            assert gc == GC(*want), (robot.urdf_path.name, j, gc)
            # and the batch form agrees on the same rows
            _, gcs = robot.arm_angle(np.stack([q, q]))
            assert gcs.tolist() == [list(gc), list(gc)]
