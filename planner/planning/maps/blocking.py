"""What closes a band of arm angles: the typed cause at given (s, Ψ), and the refusal error."""

from __future__ import annotations

from collections import Counter
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from planner.errors import NoPlanError, UnreachableError
from planner.robot.ik import GC
from planner.sets.feasible import Blocker, BlockerKind

if TYPE_CHECKING:
    from planner.planning.maps.connectivity import Connectivity
    from planner.planning.maps.feasibility import FeasibilityMap

__all__ = ["BlockedPathError", "blocker_phrase", "explain_blocked"]


def blocker_phrase(b: Blocker | None) -> str:
    """What closes a band, for a person: ``collision with post``, ``joint limits (joint 6)``,
    ``self-collision A / B``, ``the reach boundary (unreachable)`` (str(Blocker) but for the
    last)."""
    if b is None:
        return "an unknown cause"
    if b.kind is BlockerKind.UNREACHABLE:
        return "the reach boundary (unreachable)"
    return str(b)


def explain_blocked(
    fmap: FeasibilityMap, s: float, psi: NDArray[np.float64]
) -> tuple[Blocker, float]:
    """What makes the arm angles `psi` infeasible at s: the most common cause, and an example.

    Per arm angle: out of reach, else the first joint whose limit set excludes it, else the
    pair attaining the smallest clearance (one batch `CollisionModel.clearance` query).

    Returns:
        (the most common cause, the arm angle [rad] with that cause nearest the middle of psi).
    """
    T = fmap.path.pose(float(s))
    mid = float(psi[psi.size // 2])
    try:
        per = fmap.robot.joint_limit_intervals(T, fmap.gc, per_joint=True)
    except UnreachableError as exc:
        return Blocker(BlockerKind.UNREACHABLE, detail=str(exc)), mid
    causes: list[Blocker | None] = [None] * psi.size
    for i, p in enumerate(psi):
        for j, lim in per.items():
            if not lim.contains(float(p), tol=1e-9):
                causes[i] = Blocker(BlockerKind.JOINT_LIMITS, joint=int(j))
                break
    rest = [i for i, c in enumerate(causes) if c is None]
    if rest and fmap.collision is not None:
        cl = fmap.collision.clearance(T, fmap.gc, psi[rest])
        for n, i in enumerate(rest):
            pi = int(cl.pair_index[n])
            if cl.free[n] or pi < 0:
                continue
            pair = fmap.collision.pairs[pi]
            kind = BlockerKind.OBSTACLE if pair.kind == "obstacle" else BlockerKind.SELF
            causes[i] = Blocker(kind, names=tuple(pair.names))
    known = [c for c in causes if c is not None]
    if not known:  # within the boundary tolerance of a feasible angle: say what is nearest
        return Blocker(BlockerKind.COLLISION), mid
    best = Counter(known).most_common(1)[0][0]
    hits = [i for i, c in enumerate(causes) if c == best]
    i_best = min(hits, key=lambda i: abs(i - psi.size // 2))
    return best, float(psi[i_best])


class BlockedPathError(NoPlanError):
    """No configuration's feasible region joins s = 0 to s = 1 (proved by the sweep).

    Attributes:
        components: {gc: Connectivity} for every configuration analysed.
        maps: {gc: FeasibilityMap} (refined by the analysis), for plots.
        (and those of NoPlanError: s, reason, gc, psi, blocker, segment)
    """

    def __init__(
        self,
        message: str,
        components: dict[GC, Connectivity],
        maps: dict[GC, FeasibilityMap],
        *,
        s: float,
        reason: str,
        gc: Any = None,
        psi: float | None = None,
        blocker: Any = None,
    ):
        super().__init__(message, s=s, reason=reason, gc=gc, psi=psi, blocker=blocker)
        self.components = dict(components)
        self.maps = dict(maps)
