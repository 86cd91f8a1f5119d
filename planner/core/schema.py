"""Validators of YAML-like values (mappings, numbers, vectors, poses) with dotted-field errors.

Every failure is a :class:`~planner.errors.SceneError` whose ``field`` is the dotted path of the
offending value (``obstacles[2].radius``, ``task.path.axes[1]``) and whose message says what was
expected. Numbers must be finite ints or floats (booleans are not numbers). A POSE is
``{xyz: [3], rpy: [3]}`` or ``{xyz: [3], quat: [x, y, z, w]}``: ``xyz`` defaults to zeros,
``rpy`` together with ``quat`` is an error, a quaternion is normalised (zero norm is an error).
Positions and lengths are bounded by :data:`MAX_COORDINATE_M` (beyond it, double precision no
longer resolves the tolerances the planner checks, 1e-4 m to 1e-9 m).
"""

from __future__ import annotations

import math
import reprlib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from planner.core.poses import make_pose, quat_to_matrix, rpy_to_matrix
from planner.core.types import FloatArray
from planner.errors import InputError, SceneError

__all__ = [
    "as_bool",
    "as_integer",
    "as_list",
    "as_mapping",
    "as_number",
    "as_string",
    "as_vector",
    "check_keys",
    "count_items",
    "fail",
    "MAX_COORDINATE_M",
    "identity_pose",
    "join_field",
    "parse_pose",
    "parse_rotation",
    "resolve_file",
    "show_value",
]

#: Largest accepted coordinate or length [m] of a position, size or path parameter (10 km).
MAX_COORDINATE_M = 1e4

# Bounded rendering: a value may be a huge or deeply shared structure (YAML aliases).
_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxlist, _REPR.maxtuple, _REPR.maxdict = 3, 8, 8, 4
_REPR.maxstring, _REPR.maxother, _REPR.maxlong = 50, 50, 40


def show_value(value: Any) -> str:
    """Short YAML-flavoured rendering of a value for error messages (bounded work)."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, Mapping):
        text = "a mapping"
    elif isinstance(value, (list, tuple)):
        text = _REPR.repr(list(value[:9]))
    else:
        text = _REPR.repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def count_items(n: int) -> str:
    """ "1 item" / "N items"."""
    return f"{n} item" if n == 1 else f"{n} items"


def fail(field_: str, message: str) -> NoReturn:
    """Raise a SceneError naming the dotted field."""
    raise SceneError(message, field=field_)


def join_field(field_: str, key: str) -> str:
    """Dotted path of ``key`` under ``field_`` (just ``key`` at the top level)."""
    return f"{field_}.{key}" if field_ else key


def as_mapping(value: Any, field_: str) -> Mapping[str, Any]:
    """The value if it is a mapping, else a SceneError."""
    if not isinstance(value, Mapping):
        fail(field_, f"expected a mapping, got {show_value(value)}")
    return value


def check_keys(
    data: Mapping[Any, Any], field_: str, allowed: Sequence[str], required: Sequence[str] = ()
) -> None:
    """SceneError for a key not in ``allowed`` or a ``required`` key missing (or null)."""
    for key in data:
        if key not in allowed:
            fail(
                join_field(field_, str(key)), f"unknown key (expected one of: {', '.join(allowed)})"
            )
    for key in required:
        if data.get(key) is None:
            fail(join_field(field_, key), "required key is missing")


def as_number(
    value: Any,
    field_: str,
    *,
    gt: float | None = None,
    ge: float | None = None,
    le: float | None = None,
) -> float:
    """A finite number (not a bool) as float, optionally bounded (``gt``, ``ge``, ``le``)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(
        value, (int, float, np.integer, np.floating)
    ):
        fail(field_, f"expected a number, got {show_value(value)}{_number_hint(value)}")
    try:
        x = float(value)
    except OverflowError:  # an integer beyond the float range (YAML allows 100 digits)
        fail(field_, f"must be finite, got an integer of {len(str(abs(int(value))))} digits")
    if not math.isfinite(x):
        fail(field_, f"must be finite, got {x}")
    if gt is not None and not x > gt:
        fail(field_, f"must be > {gt:g}, got {x:g}")
    if ge is not None and not x >= ge:
        fail(field_, f"must be >= {ge:g}, got {x:g}")
    if le is not None and not x <= le:
        fail(field_, f"must be <= {le:g}, got {x:g}")
    return x


def _number_hint(value: Any) -> str:
    """Why a text that looks like a number is text in a scene ("" if it does not)."""
    if not isinstance(value, str):
        return ""
    if any(c in value for c in ":_") or value in ("yes", "no"):
        return " (YAML 1.1 forms such as 1:30, 1_000 or yes are text in a scene)"
    if value.lstrip("+-")[:1] == "0" and value.lstrip("+-")[1:2].isdigit():
        return " (a leading zero is refused: YAML 1.1 reads 010 as 8, YAML 1.2 as 10)"
    return ""


def as_integer(value: Any, field_: str, *, ge: int | None = None, le: int | None = None) -> int:
    """An integer (not a bool), optionally ``>= ge`` and ``<= le``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        fail(field_, f"expected an integer, got {show_value(value)}{_number_hint(value)}")
    n = int(value)
    if ge is not None and n < ge:
        fail(field_, f"must be >= {ge}, got {show_value(n)}")
    if le is not None and n > le:
        fail(field_, f"must be <= {le}, got {show_value(n)}")
    return n


def as_bool(value: Any, field_: str) -> bool:
    """A YAML boolean."""
    if not isinstance(value, (bool, np.bool_)):
        hint = ""
        if isinstance(value, str) and value.lower() in ("yes", "no", "on", "off", "y", "n"):
            hint = " (YAML 1.2: write true or false)"
        fail(field_, f"expected true or false, got {show_value(value)}{hint}")
    return bool(value)


def as_string(value: Any, field_: str) -> str:
    """A non-empty string."""
    if not isinstance(value, str) or not value.strip():
        fail(field_, f"expected a non-empty string, got {show_value(value)}")
    try:
        value.encode("utf-8")
    except UnicodeEncodeError:
        fail(field_, f"not valid Unicode text (a lone surrogate), got {show_value(value)}")
    return value


def as_list(value: Any, field_: str, what: str) -> Sequence[Any]:
    """A list (or tuple, or numpy array) of ``what``."""
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, (list, tuple)):
        fail(field_, f"expected a list of {what}, got {show_value(value)}")
    return value


def as_vector(value: Any, field_: str, n: int, **bounds: float) -> FloatArray:
    """A read-only (n,) float array of finite numbers, each bounded like :func:`as_number`."""
    items = as_list(value, field_, f"{n} numbers")
    if len(items) != n:
        fail(field_, f"expected a list of {n} numbers, got {count_items(len(items))}")
    v = np.array([as_number(x, f"{field_}[{i}]", **bounds) for i, x in enumerate(items)])
    v.flags.writeable = False
    return v


def _rotation_entries(data: Mapping[str, Any], field_: str) -> FloatArray:
    rpy, quat = data.get("rpy"), data.get("quat")
    if rpy is not None and quat is not None:
        fail(field_, "give either rpy or quat, not both")
    if rpy is not None:
        return rpy_to_matrix(as_vector(rpy, join_field(field_, "rpy"), 3))
    if quat is not None:
        q = as_vector(quat, join_field(field_, "quat"), 4)
        big = float(np.max(np.abs(q)))
        try:  # scaled by its largest entry first: no overflow (1e308) or underflow (1e-200)
            return quat_to_matrix(q / big if big > 0.0 else q)
        except InputError:
            fail(join_field(field_, "quat"), f"quaternion has zero norm, got {q.tolist()}")
    return np.eye(3)


def parse_pose(value: Any, field_: str) -> FloatArray:
    """POSE ``{xyz: [3], rpy: [3]}`` or ``{xyz: [3], quat: [x, y, z, w]}`` -> read-only (4, 4).

    Raises:
        SceneError: naming ``field_`` (or a sub-field) and the problem.
    """
    data = as_mapping(value, field_)
    check_keys(data, field_, ("xyz", "rpy", "quat"))
    xyz = data.get("xyz")
    lim = MAX_COORDINATE_M
    p = (
        np.zeros(3)
        if xyz is None
        else as_vector(xyz, join_field(field_, "xyz"), 3, ge=-lim, le=lim)
    )
    T = make_pose(p, _rotation_entries(data, field_))
    T.flags.writeable = False
    return T


def parse_rotation(value: Any, field_: str) -> FloatArray:
    """ROT ``{rpy: [3]}`` or ``{quat: [x, y, z, w]}`` -> read-only (3, 3) rotation matrix."""
    data = as_mapping(value, field_)
    check_keys(data, field_, ("rpy", "quat"))
    R = np.array(_rotation_entries(data, field_))
    R.flags.writeable = False
    return R


def identity_pose() -> FloatArray:
    """A read-only (4, 4) identity pose."""
    T = np.eye(4)
    T.flags.writeable = False
    return T


def resolve_file(value: Any, field_: str, base_dir: Path) -> Path:
    """An existing file named by the value, relative to ``base_dir`` unless absolute."""
    name = as_string(value, field_)
    path = Path(name).expanduser()
    if not path.is_absolute():
        path = base_dir / path
    path = path.resolve()
    if not path.is_file():
        fail(field_, f"file not found: {path}")
    return path
