"""Shared oracles of the collision tests: an independent brute-force classifier, scenes."""

from __future__ import annotations

import math
from functools import cache
from pathlib import Path
from typing import Any

import coal
import numpy as np
import pinocchio as pin
import pytest
import trimesh

from planner.app.scene import Scene, load_scene
from planner.core.intervals import IntervalSet
from planner.core.poses import pose_from_xyz_rpy
from planner.robot.model import Robot, packaged_urdf
from planner.sets.collision import CollisionModel

REPO = Path(__file__).resolve().parents[3]
SCENES = REPO / "configs" / "scenes"
SHIPPED = ("default", "tabletop", "paper_fig27", "shelf", "mesh_bin")
DRAKE_URDF = REPO / "tests" / "data" / "drake_iiwa14.urdf"
GRID = np.arange(-math.pi, math.pi, 1e-3)
#: Poses per scene of the full-grid brute-force comparison (x 8 GC each).
N_FULL_POSES = 6


def make_bin_mesh(size: tuple[float, float, float] = (0.40, 0.34, 0.30), wall: float = 0.015):
    """The shipped configs/scenes/meshes/bin.stl: an open-top bin of five boxes (floor, 4 walls),
    origin at the centre of the floor's underside."""
    lx, ly, lz = size
    parts = [
        ((lx, ly, wall), (0, 0, wall / 2)),
        ((wall, ly, lz), (lx / 2 - wall / 2, 0, lz / 2)),
        ((wall, ly, lz), (-lx / 2 + wall / 2, 0, lz / 2)),
        ((lx - 2 * wall, wall, lz), (0, ly / 2 - wall / 2, lz / 2)),
        ((lx - 2 * wall, wall, lz), (0, -ly / 2 + wall / 2, lz / 2)),
    ]
    boxes = []
    for ext, c in parts:
        b = trimesh.creation.box(extents=ext)
        b.apply_translation(c)
        boxes.append(b)
    return trimesh.util.concatenate(boxes)


def T_at(x: float, y: float, z: float, rpy: tuple[float, float, float] = (0, 0, 0)) -> np.ndarray:
    return pose_from_xyz_rpy([x, y, z], list(rpy))


@cache
def scene_and_model(name: str) -> tuple[Scene, CollisionModel]:
    sc = load_scene(SCENES / f"{name}.yaml")
    return sc, CollisionModel.from_scene(sc)


def variant_urdf(tmp_path: Path, old: str, new: str, name: str = "variant.urdf") -> Path:
    text = packaged_urdf().read_text()
    assert old in text
    path = tmp_path / name
    path.write_text(text.replace(old, new, 1))
    return path


def boundaries(S: IntervalSet) -> np.ndarray:
    return np.array(sorted(v for piece in S.intervals for v in piece))


def near_any(x: np.ndarray, pts: np.ndarray, dist: float) -> np.ndarray:
    """Whether each x lies within dist of one of the (sorted) points."""
    if pts.size == 0:
        return np.zeros(x.shape, dtype=bool)
    i = np.searchsorted(pts, x)
    lo = pts[np.clip(i - 1, 0, pts.size - 1)]
    hi = pts[np.clip(i, 0, pts.size - 1)]
    return np.minimum(np.abs(x - lo), np.abs(hi - x)) < dist


# ------------------------------------------------------------------------------------------
# an independent brute-force classifier: Pinocchio joint placements, every pair, coal


def _cross4(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """K and K^2 as 4x4 (rotation part only) for the unit axis: Rot = I + sin K + (1-cos) K^2."""
    K = np.zeros((4, 4))
    K[:3, :3] = [[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0.0]]
    return K, K @ K


def _times(X: np.ndarray, C: np.ndarray) -> np.ndarray:
    """X @ C for a stack X (N, 4, 4) and one matrix C (4, 4), as one BLAS product."""
    return (np.ascontiguousarray(X).reshape(-1, 4) @ C).reshape(X.shape)


def _corner_radius(shape: Any) -> float:
    """Radius of a ball about the shape's origin containing it."""
    if isinstance(shape, coal.Sphere):
        return float(shape.radius)
    if isinstance(shape, coal.Cylinder):
        return math.hypot(shape.radius, shape.halfLength)
    shape.computeLocalAABB()
    lo, hi = np.asarray(shape.aabb_local.min_), np.asarray(shape.aabb_local.max_)
    return max(
        float(np.linalg.norm([x, y, z]))
        for x in (lo[0], hi[0])
        for y in (lo[1], hi[1])
        for z in (lo[2], hi[2])
    )


class BruteForce:
    """Collision status of joint vectors from Pinocchio's model data and coal, pair by pair.

    World placements compose Pinocchio's joint placements and joint axes (checked against
    pin.updateGeometryPlacements); every robot-obstacle pair (obstacles as the scene builds
    them, meshes as BVHs) and every self pair between links more than one joint apart that the
    scene does not skip is queried with coal, except pairs that a bounding-ball / box bound
    proves clear. Independent of planner.sets.collision's placements, carriers and scan.
    """

    def __init__(
        self, robot: Robot, obstacles, margin: float, skipped_joint_pairs=(), self_margin=0.0
    ) -> None:
        m = robot.model
        d = m.createData()
        pin.computeJointJacobians(m, d, np.zeros(m.nq))
        self.axes = []
        for j in range(1, m.njoints):
            J = pin.getJointJacobian(m, d, j, pin.LOCAL)[3:, m.joints[j].idx_v]
            self.axes.append(J / np.linalg.norm(J))
        self.k4 = [_cross4(a) for a in self.axes]
        self.jp = [m.jointPlacements[j].homogeneous for j in range(m.njoints)]
        self.parents = [int(m.parents[j]) for j in range(m.njoints)]
        self.base = robot.base
        go = robot.collision_model.geometryObjects
        self.robot = robot
        self.gjoint = [int(g.parentJoint) for g in go]
        self.gplace = np.array([g.placement.homogeneous for g in go])
        self.shapes = [g.geometry for g in go]
        self.grad = np.array([_corner_radius(s) for s in self.shapes])
        self.obs = [(o.geometry(), o.coal_transform()) for o in obstacles]
        lo, hi = [], []
        for g, tf in self.obs:
            g.computeLocalAABB()
            a, b = np.asarray(g.aabb_local.min_), np.asarray(g.aabb_local.max_)
            cs = np.array(
                [[x, y, z] for x in (a[0], b[0]) for y in (a[1], b[1]) for z in (a[2], b[2])]
            )
            w = cs @ tf.getRotation().T + tf.getTranslation()
            lo.append(w.min(0))
            hi.append(w.max(0))
        self.olo, self.ohi = np.array(lo).reshape(-1, 3), np.array(hi).reshape(-1, 3)
        G = len(self.shapes)
        self.pairs = [(a, G + o, margin) for a in range(G) for o in range(len(self.obs))]
        skip = {tuple(sorted(p)) for p in skipped_joint_pairs}
        self.pairs += [
            (a, b, float(self_margin))
            for a in range(G)
            for b in range(a + 1, G)
            if abs(self.gjoint[a] - self.gjoint[b]) > 1
            and tuple(sorted((self.gjoint[a], self.gjoint[b]))) not in skip
        ]
        self.req = coal.DistanceRequest()
        self.req.gjk_tolerance = 1e-9
        self.res = coal.DistanceResult()

    def placements(self, q: np.ndarray) -> np.ndarray:
        """World placements (N, G, 4, 4) of every robot geometry.

        oMi(child) = oMi(parent) @ jointPlacement @ Rot(axis, q), with Rot = I + sin(q) K +
        (1 - cos(q)) K^2 (Rodrigues): each product with a constant matrix is one BLAS call on
        the stacked rows, so no per-configuration Python runs.
        """
        N = q.shape[0]
        oMi = [np.broadcast_to(self.base, (N, 4, 4))]
        for j in range(1, len(self.jp)):
            A = _times(oMi[self.parents[j]], self.jp[j])
            K, K2 = self.k4[j - 1]
            s, c = np.sin(q[:, j - 1])[:, None, None], np.cos(q[:, j - 1])[:, None, None]
            oMi.append(A + s * _times(A, K) + (1.0 - c) * _times(A, K2))
        pieces = zip(self.gjoint, self.gplace, strict=True)
        return np.stack([_times(oMi[j], P) for j, P in pieces], axis=1)

    def classify(self, q: np.ndarray, slack: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """(clear (N,), minimum robot-obstacle distance among the queried pairs (N,)).

        Clear means every pair's distance is at least its required clearance minus `slack` [m].
        """
        X = self.placements(q)
        N, G = X.shape[:2]
        C = X[:, :, :3, 3]
        lb = np.empty((N, len(self.pairs)))
        for k, (a, b, _) in enumerate(self.pairs):
            if b >= G:
                p = np.clip(C[:, a], self.olo[b - G], self.ohi[b - G])
                lb[:, k] = np.linalg.norm(C[:, a] - p, axis=1) - self.grad[a]
            else:
                lb[:, k] = np.linalg.norm(C[:, a] - C[:, b], axis=1) - self.grad[a] - self.grad[b]
        req = np.array([p[2] for p in self.pairs]) - slack
        ri, ci = np.nonzero(lb <= req)  # only a positive bound above req proves a pair clear
        order = np.lexsort((lb[ri, ci], ri))
        clear = np.ones(N, dtype=bool)
        dmin = np.full(N, np.inf)
        tfs = [coal.Transform3s() for _ in range(G)]
        shapes = self.shapes + [o[0] for o in self.obs]
        otf = [o[1] for o in self.obs]
        skip = -1
        for n, k in zip(ri[order].tolist(), ci[order].tolist(), strict=True):
            if n == skip:
                continue
            a, b, r = self.pairs[k]
            ta = tfs[a]
            ta.setRotation(X[n, a, :3, :3])
            ta.setTranslation(X[n, a, :3, 3])
            if b >= G:
                tb = otf[b - G]
            else:
                tb = tfs[b]
                tb.setRotation(X[n, b, :3, :3])
                tb.setTranslation(X[n, b, :3, 3])
            self.res.clear()
            d = coal.distance(shapes[a], ta, shapes[b], tb, self.req, self.res)
            if b >= G:
                dmin[n] = min(dmin[n], d)
            if d < r - slack:
                clear[n] = False
                skip = n
        return clear, dmin


@cache
def brute_for(name: str) -> BruteForce:
    sc, m = scene_and_model(name)
    robot = m.robot
    jp = []
    for a, b in m.skipped_link_pairs:
        ja = robot.model.frames[robot.model.getFrameId(a)].parentJoint
        jb = robot.model.frames[robot.model.getFrameId(b)].parentJoint
        jp.append((int(ja), int(jb)))
    return BruteForce(robot, sc.obstacles, m.margin, jp, m.self_margin)


def poses_near_obstacles(m: CollisionModel, n: int, seed: int) -> np.ndarray:
    """n tip poses of random in-limit configurations 0-15 cm from the obstacles."""
    robot = m.robot
    rng = np.random.default_rng(seed)
    q = rng.uniform(robot.lower, robot.upper, size=(20 * n, 7))
    c = m.clearance_q(q)
    keep = q[(c.obstacle_distance > 0.0) & (c.obstacle_distance < 0.15)]
    assert keep.shape[0] >= n, "not enough configurations near the obstacles"
    return robot.fk_batch(keep[:n])


def check_against_truth(
    F: IntervalSet, grid: np.ndarray, truth: np.ndarray, dmin: np.ndarray, extra: np.ndarray
) -> None:
    rep = F.contains(grid)
    away = ~near_any(grid, np.sort(np.concatenate([boundaries(F), extra])), 2e-3)
    bad = grid[(rep != truth) & away]
    assert bad.size == 0, f"{F} disagrees with brute force at {bad[:5]}"
    assert np.all(dmin[rep] >= -1e-6), "a reported free arm angle penetrates an obstacle"


#: Boundary tolerance [rad] the scan documents (planner.sets.collision.scan.DEFAULT_TOL).
SCAN_TOL = 1e-4
#: Clearance [m] a reported free Ψ may lack inside a window between two free ones (L·tol/2).
SCAN_DEFICIT = 5e-5
#: Steps per tolerance with which the brute force refines around a point.
_REFINE = 10


def certify_scan(
    F: IntervalSet,
    bf: BruteForce,
    robot: Robot,
    T: np.ndarray,
    gc: Any,
    grid: np.ndarray,
    within: IntervalSet | None = None,
    tol: float = SCAN_TOL,
) -> None:
    """Check a reported collision-free set F against brute force, to the scan's stated bounds.

    1. Soundness: every grid point in F is clear up to SCAN_DEFICIT (obstacle and self pairs).
    2. Boundaries: every reported boundary (not the ±pi seam, not an edge of `within`) is a
       clear point (full margin) with a colliding point within `tol` outside it (brute force
       refined at tol / 10 there).
    3. Completeness: a grid point that is clear with the full margin but not in F lies within
       `tol` of a boundary of F, or in a free run narrower than `tol` (colliding points within
       `tol` on both sides, refined at tol / 10).
    """

    def clear(psi: np.ndarray, slack: float = 0.0) -> np.ndarray:
        psi = (np.asarray(psi, dtype=float) + math.pi) % (2 * math.pi) - math.pi
        return bf.classify(robot.ik(T, psi, gc), slack=slack)[0]

    rep = F.contains(grid)
    loose = clear(grid, SCAN_DEFICIT)
    bad = grid[rep & ~loose]
    assert bad.size == 0, f"{F}: reported free but lacking clearance at {bad[:5]}"

    edges = boundaries(within) if within is not None else np.array([])
    ends = [(lo, -1.0) for lo, _ in F.intervals] + [(hi, 1.0) for _, hi in F.intervals]
    ends = [
        (b, d)
        for b, d in ends
        if abs(b) < math.pi - 1e-12 and not near_any(np.array([b]), edges, 1e-12)[0]
    ]
    if ends:
        b = np.array([e[0] for e in ends])
        d = np.array([e[1] for e in ends])
        at = clear(b, 1e-6)  # coal's EPA depths are good to 1e-6
        assert at.all(), f"{F}: reported boundaries {b[~at][:5]} lack clearance"
        k = np.arange(1, _REFINE + 1) * (tol / _REFINE)
        out = clear((b[:, None] + d[:, None] * k[None, :]).ravel()).reshape(b.size, k.size)
        far = ~(~out).any(axis=1)
        assert not far.any(), (
            f"{F}: no collision within {tol:g} rad outside the boundaries {b[far][:5]}"
        )

    strict = clear(grid)
    miss = grid[strict & ~rep & ~near_any(grid, np.sort(boundaries(F)), tol * (1 + 1e-6))]
    if miss.size:
        k = np.arange(1, _REFINE + 1) * (tol / _REFINE)
        left = clear((miss[:, None] - k[None, :]).ravel()).reshape(miss.size, k.size)
        right = clear((miss[:, None] + k[None, :]).ravel()).reshape(miss.size, k.size)
        wide = (~(~left).any(axis=1)) | (~(~right).any(axis=1))
        assert not wide.any(), f"{F}: misses a free run wider than {tol:g} at {miss[wide][:5]}"


def count_coal_queries(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """Count ``coal.distance`` calls from now on (until the test ends), in a one-item list."""
    calls = [0]
    original = coal.distance

    def counted(*args: Any) -> Any:
        calls[0] += 1
        return original(*args)

    monkeypatch.setattr(coal, "distance", counted)
    return calls
