"""The tool paths T(s), s in [0, 1] by arc length: line, circle, ellipse and waypoints.

Every path is an immutable object with vectorised evaluation (no Python loop over ``s``):

- ``pose(s)``: (4, 4) for scalar ``s``, ``s.shape + (4, 4)`` for arrays,
- ``position(s)`` [m], ``rotation(s)``, ``tangent(s) = dp/ds`` [m per unit s],
- ``length``: path length of the tool position [m].

Parameterisation: ``s`` is proportional to the distance travelled by the tool position, so
``|dp/ds| = length`` everywhere (up to the accuracy stated per type). Exceptions, by design:

- a line whose endpoints share the position (pure rotation): ``s`` is proportional to the
  rotation angle, ``length = 0`` and ``dp/ds = 0``;
- waypoints: ``s`` is allocated to segments by their length; a segment of zero length
  (< :data:`ZERO_LENGTH_M`) that rotates gets a share equal to its rotation angle times
  :data:`ROTATION_WEIGHT_M_PER_RAD` (metres per radian) and ``dp/ds = 0`` on it. The weighted
  total then exceeds ``length``, and on translating segments ``|dp/ds|`` equals that weighted
  total instead of ``length``.

Orientation: line and waypoint segments slerp from pose to pose at a constant angular rate in
the segment's local parameter; circle and ellipse keep a constant orientation.

Circle frame: ``p(a) = center + radius (u cos a + v sin a)`` with ``u`` the normalised projection
of the world x axis onto the circle plane (the world y axis if the normal is within 1e-6 of
the x axis) and ``v = n x u``, so ``a`` increases counter-clockwise about ``normal``.

Ellipse: ``p(a) = center + u cos a + v sin a`` (the paper's eq. 41 form; ``u``, ``v`` need not
be orthogonal), ``a`` from ``angles[0]`` to ``angles[1]``. Arc length is not linear in ``a``:
the cumulative arc length is tabulated at ``table_size + 1`` equally spaced angles by 8-point
Gauss-Legendre quadrature per table interval, and the inverse map arc length -> angle is a
cubic Hermite spline through the table with the exact derivative ``1 / |dp/da|``; both errors
are O(h^4) (position error below 1e-8 m for the default 2,000 intervals on ellipses with an
axis ratio up to 1:100, measured against adaptive quadrature).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner.core.poses import rotation_distance, so3_exp, so3_log
from planner.core.schema import MAX_COORDINATE_M
from planner.core.types import FloatArray
from planner.errors import InputError
from planner.planning.paths.base import (
    ROTATION_WEIGHT_M_PER_RAD,
    ZERO_LENGTH_M,
    CartesianPath,
    angles_arg,
    bounded_arg,
    check_s,
    fail_param,
    pose_arg,
    rotation_arg,
    vector_arg,
)

__all__ = ["CirclePath", "EllipsePath", "LinePath", "WaypointsPath"]

#: Gauss-Legendre nodes and weights on [0, 1] for the ellipse arc-length table.
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_GL_X = 0.5 * (_GL_X + 1.0)
_GL_W = 0.5 * _GL_W


class LinePath(CartesianPath):
    """Straight line between two poses, orientation slerped at a constant rate.

    Args:
        start: pose at ``s = 0`` (4, 4) (YAML key ``from``).
        end: pose at ``s = 1`` (4, 4) (YAML key ``to``); must differ from ``start`` in position
            or orientation.
    """

    kind = "line"

    def __init__(self, start: ArrayLike, end: ArrayLike):
        T0 = pose_arg(start, "from")
        T1 = pose_arg(end, "to")
        d = T1[:3, 3] - T0[:3, 3]
        w = so3_log(T0[:3, :3].T @ T1[:3, :3])
        if np.linalg.norm(d) < ZERO_LENGTH_M and np.linalg.norm(w) < 1e-12:
            fail_param("to", "must differ from 'from' in position or orientation")
        self._set("start", T0)
        self._set("end", T1)
        self._set("_d", d)
        self._set("_w", w)
        self._set("_length", float(np.linalg.norm(d)))

    start: FloatArray
    end: FloatArray
    _d: FloatArray
    _w: FloatArray
    _length: float

    @property
    def length(self) -> float:
        """Length of the path of the tool position [m]."""
        return self._length

    def _position(self, s: FloatArray) -> FloatArray:
        return self.start[:3, 3] + s[:, None] * self._d

    def _rotation(self, s: FloatArray) -> FloatArray:
        return self.start[:3, :3] @ so3_exp(s[:, None] * self._w)

    def _tangent(self, s: FloatArray) -> FloatArray:
        return np.broadcast_to(self._d, (s.size, 3)).copy()


def _circle_frame(normal: FloatArray) -> tuple[FloatArray, FloatArray]:
    """In-plane unit vectors (u, v) for a circle with unit normal n (see the module docstring)."""
    for axis in (np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])):
        proj = axis - normal * float(normal @ axis)
        norm = float(np.linalg.norm(proj))
        if norm > 1e-6:
            u = proj / norm
            return u, np.cross(normal, u)
    raise AssertionError("unreachable: x and y cannot both be parallel to a unit normal")


class CirclePath(CartesianPath):
    """Circular arc ``p(a) = center + radius (u cos a + v sin a)`` at constant orientation.

    ``a`` runs linearly in ``s`` from ``angles[0]`` to ``angles[1]`` (either direction, any span).

    Args:
        center: circle centre [m], (3,).
        normal: plane normal (nonzero, normalised here), (3,).
        radius: [m], > 0.
        angles: ``(a0, a1)`` [rad], ``a0 != a1``.
        orientation: constant tool rotation (3, 3); None for the identity.
    """

    kind = "circle"

    center: FloatArray
    normal: FloatArray
    radius: float
    angles: tuple[float, float]
    orientation: FloatArray
    u: FloatArray
    v: FloatArray

    def __init__(
        self,
        center: ArrayLike,
        normal: ArrayLike,
        radius: float,
        angles: ArrayLike = (-math.pi, math.pi),
        orientation: ArrayLike | None = None,
    ):
        c = bounded_arg(vector_arg(center, "center"), "center")
        n = vector_arg(normal, "normal")
        nn = float(np.linalg.norm(n))
        if nn < 1e-12:
            fail_param("normal", f"must be nonzero, got {n.tolist()}")
        n = n / nn
        n.flags.writeable = False
        try:
            r = float(radius)
        except (TypeError, ValueError):
            fail_param("radius", f"expected a number, got {radius!r}")
        if not math.isfinite(r) or r <= 0.0 or r > MAX_COORDINATE_M:
            fail_param("radius", f"must be > 0 and <= {MAX_COORDINATE_M:g}, got {radius}")
        u, v = _circle_frame(n)
        u.flags.writeable = False
        v.flags.writeable = False
        self._set("center", c)
        self._set("normal", n)
        self._set("radius", r)
        self._set("angles", angles_arg(angles))
        self._set("orientation", rotation_arg(orientation, "orientation"))
        self._set("u", u)
        self._set("v", v)

    @property
    def length(self) -> float:
        """Length of the path of the tool position [m]."""
        return self.radius * abs(self.angles[1] - self.angles[0])

    def angle(self, s: ArrayLike) -> FloatArray:
        """Circle angle ``a`` [rad] at ``s``, shaped like ``s``."""
        flat, shape = check_s(s)
        return self._angle(flat).reshape(shape)

    def _angle(self, s: FloatArray) -> FloatArray:
        a0, a1 = self.angles
        return a0 + s * (a1 - a0)

    def _position(self, s: FloatArray) -> FloatArray:
        a = self._angle(s)[:, None]
        return self.center + self.radius * (np.cos(a) * self.u + np.sin(a) * self.v)

    def _rotation(self, s: FloatArray) -> FloatArray:
        return np.broadcast_to(self.orientation, (s.size, 3, 3)).copy()

    def _tangent(self, s: FloatArray) -> FloatArray:
        a = self._angle(s)[:, None]
        da = self.angles[1] - self.angles[0]
        return self.radius * da * (-np.sin(a) * self.u + np.cos(a) * self.v)


class EllipsePath(CartesianPath):
    """Elliptic arc ``p(a) = center + u cos a + v sin a`` at constant orientation, s = arc length.

    See the module docstring for the arc-length table and its accuracy.

    Args:
        center: [m], (3,).
        axes: ``(u, v)``, two nonzero, non-parallel 3-vectors [m].
        angles: ``(a0, a1)`` [rad], ``a0 != a1``.
        orientation: constant tool rotation (3, 3); None for the identity.
        table_size: number of intervals of the arc-length table (>= 16).
    """

    kind = "ellipse"

    center: FloatArray
    axes: tuple[FloatArray, FloatArray]
    angles: tuple[float, float]
    orientation: FloatArray
    table_size: int
    _length: float
    _inverse: Any

    def __init__(
        self,
        center: ArrayLike,
        axes: ArrayLike,
        angles: ArrayLike = (-math.pi, math.pi),
        orientation: ArrayLike | None = None,
        table_size: int = 2000,
    ):
        from scipy.interpolate import CubicHermiteSpline

        c = bounded_arg(vector_arg(center, "center"), "center")
        try:
            ax = np.array(axes, dtype=float)
        except (TypeError, ValueError):
            fail_param("axes", f"expected two 3-vectors, got {axes!r}")
        if ax.shape != (2, 3):
            fail_param("axes", f"expected two 3-vectors, got shape {ax.shape}")
        u = bounded_arg(vector_arg(ax[0], "axes[0]"), "axes[0]")
        v = bounded_arg(vector_arg(ax[1], "axes[1]"), "axes[1]")
        nu, nv = float(np.linalg.norm(u)), float(np.linalg.norm(v))
        if nu < 1e-12:
            fail_param("axes[0]", f"must be nonzero, got {u.tolist()}")
        if nv < 1e-12:
            fail_param("axes[1]", f"must be nonzero, got {v.tolist()}")
        if float(np.linalg.norm(np.cross(u, v))) <= 1e-6 * nu * nv:
            fail_param("axes", f"u and v must not be parallel, got {u.tolist()} and {v.tolist()}")
        if int(table_size) < 16:
            raise InputError(f"table_size: must be >= 16, got {table_size}")
        self._set("center", c)
        self._set("axes", (u, v))
        self._set("angles", angles_arg(angles))
        self._set("orientation", rotation_arg(orientation, "orientation"))
        self._set("table_size", int(table_size))

        # Table over t = (a - a0) / (a1 - a0) in [0, 1]: sigma(t) = int_0^t |dp/dt| dt.
        t_nodes = np.linspace(0.0, 1.0, self.table_size + 1)
        h = 1.0 / self.table_size
        t_gl = t_nodes[:-1, None] + h * _GL_X[None, :]
        seg = h * (self._speed_t(t_gl.ravel()).reshape(t_gl.shape) @ _GL_W)
        sigma = np.concatenate([[0.0], np.cumsum(seg)])
        self._set("_length", float(sigma[-1]))
        self._set("_inverse", CubicHermiteSpline(sigma, t_nodes, 1.0 / self._speed_t(t_nodes)))

    def _dp_dt(self, t: FloatArray) -> FloatArray:
        a0, a1 = self.angles
        a = (a0 + t * (a1 - a0))[:, None]
        u, v = self.axes
        return (a1 - a0) * (-np.sin(a) * u + np.cos(a) * v)

    def _speed_t(self, t: FloatArray) -> FloatArray:
        return np.linalg.norm(self._dp_dt(t), axis=-1)

    @property
    def length(self) -> float:
        """Length of the path of the tool position [m]."""
        return self._length

    def _t(self, s: FloatArray) -> FloatArray:
        return np.clip(self._inverse(s * self._length), 0.0, 1.0)

    def angle(self, s: ArrayLike) -> FloatArray:
        """Ellipse angle ``a`` [rad] at ``s``, shaped like ``s``."""
        flat, shape = check_s(s)
        a0, a1 = self.angles
        return (a0 + self._t(flat) * (a1 - a0)).reshape(shape)

    def _position(self, s: FloatArray) -> FloatArray:
        a0, a1 = self.angles
        a = (a0 + self._t(s) * (a1 - a0))[:, None]
        u, v = self.axes
        return self.center + np.cos(a) * u + np.sin(a) * v

    def _rotation(self, s: FloatArray) -> FloatArray:
        return np.broadcast_to(self.orientation, (s.size, 3, 3)).copy()

    def _tangent(self, s: FloatArray) -> FloatArray:
        dp = self._dp_dt(self._t(s))
        return dp * (self._length / np.linalg.norm(dp, axis=-1))[:, None]


class WaypointsPath(CartesianPath):
    """Piecewise path through poses: straight segments, orientation slerped per segment.

    Args:
        poses: (K, 4, 4) with K >= 2; consecutive poses must differ.
        rotation_weight: metres per radian used to give ``s`` to rotate-in-place segments.
    """

    kind = "waypoints"

    poses: FloatArray
    breaks: FloatArray
    rotation_weight: float
    _d: FloatArray
    _w: FloatArray
    _length: float

    def __init__(self, poses: ArrayLike, rotation_weight: float = ROTATION_WEIGHT_M_PER_RAD):
        try:
            P = np.array(poses, dtype=float)
        except (TypeError, ValueError):
            fail_param("poses", f"expected a list of (4, 4) poses, got {poses!r}")
        if P.ndim != 3 or P.shape[1:] != (4, 4):
            fail_param("poses", f"expected a list of (4, 4) poses, got shape {P.shape}")
        if P.shape[0] < 2:
            fail_param("poses", f"need at least 2 poses, got {P.shape[0]}")
        rw = float(rotation_weight)
        if not math.isfinite(rw) or rw <= 0.0:
            raise InputError(f"rotation_weight: must be > 0, got {rotation_weight}")
        P = np.stack([pose_arg(T, f"poses[{i}]") for i, T in enumerate(P)])
        d = P[1:, :3, 3] - P[:-1, :3, 3]
        dist = np.linalg.norm(d, axis=-1)
        w = so3_log(np.swapaxes(P[:-1, :3, :3], -1, -2) @ P[1:, :3, :3])
        theta = np.asarray(rotation_distance(P[:-1, :3, :3], P[1:, :3, :3]))
        still = dist < ZERO_LENGTH_M
        for i in np.flatnonzero(still & (theta < 1e-12)):
            fail_param(
                f"poses[{i + 1}]", f"same pose as poses[{i}] (consecutive poses must differ)"
            )
        weight = np.where(still, rw * theta, dist)
        breaks = np.concatenate([[0.0], np.cumsum(weight)]) / weight.sum()
        breaks[-1] = 1.0
        d = np.where(still[:, None], 0.0, d)
        for arr in (P, breaks, d, w):
            arr.flags.writeable = False
        self._set("poses", P)
        self._set("breaks", breaks)
        self._set("rotation_weight", rw)
        self._set("_d", d)
        self._set("_w", w)
        self._set("_length", float(dist[~still].sum()))

    @property
    def length(self) -> float:
        """Length of the path of the tool position [m]."""
        return self._length

    def _locate(self, s: FloatArray) -> tuple[NDArray[np.intp], FloatArray]:
        i = np.clip(np.searchsorted(self.breaks, s, side="right") - 1, 0, len(self.breaks) - 2)
        lo, hi = self.breaks[i], self.breaks[i + 1]
        return i, np.clip((s - lo) / (hi - lo), 0.0, 1.0)

    def _position(self, s: FloatArray) -> FloatArray:
        i, u = self._locate(s)
        return self.poses[i, :3, 3] + u[:, None] * self._d[i]

    def _rotation(self, s: FloatArray) -> FloatArray:
        i, u = self._locate(s)
        return self.poses[i, :3, :3] @ so3_exp(u[:, None] * self._w[i])

    def _tangent(self, s: FloatArray) -> FloatArray:
        i, _ = self._locate(s)
        return self._d[i] / (self.breaks[i + 1] - self.breaks[i])[:, None]
