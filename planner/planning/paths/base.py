"""Base of the Cartesian tool paths T(s), s in [0, 1]: the abstract path and argument checks."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar, NoReturn

import numpy as np
from numpy.typing import ArrayLike

from planner.core.poses import make_pose, project_to_so3
from planner.core.schema import MAX_COORDINATE_M
from planner.core.types import FloatArray
from planner.errors import InputError

__all__ = [
    "MAX_ANGLE",
    "MAX_ANGLE_SPAN",
    "ROTATION_WEIGHT_M_PER_RAD",
    "ZERO_LENGTH_M",
    "CartesianPath",
    "PathInputError",
    "angles_arg",
    "check_s",
    "bounded_arg",
    "fail_param",
    "pose_arg",
    "rotation_arg",
    "vector_arg",
]

#: Metres of equivalent travel per radian of rotation, used to allocate ``s`` to waypoint
#: segments that rotate without moving (0.1 m/rad: turning in place by 1 rad takes as much
#: of ``s`` as moving 10 cm).
ROTATION_WEIGHT_M_PER_RAD = 0.1

#: Segments shorter than this [m] count as zero-length (pure rotations).
ZERO_LENGTH_M = 1e-9

#: Largest span |a1 - a0| [rad] of circle and ellipse angles (two turns: the ellipse's
#: arc-length table keeps its stated accuracy) and largest |angle| [rad].
MAX_ANGLE_SPAN, MAX_ANGLE = 4 * np.pi, 1e3

#: Slack allowed on ``s`` outside [0, 1] before it is an error (values are clipped).
_S_SLACK = 1e-9


class PathInputError(InputError):
    """Invalid path parameter.

    Attributes:
        key: the offending parameter by its scene-YAML name, e.g. ``axes`` or ``poses[3]``.
        detail: the message without the key.
    """

    def __init__(self, message: str, key: str = ""):
        super().__init__(f"{key}: {message}" if key else message)
        self.key = key
        self.detail = message


def fail_param(key: str, message: str) -> NoReturn:
    """Raise a PathInputError naming the parameter ``key``."""
    raise PathInputError(message, key)


def vector_arg(x: ArrayLike, key: str, n: int = 3) -> FloatArray:
    """A read-only (n,) finite float vector, else a PathInputError naming ``key``."""
    try:
        v = np.array(x, dtype=float)
    except (TypeError, ValueError):
        fail_param(key, f"expected {n} numbers, got {x!r}")
    if v.shape != (n,):
        fail_param(key, f"expected {n} numbers, got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        fail_param(key, f"must be finite, got {v.tolist()}")
    v.flags.writeable = False
    return v


def bounded_arg(v: FloatArray, key: str, limit: float = MAX_COORDINATE_M) -> FloatArray:
    """``v`` itself if every entry is within ``[-limit, limit]``, else a PathInputError."""
    if not np.all(np.abs(v) <= limit):
        fail_param(key, f"must be within +-{limit:g}, got {v.tolist()}")
    return v


def rotation_arg(R: ArrayLike | None, key: str) -> FloatArray:
    """A read-only rotation matrix (projected onto SO(3)); None for the identity."""
    if R is None:
        out = np.eye(3)
    else:
        try:
            out = project_to_so3(R)
        except InputError as exc:
            fail_param(key, str(exc))
        if out.shape != (3, 3):
            fail_param(key, f"expected a (3, 3) rotation, got shape {out.shape}")
    out.flags.writeable = False
    return out


def pose_arg(T: ArrayLike, key: str) -> FloatArray:
    """A read-only (4, 4) pose with its rotation projected onto SO(3)."""
    try:
        M = np.array(T, dtype=float)
    except (TypeError, ValueError):
        fail_param(key, f"expected a (4, 4) pose, got {T!r}")
    if M.shape != (4, 4):
        fail_param(key, f"expected a (4, 4) pose, got shape {M.shape}")
    if not np.all(np.isfinite(M)):
        fail_param(key, "pose contains non-finite values")
    if not np.allclose(M[3], [0.0, 0.0, 0.0, 1.0], atol=1e-9):
        fail_param(key, f"last row of a pose must be [0, 0, 0, 1], got {M[3].tolist()}")
    if not np.all(np.abs(M[:3, 3]) <= MAX_COORDINATE_M):
        fail_param(
            key, f"position must be within +-{MAX_COORDINATE_M:g} m, got {M[:3, 3].tolist()}"
        )
    out = make_pose(M[:3, 3], rotation_arg(M[:3, :3], key))
    out.flags.writeable = False
    return out


def angles_arg(angles: ArrayLike, key: str = "angles") -> tuple[float, float]:
    """``(a0, a1)`` [rad] with ``a0 != a1``."""
    a = vector_arg(angles, key, 2)
    if a[0] == a[1]:
        fail_param(key, f"start and end angle must differ, got {a[0]} twice")
    bounded_arg(a, key, MAX_ANGLE)
    if not abs(a[1] - a[0]) <= MAX_ANGLE_SPAN:
        fail_param(key, f"must span at most 4 pi (two turns), got {abs(a[1] - a[0]):g} rad")
    return float(a[0]), float(a[1])


def check_s(s: ArrayLike) -> tuple[FloatArray, tuple[int, ...]]:
    """Validate path parameters; return them flattened and clipped to [0, 1], and their shape."""
    try:
        arr = np.asarray(s, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"s: expected numbers in [0, 1], got {s!r}") from exc
    if not np.all(np.isfinite(arr)):
        raise InputError("s: path parameter must be finite")
    if arr.size and (arr.min() < -_S_SLACK or arr.max() > 1.0 + _S_SLACK):
        raise InputError(
            f"s: path parameter must be in [0, 1], got range [{arr.min():.6g}, {arr.max():.6g}]"
        )
    return np.clip(arr.ravel(), 0.0, 1.0), arr.shape


class CartesianPath(ABC):
    """A tool path ``T(s)`` for ``s`` in [0, 1], in the world frame of the scene. Immutable."""

    kind: ClassVar[str] = ""

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError(f"{type(self).__name__} is immutable")

    def _set(self, name: str, value: object) -> None:
        object.__setattr__(self, name, value)

    @property
    @abstractmethod
    def length(self) -> float:
        """Length of the path of the tool position [m]."""

    @abstractmethod
    def _position(self, s: FloatArray) -> FloatArray:
        """Positions for validated 1-D ``s`` -> (N, 3)."""

    @abstractmethod
    def _rotation(self, s: FloatArray) -> FloatArray:
        """Rotations for validated 1-D ``s`` -> (N, 3, 3)."""

    @abstractmethod
    def _tangent(self, s: FloatArray) -> FloatArray:
        """dp/ds for validated 1-D ``s`` -> (N, 3)."""

    def position(self, s: ArrayLike) -> FloatArray:
        """Tool position [m]: (3,) for scalar ``s``, ``s.shape + (3,)`` for arrays."""
        flat, shape = check_s(s)
        return self._position(flat).reshape((*shape, 3))

    def rotation(self, s: ArrayLike) -> FloatArray:
        """Tool orientation: (3, 3) for scalar ``s``, ``s.shape + (3, 3)`` for arrays."""
        flat, shape = check_s(s)
        return self._rotation(flat).reshape((*shape, 3, 3))

    def pose(self, s: ArrayLike) -> FloatArray:
        """Tool pose: (4, 4) for scalar ``s``, ``s.shape + (4, 4)`` for arrays."""
        flat, shape = check_s(s)
        return make_pose(self._position(flat), self._rotation(flat)).reshape((*shape, 4, 4))

    def tangent(self, s: ArrayLike) -> FloatArray:
        """Derivative of the position dp/ds [m per unit s], shaped like :meth:`position`.

        At a waypoint the tangent of the segment that starts there is returned (the last
        segment's at ``s = 1``).
        """
        flat, shape = check_s(s)
        return self._tangent(flat).reshape((*shape, 3))

    @property
    def start_pose(self) -> FloatArray:
        """Pose at ``s = 0``."""
        return self.pose(0.0)

    @property
    def end_pose(self) -> FloatArray:
        """Pose at ``s = 1``."""
        return self.pose(1.0)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(length={self.length:.6g} m)"
