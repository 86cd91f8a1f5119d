"""The certified Ψ scan: collision-free arm-angle sets of one pose and configuration.

Lipschitz bound and what `collision_free_intervals` guarantees
--------------------------------------------------------------
For each moving geometry k a speed bound s_k [m/rad] bounds how far any point of its set moves
per radian of Ψ (a Hausdorff-distance rate), so every pair distance d_p(Ψ) is Lipschitz with
constant s_a + s_b. With c the centre and ρ the bounding radius of the shape about c:

* swing (carrier 3, 4):  s = dist(c, S-W line) + ρ                         (exact rigid rotation)
* carrier 1:              s = |q1'| (dist(c, axis 1) + ρ)
* carrier 2:              s = |c - S| + ρ + |q3'| (dist(c, axis 3) + ρ)
* carrier 5:              s = |c - W| + ρ + |q5'| (dist(c, axis 5) + ρ)
* carrier 6:              s = |q7'| (dist(c, axis 7) + ρ)

The joint rates follow from the ZYZ Euler angles of R_S (spatial angular velocity u, |u| = 1) and
of R_W = R_4^T R_07 (angular velocity -R_4^T u): |q3'|, |q7'| <= 1 / sin θ and |q1'|, |q5'| <=
1 + 1 / sin θ with θ = |q2| (resp. |q6|). θ itself changes at most at unit rate, so over a window
of half-width h, sin θ >= min(sin(θ0 - h), sin(θ0 + h)) (0 if the window reaches 0 or pi).

The scan evaluates pair distances at sample points. A sample where every pair is clear by an
excess e_p certifies the window |ΔΨ| <= min_p e_p / s_p as collision-free; a sample where a pair
lacks clearance by e_p certifies |ΔΨ| <= e_p / s_p as colliding. Per pair certificates are
inherited by sub-windows, so far-away pairs are not queried again, and a pair whose
bounding-volume lower bound (ball about the robot shape, world box around the obstacle piece)
already certifies it needs no coal query at all. Starting from a grid of spacing
`INITIAL_STEP` (including the ends of every scanned piece), each uncertified gap gets `SPLIT`
evenly spaced samples (bisection for 1) per level, until every gap is at most `tol` wide. All
samples of a level are placed with one vectorised call. With exact distances this gives:

1. every Ψ of a certified window has the reported status (free windows: all pairs clear);
2. the uncertified rest is a set of *windows* each at most `tol` wide; a window between free
   and colliding windows is reported colliding (so each reported boundary is a certified free
   point within `tol` of a true boundary), a window between two free windows is reported free;
3. hence no free or colliding interval wider than `tol` is missed, reported boundaries lie
   within `tol` of true ones, and a reported free Ψ can only lack clearance inside a window
   between two free ones, by at most L·tol/2 (L the largest pair speed bound; < 5e-5 m for
   the iiwa at tol = 1e-4). Distances are coal's: positive ones to `GJK_TOLERANCE` (1e-9),
   penetration depths to EPA's default 1e-6 (a tighter EPA tolerance makes coal fail with
   -DBL_MAX on penetrating cylinders; such failures are read as a contact of unknown depth).

"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from planner.core.intervals import IntervalSet
from planner.robot.ik import GC, FloatArray
from planner.sets.collision.pairs import Pair

#: Default boundary tolerance [rad] of `CollisionModel.collision_free_intervals`.
DEFAULT_TOL = 1e-4
#: Grid spacing [rad] of the first pass of the scan (the ends of every piece are sampled too).
INITIAL_STEP = 0.5
#: Samples placed evenly inside every uncertified gap per refinement level.
SPLIT = 1

_FREE, _COLL = 1, 0


class ScanStats(NamedTuple):
    """Work done by one collision scan.

    Attributes:
        n_queries: coal distance queries.
        n_samples: arm angles evaluated.
        n_levels: bisection levels after the first grid.
        n_windows: uncertified windows left (each at most `tol` wide).
        time_s: wall time [s].
    """

    n_queries: int
    n_samples: int
    n_levels: int
    n_windows: int
    time_s: float


class CollisionFreeResult(NamedTuple):
    """Collision-free arm angles of one pose and configuration.

    Attributes:
        free: the set of Ψ with every pair clear (within the scanned set).
        scanned: the set that was scanned (the whole circle unless restricted).
        stats: work counters.
        blocking: names of the pair that blocks most of the scanned set (None if none does).
        blocking_pair: that pair (its kind says obstacle or self), None if none does.
    """

    free: IntervalSet
    scanned: IntervalSet
    stats: ScanStats
    blocking: tuple[str, str] | None
    blocking_pair: Pair | None = None


@dataclass(eq=False)
class _Pose:
    """What one (pose, configuration) fixes: S, u, reference placements, constant distances."""

    T: FloatArray
    gc: GC
    terms: Any  # ArmAngleTerms (batch path) for general carriers, else None
    S: FloatArray
    u: FloatArray
    X0: FloatArray  # (G, 4, 4) set-equivalent world placements at Ψ = 0
    speed: list[float]  # per robot geometry: constant speed [m/rad] (swing) or A (general)
    const_dist: dict[int, float]  # pair index -> distance, for pairs constant in Ψ
    pair_speed: list[float]  # per pair: speed bound [m/rad] when it does not depend on Ψ


def _names(pair: Pair | None) -> tuple[str, str] | None:
    return None if pair is None else pair.names


def _rodrigues(u: FloatArray, psi: FloatArray) -> FloatArray:
    """Rotations (M, 3, 3) by angles psi about unit axis u."""
    K = np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
    s, c = np.sin(psi)[:, None, None], np.cos(psi)[:, None, None]
    return np.eye(3) + s * K + (1.0 - c) * (K @ K)
