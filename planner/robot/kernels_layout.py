"""Array layouts shared by the compiled kernels and their callers, and the robot's constants.

Numba-free (importing this module compiles nothing): `planner.robot.kernels_ik` and
`planner.robot.kernels_limits` hold the kernels, `planner.robot.self_motion` calls them.

* robot constants ``C`` (`CONST_SIZE`,) float64: geometry d_bs, d_se, d_ew, d_wt [m] at 0..3;
  the canonical-pose maps ``pre`` (4x4, row-major) at 4..19 and ``post`` at 20..35; 1.0 at 36
  if both are the identity; the URDF map at `MAP` (`MAP_SIZE` values: sign (7), offset (7),
  lower (7), upper (7) [rad], and 1.0 if IK joints are snapped onto a limit within
  LIMIT_SLACK, 0.0 when a polish on the URDF chain does that instead).
* prepared pose ``P`` (2, `ROW`) float64: row 0 for elbow +1, row 1 for elbow -1. Per row: q4
  [rad] at 0, the frame vectors ox, oy, oz, dx, dy, dz, px, py, pz, rx, ry, rz (3 each) at
  1..36 (as `ik_scalar.ScalarTerms`), the URDF map copied from ``C`` at `MAP`, then the pose's
  status at `STATUS` (0 ok; 1 not finite, not orthonormal to 1e-13 or det <= 0: validate in
  Python and retry with the canonical pose; 2 out of reach), the reach excess [m] at `EXCESS`
  and |SW| [m] at `D_SW`.
* a Ψ set: a float64 block, piece count n at [0] then n pieces (lo, hi) [rad]; the whole
  circle is the single piece (-pi, pi), as `IntervalSet` stores it; `joint_limit_sets` returns
  (8, `SET_W`): joints 1..7 and their intersection.
* limit constants ``L`` (7, `LIM_W`) float64, one row per joint: [0] kind (0 unlimited, 1 the
  Ψ-independent q4, 2 cosine type q2 / q6, 3 tangent type q1 / q3 / q5 / q7); q4: [1] lower,
  [2] upper [rad], [3] sign, [4] offset; cosine: [1] n+, then n+ pairs (cos lo, cos hi) of
  ``lim & [0, pi]`` from [2]; [2 + 2 MAX_ARCS] n-, then the pairs of ``lim & [-pi, 0]``;
  tangent: [1] number of arcs of ``lim.arcs()``, then per arc cos b1, sin b1, cos b2, sin b2
  and 1.0 if it is wider than pi, from [2 + 5 i].
"""

from __future__ import annotations

import math

import numpy as np

from planner.core.intervals import IntervalSet
from planner.core.types import FloatArray
from planner.errors import PlannerError
from planner.robot.ik import ChainGeometry
from planner.robot.limits import JointLimits

MAP = 37
MAP_SIZE = 29
STATUS = MAP + MAP_SIZE
EXCESS = STATUS + 1
D_SW = STATUS + 2
ROW = STATUS + 3
CONST_SIZE = MAP + MAP_SIZE

#: Most pieces of one Ψ set (the canonical sets of these joints have at most about 6).
MAX_PIECES = 24
SET_W = 1 + 2 * MAX_PIECES
#: Most arcs of one joint's limit (a URDF limit is one arc).
MAX_ARCS = 4
LIM_W = 3 + 4 * MAX_ARCS + 5 * MAX_ARCS

_HALF = {1: IntervalSet([(0.0, math.pi)]), -1: IntervalSet([(-math.pi, 0.0)])}


def ik_constants(
    geometry: ChainGeometry,
    pre: FloatArray,
    post: FloatArray,
    sign: FloatArray,
    offset: FloatArray,
    lower: FloatArray,
    upper: FloatArray,
    snap: bool,
) -> FloatArray:
    """The robot constants ``C`` of the IK kernels (layout in the module docstring).

    Args:
        geometry: link lengths [m]; pre, post: (4, 4) world tip pose -> canonical flange pose
        maps (Tf = pre @ T @ post); sign, offset: (7,) canonical map; lower, upper: (7,) URDF
        limits [rad]; snap: snap joints within LIMIT_SLACK beyond a limit onto it.
    """
    C = np.zeros(CONST_SIZE)
    C[0:4] = tuple(geometry)
    C[4:20] = np.asarray(pre, dtype=float).ravel()
    C[20:36] = np.asarray(post, dtype=float).ravel()
    ident = np.array_equal(pre, np.eye(4)) and np.array_equal(post, np.eye(4))
    C[36] = 1.0 if ident else 0.0
    C[MAP : MAP + 7] = sign
    C[MAP + 7 : MAP + 14] = offset
    C[MAP + 14 : MAP + 21] = lower
    C[MAP + 21 : MAP + 28] = upper
    C[MAP + 28] = 1.0 if snap else 0.0
    return C


def limit_constants(limits: JointLimits) -> FloatArray:
    """The limit constants ``L`` (7, LIM_W) of `kernels_limits.joint_limit_sets`."""
    L = np.zeros((7, LIM_W))
    for j in range(7):
        lim = limits.canonical_arc(j)
        if lim is None:
            continue  # kind 0: unlimited
        if j == 3:
            L[j, :5] = (1.0, limits.lower[3], limits.upper[3], limits.sign[3], limits.offset[3])
        elif j in (1, 5):
            L[j, 0] = 2.0
            for base, sign in ((1, 1), (2 + 2 * MAX_ARCS, -1)):
                pieces = (lim & _HALF[sign]).intervals
                _check_count(len(pieces), j)
                L[j, base] = len(pieces)
                for i, (lo, hi) in enumerate(pieces):
                    L[j, base + 1 + 2 * i : base + 3 + 2 * i] = sorted((math.cos(lo), math.cos(hi)))
        else:
            arcs = lim.arcs()
            _check_count(len(arcs), j)
            L[j, :2] = (3.0, len(arcs))
            for i, (b1, b2) in enumerate(arcs):
                width = (b2 - b1) % (2.0 * math.pi)
                row = (math.cos(b1), math.sin(b1), math.cos(b2), math.sin(b2), width > math.pi)
                L[j, 2 + 5 * i : 7 + 5 * i] = row
    return L


def _check_count(n: int, j: int) -> None:
    if n > MAX_ARCS:
        raise PlannerError(f"joint {j + 1}: its limit has {n} arcs, the kernels take {MAX_ARCS}")
