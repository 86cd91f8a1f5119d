"""Point-cloud files -> (N, 3) points [m]: PLY (trimesh), PCD, XYZ / CSV text and ``.npy``.

Every reader checks the point count (from the header, or the line count of a text file) against
`MAX_CLOUD_POINTS` *before* loading the points, and the file size against `MAX_CLOUD_BYTES`, so
a 50-million-point scan is refused in bounded memory with one line. Points are returned as read
(non-finite ones included: `planner.app.scene.pointcloud` drops and counts them).

Formats (chosen by the file's suffix, case-insensitive):

- ``.ply``: ASCII or binary (either byte order), read with trimesh; the ``vertex`` element's
  x, y, z (faces, if any, are ignored).
- ``.pcd``: the Point Cloud Library's format, ``DATA ascii`` or ``DATA binary`` (fields
  ``x y z`` of any size and type; ``binary_compressed`` is refused). Read here: a small reader
  (the maintained Python PCD readers need Open3D or PCL, heavy for one header and one array).
  ``VIEWPOINT`` is not applied: the scene's ``pose`` places the cloud.
- ``.xyz``, ``.txt``, ``.csv``: one point per line, x y z first (more columns are ignored),
  separated by spaces, tabs or commas; ``#`` starts a comment; one header line of names is
  skipped.
- ``.npy``: a NumPy array of shape (N, 3), any real dtype (no pickles).
"""

from __future__ import annotations

import io
import logging
import re
from pathlib import Path

import numpy as np

from planner.core.types import FloatArray
from planner.errors import InputError

log = logging.getLogger(__name__)

__all__ = ["CLOUD_SUFFIXES", "MAX_CLOUD_BYTES", "MAX_CLOUD_POINTS", "read_points"]

#: Most points a cloud file may hold (10 million: 240 MB as float64 while reading).
MAX_CLOUD_POINTS = 10_000_000
#: Largest accepted cloud file [bytes] (1 GiB).
MAX_CLOUD_BYTES = 1024**3
#: File suffixes read, by format.
CLOUD_SUFFIXES: dict[str, str] = {
    ".ply": "ply",
    ".pcd": "pcd",
    ".xyz": "text",
    ".txt": "text",
    ".csv": "text",
    ".npy": "npy",
}
_HEADER_MAX = 64 * 1024  # bytes of a PLY / PCD header read at most


def _too_many(path: Path, n: int) -> InputError:
    return InputError(
        f"point cloud {path.name} has {n:,} points, more than {MAX_CLOUD_POINTS:,} "
        "(downsample it first)"
    )


def read_points(path: Path) -> FloatArray:
    """The points (N, 3) [m, the file's frame] of a cloud file, as float64.

    Raises:
        InputError: unknown suffix, unreadable or oversized file, more than MAX_CLOUD_POINTS
            points, no points, or a malformed file (one line naming the file and the problem).
    """
    path = Path(path)
    kind = CLOUD_SUFFIXES.get(path.suffix.lower())
    if kind is None:
        raise InputError(
            f"point cloud {path.name}: unknown format {path.suffix or '(no suffix)'!r} "
            f"(expected one of: {', '.join(CLOUD_SUFFIXES)})"
        )
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise InputError(f"cannot read point cloud {path}: {exc.strerror or exc}") from None
    if size > MAX_CLOUD_BYTES:
        raise InputError(
            f"point cloud {path.name} is {size:,} bytes, more than {MAX_CLOUD_BYTES:,}"
        )
    if size == 0:
        raise InputError(f"point cloud {path.name} is empty")
    try:
        pts = {"ply": _read_ply, "pcd": _read_pcd, "text": _read_text, "npy": _read_npy}[kind](path)
    except OSError as exc:
        raise InputError(f"cannot read point cloud {path}: {exc.strerror or exc}") from None
    if pts.shape[0] == 0:
        raise InputError(f"point cloud {path.name} has no points")
    log.debug("point cloud %s: %d points", path.name, pts.shape[0])
    return pts


def _header(path: Path, end: bytes) -> tuple[list[str], int]:
    """The header lines of a PLY / PCD file up to and including the line starting with `end`,
    and the byte offset of the data after it."""
    with path.open("rb") as fh:
        head = fh.read(_HEADER_MAX)
    lines, at = [], 0
    while True:
        nl = head.find(b"\n", at)
        if nl < 0:
            raise InputError(f"point cloud {path.name}: no complete header (no {end.decode()!r})")
        raw = head[at:nl]
        at = nl + 1
        try:
            line = raw.decode("ascii").strip()
        except UnicodeDecodeError:
            raise InputError(f"point cloud {path.name}: the header is not text") from None
        lines.append(line)
        if line.split(" ", 1)[0].upper() == end.decode().upper():
            return lines, at


def _read_ply(path: Path) -> FloatArray:
    with path.open("rb") as fh:
        magic = fh.read(4)
    if magic[:3] != b"ply":
        raise InputError(f"point cloud {path.name}: not a PLY file (no 'ply' magic)")
    lines, _ = _header(path, b"end_header")
    n = None
    for line in lines:
        m = re.match(r"element\s+vertex\s+(\d+)", line)
        if m:
            n = int(m.group(1))
    if n is None:
        raise InputError(f"point cloud {path.name}: the PLY header has no 'element vertex'")
    if n > MAX_CLOUD_POINTS:
        raise _too_many(path, n)
    import trimesh

    try:
        obj = trimesh.load(str(path), file_type="ply", process=False)
    except Exception as exc:  # trimesh raises many exception types for broken files
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError(f"point cloud {path.name}: cannot read the PLY data: {msg}") from None
    v = np.asarray(getattr(obj, "vertices", np.zeros((0, 3))), dtype=float)
    if v.ndim != 2 or v.shape[1] != 3:
        raise InputError(f"point cloud {path.name}: the PLY vertices are not x, y, z")
    _check_count(path, n, v, "vertices")
    return v


_PCD_TYPES = {(t, s): f"{t.lower()}{s}" for t in "FIU" for s in (1, 2, 4, 8) if t != "F" or s > 2}


def _read_pcd(path: Path) -> FloatArray:
    lines, offset = _header(path, b"DATA")
    head: dict[str, list[str]] = {}
    for line in lines:
        if not line or line.startswith("#"):
            continue
        key, *vals = line.split()
        head[key.upper()] = vals
    name = path.name
    fields = head.get("FIELDS")
    if not fields or not all(a in fields for a in "xyz"):
        raise InputError(f"point cloud {name}: the PCD header has no FIELDS x y z")
    k = len(fields)
    try:
        sizes = [int(s) for s in head.get("SIZE", [])]
        types = [t.upper() for t in head.get("TYPE", [])]
        counts = [int(c) for c in head.get("COUNT", ["1"] * k)]
        n = int(head["POINTS"][0]) if "POINTS" in head else (
            int(head["WIDTH"][0]) * int(head.get("HEIGHT", ["1"])[0])
        )  # fmt: skip
    except (ValueError, KeyError, IndexError):
        raise InputError(f"point cloud {name}: malformed PCD header") from None
    if not (len(sizes) == len(types) == len(counts) == k) or n < 0:
        raise InputError(f"point cloud {name}: the PCD header's FIELDS/SIZE/TYPE/COUNT disagree")
    if n > MAX_CLOUD_POINTS:
        raise _too_many(path, n)
    data = head["DATA"][0].lower() if head.get("DATA") else ""
    cols: dict[str, int] = {}  # column of x, y, z in a text row
    names: dict[str, str] = {}  # record field of x, y, z in a binary row
    dtypes: list[tuple[str, str] | tuple[str, str, tuple[int]]] = []
    at = 0
    for j, (f, s, t, c) in enumerate(zip(fields, sizes, types, counts, strict=True)):
        code = _PCD_TYPES.get((t, s))
        if code is None or c < 1:
            raise InputError(f"point cloud {name}: unsupported PCD field {f} (TYPE {t} SIZE {s})")
        if f in ("x", "y", "z") and f not in cols:
            cols[f], names[f] = at, f"f{j}"
        dtypes.append((f"f{j}", "<" + code, (c,)) if c > 1 else (f"f{j}", "<" + code))
        at += c
    if data == "ascii":
        pts = _load_text(path, offset, n, [cols["x"], cols["y"], cols["z"]], header=False)
    elif data == "binary":
        dt = np.dtype(dtypes)
        need = offset + n * dt.itemsize
        if path.stat().st_size < need:
            raise InputError(
                f"point cloud {name}: the PCD data is truncated ({n:,} points announced)"
            )
        rec = np.fromfile(path, dtype=dt, count=n, offset=offset)
        pts = np.stack([rec[names[a]].astype(float) for a in "xyz"], axis=1)
    elif data == "binary_compressed":
        raise InputError(
            f"point cloud {name}: PCD 'DATA binary_compressed' is not supported (save it as "
            "binary or ascii)"
        )
    else:
        raise InputError(f"point cloud {name}: unknown PCD DATA {data!r}")
    _check_count(path, n, pts, "points")
    return pts


def _check_count(path: Path, n: int, pts: FloatArray, what: str) -> None:
    """Refuse data holding another number of rows than the header's `n`."""
    if pts.shape[0] != n:
        raise InputError(
            f"point cloud {path.name}: the header announces {n:,} {what}, the data holds "
            f"{pts.shape[0]:,}"
        )


def _count_lines(path: Path, offset: int = 0) -> int:
    n, last = 0, b"\n"
    with path.open("rb") as fh:
        fh.seek(offset)
        while chunk := fh.read(1 << 20):
            n += chunk.count(b"\n")
            last = chunk[-1:]
    return n + (last != b"\n")


def _load_text(path: Path, offset: int, n_max: int, cols: list[int], header: bool) -> FloatArray:
    """Rows of a text file from byte `offset`, the columns `cols`, as (N, 3) floats; with
    `header`, a first row that is not numbers is skipped. Commas or whitespace separate."""
    first, skip = "", 0
    with path.open("rb") as fh:
        fh.seek(offset)
        for raw in fh:
            try:
                line = raw.decode("utf-8").split("#", 1)[0].strip()
            except UnicodeDecodeError:
                raise InputError(f"point cloud {path.name}: the data is not text") from None
            skip += 1
            if line:
                first = line
                break
    delim = "," if "," in first else None
    if header and first:
        try:
            [float(v) for v in re.split(r"[,\s]+", first)[:3]]
            skip -= 1
        except ValueError:
            pass  # a header of names: skipped
    else:
        skip -= 1
    with path.open("rb") as fh:
        fh.seek(offset)
        text = io.TextIOWrapper(fh, encoding="utf-8")
        try:
            out = np.loadtxt(
                text, delimiter=delim, comments="#", usecols=cols, skiprows=max(skip, 0),
                ndmin=2, max_rows=n_max + 1, dtype=float,
            )  # fmt: skip
        except UnicodeDecodeError:
            raise InputError(f"point cloud {path.name}: the data is not text") from None
        except (ValueError, IndexError) as exc:
            msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise InputError(f"point cloud {path.name}: not x y z numbers: {msg}") from None
    if out.shape[0] > n_max:
        raise _too_many(path, out.shape[0])
    return out.reshape(-1, 3)


def _read_text(path: Path) -> FloatArray:
    n = _count_lines(path)
    if n > MAX_CLOUD_POINTS + 1:  # one header line allowed
        raise _too_many(path, n)
    return _load_text(path, 0, MAX_CLOUD_POINTS, [0, 1, 2], header=True)


def _read_npy(path: Path) -> FloatArray:
    name = path.name
    try:
        with path.open("rb") as fh:
            version = np.lib.format.read_magic(fh)
            if version == (1, 0):
                shape, _, dtype = np.lib.format.read_array_header_1_0(fh)
            else:
                shape, _, dtype = np.lib.format.read_array_header_2_0(fh)
    except (ValueError, SyntaxError, TypeError) as exc:
        msg = str(exc).splitlines()[0] if str(exc) else "unreadable"
        raise InputError(f"point cloud {name}: not a NumPy array file: {msg}") from None
    if len(shape) != 2 or shape[1] != 3:
        raise InputError(f"point cloud {name}: expected an (N, 3) array, got shape {shape}")
    if shape[0] > MAX_CLOUD_POINTS:
        raise _too_many(path, shape[0])
    if dtype.kind not in "fiu":
        raise InputError(f"point cloud {name}: expected real numbers, got dtype {dtype}")
    try:
        arr = np.load(path, allow_pickle=False)
    except ValueError as exc:
        msg = str(exc).splitlines()[0] if str(exc) else "unreadable"
        raise InputError(f"point cloud {name}: cannot read the array: {msg}") from None
    return np.asarray(arr, dtype=float).reshape(-1, 3)
