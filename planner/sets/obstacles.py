"""Obstacle specifications: plain data read from scenes, turned into coal shapes on demand."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from planner.core.types import FloatArray
from planner.errors import InputError, SceneError

if TYPE_CHECKING:
    import coal

#: Obstacle types a scene may use.
OBSTACLE_TYPES: tuple[str, ...] = ("box", "cylinder", "sphere", "capsule", "mesh", "pointcloud")

#: Smallest accepted extent [m] of a mesh once scaled, and largest |coordinate| [m] of a vertex.
MESH_MIN_EXTENT_M, MESH_MAX_COORDINATE_M = 1e-6, 1e4
#: Largest accepted mesh file [bytes].
MESH_MAX_BYTES = 256 * 1024 * 1024
#: Most separate pieces (connected components) of one mesh: each becomes its own collision
#: object, checked like an obstacle (200,000 loose triangles took more than 400 s and 2.4 GB).
MESH_MAX_PIECES = 1_000


def _identity_pose() -> FloatArray:
    T = np.eye(4)
    T.flags.writeable = False
    return T


def load_mesh(path: Path, scale: Sequence[float]) -> tuple[FloatArray, NDArray[np.int64]]:
    """Vertices (V, 3) [m, scaled, local frame] and triangles (F, 3) of a mesh file (read-only).

    Triangles of zero area are dropped (see the comment in the code).

    Raises:
        InputError: the file cannot be read or is larger than MESH_MAX_BYTES, has no
            triangles, non-finite coordinates, is smaller than MESH_MIN_EXTENT_M across or
            reaches beyond MESH_MAX_COORDINATE_M once scaled, has no triangle of nonzero area,
            or more than MESH_MAX_PIECES separate pieces.
    """
    import trimesh

    try:
        size = Path(path).stat().st_size
    except OSError as exc:
        raise InputError(f"cannot read mesh {path}: {exc.strerror or exc}") from None
    if size > MESH_MAX_BYTES:
        raise InputError(f"mesh {path} is {size:,} bytes, more than {MESH_MAX_BYTES:,}")
    try:
        mesh = trimesh.load(str(path), force="mesh")
    except ImportError as exc:  # a format whose reader needs an optional package (.3mf)
        import re

        named = exc.name or next(iter(re.findall(r"No module named '([^'.]+)", str(exc))), None)
        what = f"the Python package {named}" if named else "a Python package that is missing"
        raise InputError(
            f"cannot load mesh {path}: reading {Path(path).suffix or 'this'} files needs {what}"
        ) from None
    except Exception as exc:  # trimesh raises many exception types for unreadable files
        raise InputError(
            f"cannot load mesh {path}: {str(exc).splitlines()[0] if str(exc) else exc!r}"
        ) from None
    vertices = np.asarray(getattr(mesh, "vertices", np.zeros((0, 3))), dtype=float)
    faces = np.asarray(getattr(mesh, "faces", np.zeros((0, 3))), dtype=np.int64)
    if faces.ndim != 2 or faces.shape[0] == 0 or faces.shape[1] != 3:
        raise InputError(f"mesh {path} has no triangles")
    if vertices.ndim != 2 or vertices.shape[1] != 3 or not np.all(np.isfinite(vertices)):
        raise InputError(f"mesh {path} has non-finite vertex coordinates")
    if np.any(faces < 0) or np.any(faces >= len(vertices)):
        raise InputError(f"mesh {path} has triangles naming missing vertices")
    with np.errstate(all="ignore"):
        vertices = vertices * np.asarray(scale, dtype=float)
    used = vertices[np.unique(faces)]
    extent = float(np.max(np.ptp(used, axis=0)))
    if not np.all(np.abs(used) <= MESH_MAX_COORDINATE_M):
        raise InputError(
            f"mesh {path} reaches {float(np.max(np.abs(used))):.3g} m from its origin once scaled "
            f"(at most {MESH_MAX_COORDINATE_M:g} m)"
        )
    if not extent >= MESH_MIN_EXTENT_M:
        raise InputError(
            f"mesh {path} is degenerate: {extent:.3g} m across once scaled (at least "
            f"{MESH_MIN_EXTENT_M:g} m)"
        )
    # coal reports a collision with anything near a BVH holding a zero-area triangle (even one
    # among good ones), so such triangles (no surface: nothing is lost) are dropped.
    tri = vertices[faces]
    twice_area = np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    keep = twice_area > 1e-12 * extent * extent
    if not np.any(keep):
        raise InputError(f"mesh {path} is degenerate: every triangle has zero area")
    faces = np.ascontiguousarray(faces[keep])
    pieces = mesh_pieces(vertices, faces)
    if pieces > MESH_MAX_PIECES:
        raise InputError(
            f"mesh {path} has {pieces:,} separate pieces (at most {MESH_MAX_PIECES:,}: each is "
            "checked as an obstacle)"
        )
    vertices.flags.writeable = False
    faces.flags.writeable = False
    return vertices, faces


def mesh_pieces(vertices: FloatArray, faces: NDArray[np.int64]) -> int:
    """How many pieces `sets.collision.world.obstacle_parts` splits a mesh into (its connected
    components: triangles sharing an edge once duplicate vertices are merged)."""
    import trimesh

    mesh = trimesh.Trimesh(np.asarray(vertices, float), np.asarray(faces, np.int64), process=True)
    nodes = np.arange(len(mesh.faces))
    return len(trimesh.graph.connected_components(mesh.face_adjacency, nodes=nodes, min_len=1))


@dataclass(frozen=True, eq=False)
class Obstacle:
    """A static obstacle.

    Attributes:
        name: unique name.
        type: ``box``, ``cylinder``, ``sphere``, ``capsule``, ``mesh`` or ``pointcloud``.
        pose: placement of the shape's local frame in the world (4, 4).
        size: box full side lengths [m].
        radius: cylinder / sphere / capsule radius [m].
        length: cylinder / capsule length along local z [m] (capsule: cylindrical part).
        file: mesh file (absolute).
        scale: mesh scale per local axis.
        vertices: mesh vertices after scaling, local frame [m], (V, 3) (loaded when parsing).
        faces: mesh triangles as vertex indices, (F, 3).
        file: also the point-cloud file (absolute).
        resolution: point-cloud voxel side [m].
        points: point-cloud voxel centres, local frame [m], (M, 3) (`planner.sets.collision.
            cloud`: every point of the file lies within resolution * sqrt(3) / 2 of one).
        cloud_counts: point cloud: (points in the file, non-finite points dropped).
    """

    name: str
    type: str
    pose: FloatArray = field(default_factory=_identity_pose)
    size: tuple[float, float, float] | None = None
    radius: float | None = None
    length: float | None = None
    file: Path | None = None
    scale: tuple[float, float, float] | None = None
    vertices: FloatArray | None = field(default=None, repr=False)
    faces: NDArray[np.int64] | None = field(default=None, repr=False)
    resolution: float | None = None
    points: FloatArray | None = field(default=None, repr=False)
    cloud_counts: tuple[int, int] | None = None

    @property
    def placement(self) -> FloatArray:
        """World pose of the shape's local frame (4, 4)."""
        return self.pose

    def coal_transform(self) -> coal.Transform3s:
        """:attr:`placement` as a ``coal.Transform3s``."""
        import coal

        return coal.Transform3s(np.array(self.pose[:3, :3]), np.array(self.pose[:3, 3]))

    def geometry(self) -> coal.CollisionGeometry:
        """A new coal collision geometry in the obstacle's local frame.

        Raises:
            SceneError: the obstacle's fields do not fit its type (only for hand-built objects;
                parsed scenes are validated).
        """
        import coal

        t = self.type
        if t == "box" and self.size is not None:
            return coal.Box(*map(float, self.size))
        if t == "sphere" and self.radius is not None:
            return coal.Sphere(float(self.radius))
        if t in ("cylinder", "capsule") and self.radius is not None and self.length is not None:
            cls = coal.Cylinder if t == "cylinder" else coal.Capsule
            return cls(float(self.radius), float(self.length))
        if t == "mesh":
            vertices, faces = self.vertices, self.faces
            if vertices is None or faces is None:
                if self.file is None:
                    raise SceneError("mesh obstacle without file or vertices", field=self.name)
                try:
                    vertices, faces = load_mesh(self.file, self.scale or (1.0, 1.0, 1.0))
                except InputError as exc:
                    raise SceneError(str(exc), field=self.name) from None
            model = coal.BVHModelOBBRSS()
            model.beginModel(len(faces), len(vertices))
            model.addVertices(np.ascontiguousarray(vertices, dtype=float))
            model.addTriangles(np.ascontiguousarray(faces, dtype=np.int64))
            model.endModel()
            return model
        if t == "pointcloud" and self.points is not None and self.resolution is not None:
            return coal.makeOctree(np.ascontiguousarray(self.points, float), self.resolution)
        raise SceneError(f"obstacle of type {t!r} lacks the fields it needs", field=self.name)
