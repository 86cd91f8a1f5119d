"""The joint path q(s) of a planned Ψ(s): exact IK along it, sampled densely, jumps refused."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from planner.errors import InputError, NoPlanError
from planner.planning.paths.spec import CartesianPath
from planner.planning.search.types import PsiPath
from planner.robot.ik import GC
from planner.robot.model import Robot

__all__ = ["CHORD_TOL_M", "JOINT_PATH_DS", "MAX_JOINT_STEP", "fail_message", "joint_path"]

#: Joint-path sampling step in s before timing (the spline through these points is timed).
JOINT_PATH_DS = 0.002
#: Largest joint step [rad] allowed between consecutive joint-path samples (IK branch flips).
MAX_JOINT_STEP = 0.15
#: Largest distance [m] of the tool path from the chord between two consecutive samples (at
#: the middle of the step): where the path turns sharply, steps are halved until it holds.
CHORD_TOL_M = 1e-5
#: Most halvings of a step for `CHORD_TOL_M` (0.002 / 2^30 in s: a turn sharper than that is
#: a corner the tool cannot follow without leaving the path).
MAX_HALVINGS = 30


def fail_message(s: float, T: NDArray[np.float64], reason: str) -> str:
    """The one-line "cannot be followed at s" message, with the tool position at s."""
    p = T[:3, 3]
    return (
        f"no plan: the path cannot be followed at s = {s:.3f} (tool at x={p[0]:.3f} "
        f"y={p[1]:.3f} z={p[2]:.3f} m): {reason}"
    )


def joint_path(
    robot: Robot, path: CartesianPath, g: GC, psi_path: PsiPath
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(s, q) from the exact IK along Ψ(s), every JOINT_PATH_DS in s; where a joint steps by more
    than MAX_JOINT_STEP (fast near a wrist singularity, or an IK branch flip) it is sampled 4
    times finer, and only a step that persists (a flip) is an error.

    Raises:
        NoPlanError: an unreachable sample, or a joint jump at the fine sampling.
    """
    from planner.planning.timing.parameterize import check_continuity

    for ds in (JOINT_PATH_DS, 0.25 * JOINT_PATH_DS):
        n = max(int(np.ceil(1.0 / ds)) + 1, 51)
        s_dense = dense_where_sharp(path, np.linspace(0.0, 1.0, n))
        psi_dense = psi_path.psi_at(s_dense)
        q_dense = robot.ik_batch(path.pose(s_dense), psi_dense, g, on_unreachable="nan")
        if not np.all(np.isfinite(q_dense)):
            bad = float(s_dense[np.flatnonzero(~np.isfinite(q_dense).all(axis=1))[0]])
            raise NoPlanError(fail_message(bad, path.pose(bad), "unreachable"), s=bad)
        try:
            check_continuity(s_dense, q_dense, MAX_JOINT_STEP)
        except NoPlanError:
            if ds < JOINT_PATH_DS:
                raise
            continue
        return s_dense, q_dense
    raise AssertionError("unreachable")  # pragma: no cover


def dense_where_sharp(path: CartesianPath, s: NDArray[np.float64]) -> NDArray[np.float64]:
    """`s` with steps halved where the path at the step's middle is more than CHORD_TOL_M from
    the chord (the tool between two samples then stays near the path): a tight curve, such as
    the ends of a very eccentric ellipse, gets samples as dense as its curvature needs.

    Raises:
        InputError: a step still misses the path after MAX_HALVINGS halvings (a corner).
    """
    p = path.position(s)
    for _ in range(MAX_HALVINGS):
        mid = 0.5 * (s[:-1] + s[1:])
        pm = path.position(mid)
        off = np.linalg.norm(pm - 0.5 * (p[:-1] + p[1:]), axis=-1) > CHORD_TOL_M
        if not np.any(off):
            return s
        s = np.insert(s, np.flatnonzero(off) + 1, mid[off])
        p = np.insert(p, np.flatnonzero(off) + 1, pm[off], axis=0)
    i = int(np.flatnonzero(off)[0])
    raise InputError(
        f"task path: turns too sharply near s = {mid[i]:.6f} for the tool to follow it within "
        f"{CHORD_TOL_M:g} m (a corner or a radius of curvature far below a micrometre)"
    )
