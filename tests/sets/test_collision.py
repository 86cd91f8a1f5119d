"""Tests for sets.collision: link motion, pair policy, clearance, certified Ψ scans, scenes."""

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
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.app.scene import Scene, load_scene
from planner.core.intervals import IntervalSet
from planner.core.poses import pose_from_xyz_rpy
from planner.errors import InputError, PlannerError, SceneError, UnreachableError
from planner.robot.ik import GC
from planner.robot.model import Robot, load_robot, packaged_urdf
from planner.sets.collision import (
    CONTACT_EPS,
    CollisionModel,
    always_touching_pairs,
    arm_points,
    classify_geometry,
    link_motion,
    obstacle_parts,
)
from planner.sets.feasible import BlockerKind, feasible_set
from planner.sets.obstacles import Obstacle

REPO = Path(__file__).resolve().parents[2]
SCENES = REPO / "configs" / "scenes"
SHIPPED = ("default", "tabletop", "paper_fig27", "shelf", "mesh_bin")
DRAKE_URDF = Path(__file__).resolve().parents[1] / "data" / "drake_iiwa14.urdf"
GRID = np.arange(-math.pi, math.pi, 1e-3)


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


def _axis_rot(axis: np.ndarray, q: np.ndarray) -> np.ndarray:
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0.0]])
    s, c = np.sin(q)[:, None, None], np.cos(q)[:, None, None]
    T = np.zeros((q.shape[0], 4, 4))
    T[:, 3, 3] = 1.0
    T[:, :3, :3] = np.eye(3) + s * K + (1 - c) * (K @ K)
    return T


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

    def __init__(self, robot: Robot, obstacles, margin: float, skipped_joint_pairs=()) -> None:
        m = robot.model
        d = m.createData()
        pin.computeJointJacobians(m, d, np.zeros(m.nq))
        self.axes = []
        for j in range(1, m.njoints):
            J = pin.getJointJacobian(m, d, j, pin.LOCAL)[3:, m.joints[j].idx_v]
            self.axes.append(J / np.linalg.norm(J))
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
            (a, b, 0.0)
            for a in range(G)
            for b in range(a + 1, G)
            if abs(self.gjoint[a] - self.gjoint[b]) > 1
            and tuple(sorted((self.gjoint[a], self.gjoint[b]))) not in skip
        ]
        self.req = coal.DistanceRequest()
        self.req.gjk_tolerance = 1e-9
        self.res = coal.DistanceResult()

    def placements(self, q: np.ndarray) -> np.ndarray:
        """World placements (N, G, 4, 4) of every robot geometry."""
        N = q.shape[0]
        oMi = [np.broadcast_to(self.base, (N, 4, 4))]
        for j in range(1, len(self.jp)):
            oMi.append(oMi[self.parents[j]] @ self.jp[j] @ _axis_rot(self.axes[j - 1], q[:, j - 1]))
        L = np.stack(oMi, axis=1)
        return L[:, self.gjoint] @ self.gplace

    def classify(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(clear (N,), minimum robot-obstacle distance among the queried pairs (N,))."""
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
        req = np.array([p[2] for p in self.pairs])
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
            if d < r:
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
    return BruteForce(robot, sc.obstacles, m.margin, jp)


def poses_near_obstacles(m: CollisionModel, n: int, seed: int) -> np.ndarray:
    """n tip poses of random in-limit configurations 0-15 cm from the obstacles."""
    robot = m.robot
    rng = np.random.default_rng(seed)
    q = rng.uniform(robot.lower, robot.upper, size=(20 * n, 7))
    c = m.clearance_q(q)
    keep = q[(c.obstacle_distance > 0.0) & (c.obstacle_distance < 0.15)]
    assert keep.shape[0] >= n, "not enough configurations near the obstacles"
    return robot.fk_batch(keep[:n])


# ------------------------------------------------------------------------------------------
# fixtures


@pytest.fixture(scope="module")
def drake_robot() -> Robot:
    return load_robot(DRAKE_URDF)


@pytest.fixture(scope="module")
def obstacles3() -> list[Obstacle]:
    return [
        Obstacle("post", "cylinder", pose=T_at(0.25, 0.25, 0.5), radius=0.05, length=1.0),
        Obstacle("ball", "sphere", pose=T_at(0.1, -0.35, 0.7), radius=0.1),
        Obstacle("table", "box", pose=T_at(0.6, 0.0, 0.1), size=(0.6, 0.8, 0.04)),
    ]


# ------------------------------------------------------------------------------------------
# what moves with Ψ


def test_link_motion_fixed_base_and_hand(iiwa: Robot, drake_robot: Robot) -> None:
    expected = (False, True, True, True, True, True, True, False)
    assert link_motion(iiwa) == expected
    assert link_motion(drake_robot) == expected


def test_link_placements_at_two_arm_angles(iiwa: Robot) -> None:
    rng = np.random.default_rng(3)
    q = rng.uniform(iiwa.lower, iiwa.upper, size=(20, 7))
    for qk in q:
        T = iiwa.fk(qk)
        psi, gc = iiwa.arm_angle(qk)
        L = iiwa.link_placements(iiwa.ik(T, np.array([psi, psi + 0.4]), gc))
        diff = np.max(np.abs(L[1] - L[0]), axis=(1, 2))
        assert diff[0] < 1e-9 and diff[7] < 1e-9  # base and hand fixed by the pose
        assert np.all(diff[1:7] > 1e-6)


def test_iiwa_geometry_carriers(iiwa: Robot) -> None:
    info = {g.name: (g.carrier, g.motion) for g in classify_geometry(iiwa)}
    assert info == {
        "iiwa_link_0_0": (0, "fixed"),
        "iiwa_link_1_0": (0, "fixed"),  # cylinder coaxial with joint 1
        "iiwa_link_2_0": (0, "fixed"),  # sphere centred at the shoulder
        "iiwa_link_2_1": (3, "swing"),  # cylinder coaxial with joint 3
        "iiwa_link_3_0": (3, "swing"),
        "iiwa_link_4_0": (3, "swing"),  # sphere at the elbow
        "iiwa_link_4_1": (4, "swing"),
        "iiwa_link_5_0": (4, "swing"),  # cylinder coaxial with joint 5
        "iiwa_link_6_0": (7, "fixed"),  # sphere centred at the wrist
        "iiwa_link_7_0": (7, "fixed"),
    }


def test_drake_geometry_has_general_carriers(drake_robot: Robot) -> None:
    motions = {g.joint: g.motion for g in classify_geometry(drake_robot)}
    assert motions == {
        0: "fixed",
        1: "link1",
        2: "link2",
        3: "swing",
        4: "swing",
        5: "link5",
        6: "link6",
        7: "fixed",
    }


@pytest.mark.parametrize("which", ["iiwa", "drake"])
def test_carrier_placement_gives_the_same_set(which: str, iiwa: Robot, drake_robot: Robot) -> None:
    """Distances from the set-equivalent placement equal those from the true placement."""
    robot = iiwa if which == "iiwa" else drake_robot
    rng = np.random.default_rng(5)
    q = rng.uniform(robot.lower, robot.upper, size=(12, 7))
    L = robot.link_placements(q)
    probes = [(coal.Box(0.3, 0.1, 0.2), rng.uniform(-0.6, 0.6, size=3)) for _ in range(4)]
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    req.gjk_tolerance = 1e-9
    gobj = robot.collision_model.geometryObjects
    for g in classify_geometry(robot):
        P_true = gobj[g.index].placement.homogeneous
        for n in range(q.shape[0]):
            Xt = L[n, g.joint] @ P_true
            Xc = L[n, g.carrier] @ g.placement
            for shape, c in probes:
                tp = coal.Transform3s(np.eye(3), c)
                d = []
                for X in (Xt, Xc):
                    res.clear()
                    tx = coal.Transform3s(X[:3, :3].copy(), X[:3, 3].copy())
                    d.append(coal.distance(gobj[g.index].geometry, tx, shape, tp, req, res))
                tol = 1e-8 if min(d) > 0 else 2e-6  # EPA (penetration) tolerance is 1e-6
                assert d[0] == pytest.approx(d[1], abs=tol), g.name


@pytest.mark.parametrize("which", ["iiwa", "drake"])
def test_fast_placements_match_ik(which: str, iiwa: Robot, drake_robot: Robot) -> None:
    """The swing rotation about S-W (and the IK path) reproduce the carrier placements."""
    robot = iiwa if which == "iiwa" else drake_robot
    m = CollisionModel(robot)
    rng = np.random.default_rng(11)
    psi = np.linspace(-3.0, 3.0, 13)
    for qk in rng.uniform(robot.lower, robot.upper, size=(8, 7)):
        T = robot.fk(qk)
        gc = robot.arm_angle(qk)[1]
        pose = m._pose(T, gc)
        X, _, _ = m._placements(pose, psi)
        L = robot.link_placements(robot.ik(T, psi, gc))
        for k in m._moving:
            g = m.geometries[k]
            ref = L[:, g.carrier] @ g.placement
            np.testing.assert_allclose(X[:, m._slot[k]], ref, atol=1e-9)


def _surface_points(shape: Any) -> np.ndarray:
    """Points of a shape's surface that include its extreme points (local frame)."""
    a = np.linspace(0, 2 * math.pi, 24, endpoint=False)
    ring = np.stack([np.cos(a), np.sin(a), np.zeros_like(a)], axis=1)
    if isinstance(shape, coal.Sphere):
        u = np.random.default_rng(0).normal(size=(200, 3))
        return shape.radius * u / np.linalg.norm(u, axis=1, keepdims=True)
    if isinstance(shape, (coal.Cylinder, coal.Capsule)):
        h, r = shape.halfLength, shape.radius
        extra = (
            [np.array([[0, 0, h + r], [0, 0, -h - r]])] if isinstance(shape, coal.Capsule) else []
        )
        return np.concatenate([r * ring + [0, 0, h], r * ring - [0, 0, h], *extra])
    shape.computeLocalAABB()
    lo, hi = np.asarray(shape.aabb_local.min_), np.asarray(shape.aabb_local.max_)
    return np.array(
        [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
    )


@pytest.mark.parametrize("which", ["iiwa", "drake"])
def test_speed_bound_holds(which: str, iiwa: Robot, drake_robot: Robot) -> None:
    """Measured point speeds of every moving geometry's set stay below the speed bound."""
    robot = iiwa if which == "iiwa" else drake_robot
    far = Obstacle("far", "sphere", pose=T_at(5.0, 5.0, 5.0), radius=0.1)
    m = CollisionModel(robot, [far], self_collision=False)  # pair k = (geometry k, far ball)
    rng = np.random.default_rng(17)
    delta = 1e-5
    gobj = robot.collision_model.geometryObjects
    worst = 0.0
    for qk in rng.uniform(robot.lower, robot.upper, size=(10, 7)):
        T = robot.fk(qk)
        gc = robot.arm_angle(qk)[1]
        pose = m._pose(T, gc)
        psi = rng.uniform(-math.pi, math.pi, size=6)
        X0, ths, thw = m._placements(pose, psi)
        X1, _, _ = m._placements(pose, psi + delta)
        for j in range(psi.size):
            speed = (
                m._speed_fn(pose, float(ths[j]), float(thw[j]))
                if ths is not None and thw is not None
                else None
            )
            for k in m._moving:
                g = m.geometries[k]
                pts = _surface_points(gobj[k].geometry)
                a = X0[j, m._slot[k]]
                b = X1[j, m._slot[k]]
                moved = np.linalg.norm(
                    (pts @ b[:3, :3].T + b[:3, 3]) - (pts @ a[:3, :3].T + a[:3, 3]), axis=1
                )
                if g.motion == "swing":
                    bound = pose.speed[k]
                else:
                    assert speed is not None and m.pairs[k].a == k
                    bound = speed(k, 2 * delta)
                ratio = float(moved.max() / delta) / bound
                worst = max(worst, ratio)
                assert ratio <= 1.0 + 1e-4, (g.name, ratio)
    assert worst > 0.3  # the bound is not vacuous


# ------------------------------------------------------------------------------------------
# self-collision pair policy


def test_adjacent_links_never_checked(iiwa: Robot, drake_robot: Robot) -> None:
    for robot in (iiwa, drake_robot):
        m = CollisionModel(robot)
        joints = [g.joint for g in m.geometries]
        selfp = [p for p in m.pairs if p.kind == "self"]
        assert selfp
        assert all(abs(joints[p.a] - joints[p.b]) > 1 for p in selfp)
        # all non-adjacent link pairs of the iiwa are checked (none always touches)
        checked = {(joints[p.a], joints[p.b]) for p in selfp}
        expect = {(i, j) for i in range(8) for j in range(i + 2, 8)}
        assert checked == expect


def test_always_touching_pair_is_excluded(tmp_path: Path) -> None:
    # a 0.3 m ball at the shoulder (link 2) always overlaps the base cylinder (link 0)
    path = variant_urdf(tmp_path, '<sphere radius="0.085"/>', '<sphere radius="0.3"/>')
    robot = load_robot(path)
    touching = always_touching_pairs(robot, n_samples=300, seed=1)
    assert ("iiwa_link_0", "iiwa_link_2") in touching
    m = CollisionModel(robot, n_self_samples=300, seed=1)
    joints = [g.joint for g in m.geometries]
    assert not any({joints[p.a], joints[p.b]} == {0, 2} for p in m.pairs if p.kind == "self")
    assert ("iiwa_link_0", "iiwa_link_2") in m.skipped_link_pairs
    # an explicit (empty) override replaces the automatic choice: the pair is checked again
    m2 = CollisionModel(robot, allowed_collision_pairs=[])
    assert any({joints[p.a], joints[p.b]} == {0, 2} for p in m2.pairs if p.kind == "self")
    assert np.all(m2.clearance_q(np.zeros((3, 7))).self_distance < 0)


def test_override_and_disable(iiwa: Robot, tmp_path: Path) -> None:
    m = CollisionModel(iiwa, allowed_collision_pairs=[["iiwa_link_3", "iiwa_link_5"]])
    joints = [g.joint for g in m.geometries]
    links = {(joints[p.a], joints[p.b]) for p in m.pairs if p.kind == "self"}
    assert (3, 5) not in links and (3, 6) in links
    assert not [p for p in CollisionModel(iiwa, self_collision=False).pairs if p.kind == "self"]
    with pytest.raises(InputError, match=r"allowed_collision_pairs\[0\]: unknown link 'nope'"):
        CollisionModel(iiwa, allowed_collision_pairs=[["nope", "iiwa_link_3"]])
    # the same through a scene file
    text = (
        "robot:\n  urdf: iiwa14\n  allowed_collision_pairs: [[iiwa_link_0, iiwa_link_7]]\n"
        "obstacles:\n  - {name: ball, type: sphere, radius: 0.1, pose: {xyz: [0.5, 0, 0.5]}}\n"
    )
    (tmp_path / "s.yaml").write_text(text)
    ms = CollisionModel.from_scene(load_scene(tmp_path / "s.yaml"), iiwa)
    links = {(joints[p.a], joints[p.b]) for p in ms.pairs if p.kind == "self"}
    assert (0, 7) not in links and (0, 6) in links
    assert ms.skipped_link_pairs == (("iiwa_link_0", "iiwa_link_7"),)
    (tmp_path / "s.yaml").write_text(text.replace("iiwa_link_7]]", "iiwa_link_9]]"))
    with pytest.raises(SceneError, match=r"robot\.allowed_collision_pairs\[0\]: unknown link"):
        CollisionModel.from_scene(load_scene(tmp_path / "s.yaml"), iiwa)
    no_self = text.replace(
        "allowed_collision_pairs: [[iiwa_link_0, iiwa_link_7]]", "self_collision: false"
    )
    (tmp_path / "s.yaml").write_text(no_self)
    ms = CollisionModel.from_scene(load_scene(tmp_path / "s.yaml"), iiwa)
    assert all(p.kind == "obstacle" for p in ms.pairs) and len(ms.pairs) == 10


def test_folded_configuration_is_self_colliding(iiwa: Robot) -> None:
    m = CollisionModel(iiwa)
    folded = np.array([0.0, 2.0, 0.0, 2.09, 0.0, 2.0, 0.0])  # hand folded back into the base
    c = m.clearance_q(folded)
    assert c.self_distance[0] < -0.05 and not c.free[0]
    assert c.pair[0] == ("iiwa_link_0", "iiwa_link_7")
    assert m.clearance_q(np.zeros(7)).free[0]


# ------------------------------------------------------------------------------------------
# clearance


def test_clearance_matches_true_placements(iiwa: Robot, obstacles3: list[Obstacle]) -> None:
    m = CollisionModel(iiwa, obstacles3, margin=0.02)
    rng = np.random.default_rng(21)
    psi = np.linspace(-math.pi, math.pi, 40)
    for qk in rng.uniform(iiwa.lower, iiwa.upper, size=(6, 7)):
        T = iiwa.fk(qk)
        gc = iiwa.arm_angle(qk)[1]
        a = m.clearance(T, gc, psi)
        b = m.clearance_q(iiwa.ik(T, psi, gc))
        np.testing.assert_allclose(a.distance, b.distance, atol=2e-6)  # EPA: 1e-6
        np.testing.assert_allclose(a.obstacle_distance, b.obstacle_distance, atol=2e-6)
        np.testing.assert_array_equal(a.free, b.free)
        assert a.psi is not None and b.psi is None
        np.testing.assert_allclose(a.psi, psi)


@pytest.mark.parametrize("name", ["tabletop", "mesh_bin"])
def test_pruned_minimum_is_exact(name: str) -> None:
    """Bounding-volume pruning in clearance_q returns the exhaustive minimum and its pair."""
    _, m = scene_and_model(name)
    robot = m.robot
    q = np.random.default_rng(31).uniform(robot.lower, robot.upper, size=(150, 7))
    c = m.clearance_q(q)
    X = BruteForce(robot, [], 0.0).placements(q)
    is_obs = np.array([p.kind == "obstacle" for p in m.pairs])
    ids = list(range(len(m.pairs)))
    for n in range(q.shape[0]):
        d = np.array(m._distances_at(ids, X[n]))
        assert c.obstacle_distance[n] == pytest.approx(d[is_obs].min(), abs=1e-12)
        assert c.self_distance[n] == pytest.approx(d[~is_obs].min(), abs=1e-12)
        assert c.distance[n] == pytest.approx(d.min(), abs=1e-12)
        assert d[c.pair_index[n]] == pytest.approx(d.min(), abs=1e-12)
    assert (c.distance < 0).any() and (c.distance > 0.01).any()


def test_robot_base_placement(obstacles3: list[Obstacle]) -> None:
    base = T_at(0.1, -0.05, 0.02, (0.0, 0.0, 0.4))
    robot = load_robot(base=base)
    m = CollisionModel(robot, obstacles3, margin=0.02)
    bf = BruteForce(robot, obstacles3, 0.02)
    rng = np.random.default_rng(23)
    psi = np.linspace(-math.pi, math.pi, 30)
    for qk in rng.uniform(robot.lower, robot.upper, size=(4, 7)):
        T = robot.fk(qk)
        gc = robot.arm_angle(qk)[1]
        Q = robot.ik(T, psi, gc)
        a, b = m.clearance(T, gc, psi), m.clearance_q(Q)
        np.testing.assert_allclose(a.distance, b.distance, atol=2e-6)
        np.testing.assert_array_equal(a.free, bf.classify(Q)[0])


def test_arm_points(iiwa: Robot) -> None:
    q = np.random.default_rng(4).uniform(iiwa.lower, iiwa.upper, size=(5, 7))
    pts = arm_points(iiwa, q)
    L = iiwa.link_placements(q)
    np.testing.assert_allclose(pts[:, 0], L[:, 2, :3, 3], atol=1e-12)  # S: joint 2 origin
    np.testing.assert_allclose(pts[:, 1], L[:, 4, :3, 3], atol=1e-12)  # E: joint 4 origin
    np.testing.assert_allclose(pts[:, 2], L[:, 6, :3, 3], atol=1e-12)  # W: joint 6 origin
    np.testing.assert_allclose(pts[:, 3], iiwa.fk_batch(q)[:, :3, 3], atol=1e-12)


def test_penetration_is_negative(iiwa: Robot) -> None:
    q = np.array([0.2, 0.7, -0.3, -1.4, 0.5, 0.8, 0.1])
    E = iiwa.link_placements(q)[4, :3, 3]  # elbow: centre of link 4's 0.08 m ball
    ball = Obstacle("ball", "sphere", pose=T_at(*E), radius=0.05)
    m = CollisionModel(iiwa, [ball], self_collision=False)
    c = m.clearance_q(q)
    assert c.distance[0] == pytest.approx(-0.13, abs=1e-6)
    assert c.pair[0] == ("iiwa_link_4", "ball") and not c.free[0]
    T = iiwa.fk(q)
    psi, gc = iiwa.arm_angle(q)
    assert m.clearance(T, gc, psi).distance[0] == pytest.approx(-0.13, abs=1e-6)
    # a deeply penetrating box: signed distance (EPA), not zero
    box = Obstacle("box", "box", pose=T_at(*E), size=(0.3, 0.3, 0.3))
    assert CollisionModel(iiwa, [box], self_collision=False).clearance_q(q).distance[0] < -0.1


def test_mesh_obstacles(iiwa: Robot) -> None:
    sc = load_scene(SCENES / "mesh_bin.yaml")
    parts = obstacle_parts(sc.obstacle("bin"))
    assert len(parts) == 5 and not any(p.surface_only for p in parts)
    assert all(isinstance(p.geometry, coal.Convex) for p in parts)
    # a non-convex mesh (torus) stays a BVH; contact counts as collision
    tor = trimesh.creation.torus(major_radius=0.2, minor_radius=0.05)
    q = np.array([0.2, 0.7, -0.3, -1.4, 0.5, 0.8, 0.1])
    E = iiwa.link_placements(q)[4, :3, 3]
    ring = Obstacle(
        "ring",
        "mesh",
        pose=T_at(E[0] + 0.2, E[1], E[2]),
        vertices=np.asarray(tor.vertices),
        faces=np.asarray(tor.faces),
    )
    (part,) = obstacle_parts(ring)
    assert part.surface_only
    m = CollisionModel(iiwa, [ring], self_collision=False)
    assert m.clearance_q(q).obstacle_distance[0] <= -CONTACT_EPS
    far = Obstacle(
        "ring",
        "mesh",
        pose=T_at(E[0] + 0.6, E[1], E[2]),
        vertices=np.asarray(tor.vertices),
        faces=np.asarray(tor.faces),
    )
    assert CollisionModel(iiwa, [far], self_collision=False).clearance_q(q).distance[0] > 0.05


def test_shipped_bin_mesh_is_reproducible() -> None:
    shipped: Any = trimesh.load(SCENES / "meshes" / "bin.stl", force="mesh")
    made = make_bin_mesh()
    assert shipped.faces.shape == made.faces.shape
    np.testing.assert_allclose(shipped.bounds, made.bounds, atol=1e-6)
    assert shipped.volume == pytest.approx(made.volume, rel=1e-6)


def test_errors(iiwa: Robot, tmp_path: Path) -> None:
    with pytest.raises(InputError, match="margin"):
        CollisionModel(iiwa, margin=-0.01)
    m = CollisionModel(iiwa)
    far = T_at(2.0, 0.0, 0.5)
    with pytest.raises(UnreachableError):
        m.clearance(far, (1, 1, 1), [0.0])
    with pytest.raises(UnreachableError):
        m.collision_free_intervals(far, (1, 1, 1))
    f = feasible_set(iiwa, m, far, (1, 1, 1))
    assert f.blocker is not None and f.blocker.kind is BlockerKind.UNREACHABLE
    assert f.feasible.is_empty and f.blocker.detail.startswith("pose out")
    with pytest.raises(InputError):
        m.clearance_q(np.zeros((2, 6)))
    with pytest.raises(InputError, match="tol"):
        m.collision_free_intervals(iiwa.fk(np.zeros(7) + 0.3), (1, 1, 1), tol=0.0)
    bad = variant_urdf(
        tmp_path,
        '<cylinder radius="0.12" length="0.15"/></geometry></collision>',
        '<mesh filename="missing.stl"/></geometry></collision>',
    )
    robot = load_robot(bad)
    assert robot.collision_error
    with pytest.raises(PlannerError, match=r"collision geometry of variant\.urdf could not be"):
        CollisionModel(robot)


# ------------------------------------------------------------------------------------------
# collision-free sets


def _check_against_truth(
    F: IntervalSet, grid: np.ndarray, truth: np.ndarray, dmin: np.ndarray, extra: np.ndarray
) -> None:
    rep = F.contains(grid)
    away = ~near_any(grid, np.sort(np.concatenate([boundaries(F), extra])), 2e-3)
    bad = grid[(rep != truth) & away]
    assert bad.size == 0, f"{F} disagrees with brute force at {bad[:5]}"
    assert np.all(dmin[rep] >= -1e-6), "a reported free arm angle penetrates an obstacle"


@pytest.mark.parametrize("which", ["iiwa", "drake"])
def test_scan_matches_brute_force_small(
    which: str, iiwa: Robot, drake_robot: Robot, obstacles3: list[Obstacle]
) -> None:
    """Full circle, all 8 GC, including the general (IK-based) carriers of the Drake model."""
    robot = iiwa if which == "iiwa" else drake_robot
    m = CollisionModel(robot, obstacles3, margin=0.02)
    bf = BruteForce(robot, obstacles3, 0.02)
    for T in poses_near_obstacles(m, 3, seed=4):
        for gc in GC.all():
            F = m.collision_free_intervals(T, gc)
            truth, dmin = bf.classify(robot.ik(T, GRID, gc))
            _check_against_truth(F, GRID, truth, dmin, np.array([]))


def test_margin_monotone_and_stats(iiwa: Robot, obstacles3: list[Obstacle]) -> None:
    m = CollisionModel(iiwa, obstacles3, margin=0.0, self_collision=False)
    T = poses_near_obstacles(m, 1, seed=8)[0]
    gc = (1, 1, 1)
    n0 = m.n_queries
    r0 = m.collision_free(T, gc)
    assert m.n_queries - n0 == r0.stats.n_queries > 0
    assert m.last_stats == m.stats == r0.stats and r0.stats.n_samples > 0
    r1 = m.collision_free(T, gc, margin=0.05)
    assert (r1.free - r0.free).measure() < 1e-3  # a larger margin only shrinks the set
    assert r1.free.measure() < r0.free.measure()
    u = m.uniform_scan(T, gc, 3600)
    assert u.stats.n_samples == 3600
    assert r0.stats.n_queries < 0.1 * u.stats.n_queries
    assert (u.free - r0.free).measure() < 0.01 and (r0.free - u.free).measure() < 0.01


def test_feasible_is_limits_intersect_free(iiwa: Robot, obstacles3: list[Obstacle]) -> None:
    m = CollisionModel(iiwa, obstacles3, margin=0.02)
    for T in poses_near_obstacles(m, 4, seed=9):
        for gc in GC.all():
            f = feasible_set(iiwa, m, T, gc)
            lim = iiwa.joint_limit_intervals(T, gc)
            assert f.limits == lim
            assert (f.feasible - lim).measure() == 0.0
            full = m.collision_free_intervals(T, gc)
            expect = full & lim
            assert abs(f.feasible.measure() - expect.measure()) < 4 * len(expect) * 1e-4 + 1e-9
            if f.feasible.is_empty:
                assert f.blocker is not None
                assert f.blocker.kind in (BlockerKind.JOINT_LIMITS, BlockerKind.OBSTACLE)
            else:
                assert f.blocker is None


@settings(deadline=None, max_examples=15)
@given(
    q=st.lists(st.floats(-1.0, 1.0), min_size=7, max_size=7),
    gc=st.sampled_from(GC.all()),
)
def test_clear_points_inside_reported_set(q: list[float], gc: GC) -> None:
    """Property: clearance sampled at random Ψ agrees with the reported set off the boundaries."""
    robot = load_robot()
    _, m = scene_and_model("tabletop")
    qa = np.asarray(q) * (robot.upper - 0.05)
    T = robot.fk(qa)
    F = m.collision_free_intervals(T, gc)
    psi = np.random.default_rng(int(1e6 * abs(q[0])) + 1).uniform(-math.pi, math.pi, 64)
    c = m.clearance(T, gc, psi)
    away = ~near_any(psi, boundaries(F), 1e-3)
    np.testing.assert_array_equal(F.contains(psi)[away], c.free[away])


# ------------------------------------------------------------------------------------------
# shipped scenes


@pytest.mark.parametrize("name", SHIPPED)
def test_scene_loads_and_path_is_feasible(name: str) -> None:
    sc, m = scene_and_model(name)
    assert sc.task is not None and sc.task.path is not None
    path = sc.task.path.build()
    s = np.linspace(0.0, 1.0, 41)
    Ts = path.pose(s)
    gcs = [GC.coerce(sc.task.gc)] if sc.task.gc is not None else list(GC.all())
    ok = np.zeros(s.size, dtype=bool)
    blocked = 0.0
    for gc in gcs:
        for k, T in enumerate(Ts):
            f = feasible_set(m.robot, m, T, gc)
            assert f.blocker is None or f.blocker.kind is not BlockerKind.UNREACHABLE
            ok[k] |= not f.feasible.is_empty
            if not f.limits.is_empty:
                blocked = max(blocked, 1.0 - f.feasible.measure() / f.limits.measure())
    assert ok.all(), f"infeasible at s = {s[~ok]}"
    assert blocked > 0.3, "obstacles should block a good part of some feasible set"


def _components(S: IntervalSet) -> list[IntervalSet]:
    return [IntervalSet([a]) for a in S.arcs()]


def connected_along(sets: list[IntervalSet]) -> bool:
    """A chain of overlapping components from the first set to the last one."""
    cur = _components(sets[0])
    for S in sets[1:]:
        cur = [c for c in _components(S) if any(not (c & p).is_empty for p in cur)]
        if not cur:
            return False
    return True


def test_default_scene_is_feasible_and_connected() -> None:
    sc, m = scene_and_model("default")
    assert sc.task is not None and sc.task.path is not None
    assert sc.task.path.type == "ellipse"
    Ts = sc.task.path.build().pose(np.linspace(0.0, 1.0, 200))
    good = []
    for gc in GC.all():
        sets = [feasible_set(m.robot, m, T, gc).feasible for T in Ts]
        if all(not S.is_empty for S in sets) and connected_along(sets):
            good.append(gc)
            # the obstacles matter: somewhere the collision-free part is a strict subset
            assert any(
                S.measure() < 0.8 * m.robot.joint_limit_intervals(T, gc).measure()
                for S, T in zip(sets, Ts, strict=True)
            )
    assert good, "the default ellipse must be feasible for at least one configuration"


def test_paper_fig27_interval() -> None:
    sc, m = scene_and_model("paper_fig27")
    assert sc.task is not None and sc.task.path is not None
    T = sc.task.path.build().pose(1.0)
    F = m.collision_free_intervals(T, (1, 1, -1))
    assert len(F) == 1
    lo, hi = F.intervals[0]
    assert lo == pytest.approx(1.5584, abs=1e-3) and hi == pytest.approx(2.1784, abs=1e-3)
    assert feasible_set(m.robot, m, T, (1, 1, -1)).feasible.isclose(F, atol=2e-4)


@pytest.mark.parametrize("name", SHIPPED)
def test_scene_against_brute_force(name: str) -> None:
    """Random reachable poses near the obstacles, all 8 GC, 1e-3 grid, full-arm coal queries.

    Half of the (pose, GC) cases scan the whole circle, half only the joint-limit set (as
    `feasible_set` does); brute force checks every grid point of the scanned set.
    """
    _, m = scene_and_model(name)
    bf = brute_for(name)
    robot = m.robot
    for k, T in enumerate(poses_near_obstacles(m, N_FULL_POSES, seed=100 + len(name))):
        for gc in GC.all():
            lim = robot.joint_limit_intervals(T, gc)
            if (k + gc.arm) % 2:
                F, grid, extra = m.collision_free_intervals(T, gc), GRID, np.array([])
            else:
                F = m.collision_free_intervals(T, gc, within=lim)
                grid, extra = GRID[lim.contains(GRID)], boundaries(lim)
            if grid.size == 0:
                assert F.is_empty
                continue
            truth, dmin = bf.classify(robot.ik(T, grid, gc))
            _check_against_truth(F, grid, truth, dmin, extra)


@pytest.mark.parametrize("name", SHIPPED)
def test_scene_boundaries_against_brute_force(name: str) -> None:
    """100 random poses x 8 GC per scene, the whole circle on a 1e-3 grid, full-arm coal queries
    (the issue's acceptance test): agreement everywhere except within 2e-3 rad of a boundary."""
    _, m = scene_and_model(name)
    bf = brute_for(name)
    robot = m.robot
    for T in poses_near_obstacles(m, 100, seed=7 + len(name)):
        for gc in GC.all():
            F = m.collision_free_intervals(T, gc)
            truth, dmin = bf.classify(robot.ik(T, GRID, gc))
            _check_against_truth(F, GRID, truth, dmin, np.array([]))


#: Poses per scene of the full-grid brute-force comparison (x 8 GC each).
N_FULL_POSES = 6


def test_brute_force_placements_match_pinocchio(iiwa: Robot) -> None:
    bf = BruteForce(iiwa, [], 0.0)
    q = np.random.default_rng(2).uniform(iiwa.lower, iiwa.upper, size=(6, 7))
    X = bf.placements(q)
    gd = pin.GeometryData(iiwa.collision_model)
    data = iiwa.model.createData()
    for n in range(q.shape[0]):
        pin.forwardKinematics(iiwa.model, data, q[n])
        pin.updateGeometryPlacements(iiwa.model, data, iiwa.collision_model, gd)
        for k in range(len(gd.oMg)):
            np.testing.assert_allclose(iiwa.base @ gd.oMg[k].homogeneous, X[n, k], atol=1e-12)
