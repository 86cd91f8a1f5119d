"""Tests for sets.collision.pin_world: C++ yes/no checks against per-pair coal distances."""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
import trimesh

from planner.errors import InputError
from planner.robot.model import Robot, load_robot
from planner.sets.collision import CollisionModel, pin_world
from planner.sets.collision.checker import distances_at
from planner.sets.collision.pin_world import BOUNDARY_TOL, FREE_SLACK
from planner.sets.obstacles import Obstacle

from .helpers import SCENES, BruteForce, T_at, scene_and_model

ALL_SCENES = sorted(p.stem for p in SCENES.glob("*.yaml"))


def gaps(m: CollisionModel, q: np.ndarray) -> np.ndarray:
    """(N, pairs) distance minus required clearance [m] of every checked pair: brute force,
    each pair one `world.query` (coal.distance, surface-only contact and EPA failures counted
    as penetration), at placements from Pinocchio's joint data (`BruteForce.placements`)."""
    X = BruteForce(m.robot, [], 0.0).placements(q)
    ids = list(range(len(m.pairs)))
    need = np.array(m.tables.required)
    return np.array([distances_at(m, ids, X[n]) for n in range(q.shape[0])]) - need


def near_boundary(m: CollisionModel, q: np.ndarray, n: int, seed: int) -> np.ndarray:
    """Configurations within ~1e-4 m of the clearance boundary, on both sides of it.

    Bisects segments from an oracle-free to an oracle-colliding configuration on the smallest
    pair gap (continuous along a segment), then steps off the root by 1e-4 .. 1e-6 of the
    segment either way.
    """
    g = gaps(m, q).min(axis=1)
    free, hit = q[g > 0], q[g < 0]
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        a = free[rng.integers(free.shape[0])]
        b = hit[rng.integers(hit.shape[0])]
        lo, hi = 0.0, 1.0
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            if gaps(m, (a + mid * (b - a))[None]).min() > 0:
                lo = mid
            else:
                hi = mid
        for dt in (1e-4, 1e-5, 1e-6):
            out += [a + (lo - dt) * (b - a), a + (hi + dt) * (b - a)]
    return np.array(out)


def assert_agrees(m: CollisionModel, q: np.ndarray) -> tuple[int, int]:
    """free_q is the oracle's "every gap >= 0" outside the stated band, and never more lax.

    A configuration with a gap below -1e-9 m (GJK tolerance) is a collision; one whose every gap
    exceeds FREE_SLACK + BOUNDARY_TOL is free. Returns the counts of (free, colliding)
    configurations the comparison decided.
    """
    g = gaps(m, q)
    gmin = g.min(axis=1, initial=np.inf)
    truth = gmin >= 0.0
    decided = (gmin < -1e-9) | (gmin > FREE_SLACK + BOUNDARY_TOL)
    got = m.free_q(q)
    assert not np.any(got & (gmin < -1e-9)), "free_q calls a configuration below the margin free"
    bad = np.flatnonzero((got != truth) & decided)
    assert bad.size == 0, (
        f"free_q disagrees at {bad[:5].tolist()}: got {got[bad[:5]].tolist()}, "
        f"min gaps {g[bad[:5]].min(axis=1).tolist()}"
    )
    np.testing.assert_array_equal(got[decided], m.clearance_q(q[decided]).free)
    return int(np.sum(truth & decided)), int(np.sum(~truth & decided))


@pytest.mark.parametrize("name", ALL_SCENES)
def test_free_q_matches_brute_force_on_every_scene(name: str) -> None:
    """Random joint vectors and ones within 1e-4 m of the margin, each shipped scene."""
    _, m = scene_and_model(name)
    robot = m.robot
    q = np.random.default_rng(7).uniform(robot.lower, robot.upper, size=(600, 7))
    n_free, n_hit = assert_agrees(m, q)
    assert n_free > 50 and n_hit > 50
    qb = near_boundary(m, q, 12, seed=8)
    g = gaps(m, qb).min(axis=1)
    assert np.sum((g > 0) & (g < 1e-4)) >= 6 and np.sum((g < 0) & (g > -1e-4)) >= 6
    assert_agrees(m, qb)


def test_free_q_drake_urdf_base_and_self_margin(drake: Robot, obstacles3: list[Obstacle]) -> None:
    """Drake's URDF (not D-H frames), a moved base, obstacle and self margins of their own."""
    base = T_at(0.1, -0.05, 0.02, (0.0, 0.0, 0.4))
    robot = load_robot(drake.urdf_path, base=base)
    m = CollisionModel(robot, obstacles3, margin=0.03, self_margin=0.002)
    assert {m.margin, m.self_margin} == set(m.tables.required)
    q = np.random.default_rng(9).uniform(robot.lower, robot.upper, size=(600, 7))
    n_free, n_hit = assert_agrees(m, q)
    assert n_free > 50 and n_hit > 50
    assert_agrees(m, near_boundary(m, q, 12, seed=10))


def test_self_margin_is_checked(iiwa: Robot) -> None:
    """A self margin turns near-touching link pairs into collisions (no obstacles)."""
    q = np.random.default_rng(11).uniform(iiwa.lower, iiwa.upper, size=(400, 7))
    m0 = CollisionModel(iiwa)
    m5 = CollisionModel(iiwa, self_margin=0.05)
    d = m0.clearance_q(q).self_distance
    assert np.any((d > 0.0) & (d < 0.04))
    band = FREE_SLACK + BOUNDARY_TOL
    for model, need in ((m0, 0.0), (m5, 0.05)):
        far = (d < need) | (d > need + band)
        np.testing.assert_array_equal(model.free_q(q)[far], (d >= need)[far])


def test_surface_only_mesh(iiwa: Robot) -> None:
    """A non-convex mesh (a torus: one BVH piece, distances to its surface): coming within the
    margin of its surface is a collision, surface contact included (margin 0), as world.query."""
    tor = trimesh.creation.torus(major_radius=0.25, minor_radius=0.06)
    ring = Obstacle(
        "ring",
        "mesh",
        pose=T_at(0.45, 0.0, 0.55, (0.0, 1.2, 0.3)),
        vertices=np.asarray(tor.vertices),
        faces=np.asarray(tor.faces),
    )
    q = np.random.default_rng(12).uniform(iiwa.lower, iiwa.upper, size=(600, 7))
    for margin in (0.0, 0.02):
        m = CollisionModel(iiwa, [ring], margin=margin)
        assert [p.surface_only for p in m.parts] == [True]
        n_free, n_hit = assert_agrees(m, q)
        assert n_free > 50 and n_hit > 50
        g = gaps(m, q)
        surf = np.array([p.surface_only for p in m.pairs])
        touching = np.any(g[:, surf] < 0, axis=1)
        assert touching.sum() > 20 and not np.any(m.free_q(q)[touching])
        assert_agrees(m, near_boundary(m, q, 8, seed=15))


def test_penetrating_cylinders_found_in_long_batches() -> None:
    """Regression: with coal's cached GJK guess (Pinocchio's default), some penetrating link
    cylinders of the iiwa were reported free after earlier configurations of a batch."""
    _, m = scene_and_model("default")
    robot = m.robot
    q = np.random.default_rng(0).uniform(robot.lower, robot.upper, size=(2000, 7))
    c = m.clearance_q(q)
    deep = (c.self_distance < -1e-3) & (c.obstacle_distance > m.margin + 1e-3)
    assert deep.sum() > 20
    assert not np.any(m.free_q(q)[deep])
    # the same configurations one by one (a fresh pool state each time is not required)
    assert not any(m.free_q(x)[0] for x in q[deep])


def test_first_collision_stops_at_the_first_colliding_row() -> None:
    _, m = scene_and_model("default")
    robot = m.robot
    q = np.random.default_rng(17).uniform(robot.lower, robot.upper, size=(400, 7))
    f = m.free_q(q)
    for k in range(0, 400, 23):
        rows = q[k : k + 30]
        bad = np.flatnonzero(~f[k : k + 30])
        first = int(bad[0]) if bad.size else -1
        assert m.first_collision_q(rows) == first
        assert m.all_free_q(rows) == (first < 0)
    assert m.first_collision_q(q[f]) == -1 and m.first_collision_q(np.zeros((0, 7))) == -1


def test_parallel_batches_equal_one_thread(monkeypatch: pytest.MonkeyPatch) -> None:
    _, m = scene_and_model("shelf")
    robot = m.robot
    q = np.random.default_rng(13).uniform(robot.lower, robot.upper, size=(1500, 7))
    monkeypatch.setattr(pin_world, "PARALLEL_MIN", 10**9)
    one = m.free_q(q)
    monkeypatch.setattr(pin_world, "PARALLEL_MIN", 1)
    np.testing.assert_array_equal(m.free_q(q), one)
    assert 0 < one.sum() < q.shape[0]


def test_threads_equal_sequential() -> None:
    """4 threads querying one model give the sequential answers (per-thread pools)."""
    _, m = scene_and_model("mesh_bin")
    robot = m.robot
    q = np.random.default_rng(14).uniform(robot.lower, robot.upper, size=(800, 7))

    def work(k: int) -> list[bool]:
        out: list[bool] = []
        for i in range(8):
            out += m.free_q(q[(k + i) % 8 :: 8]).tolist()
        return out

    sequential = [work(k) for k in range(4)]
    with ThreadPoolExecutor(max_workers=4) as pool:
        assert list(pool.map(work, range(4))) == sequential


def test_shapes_and_errors(iiwa: Robot) -> None:
    m = CollisionModel(iiwa, [Obstacle("ball", "sphere", pose=T_at(0.5, 0, 0.5), radius=0.1)])
    assert m.free_q(np.zeros(7)).shape == (1,)
    assert m.free_q(np.zeros((0, 7))).shape == (0,)
    for bad in (np.zeros((2, 6)), np.full((1, 7), math.nan), np.zeros((2, 2, 7))):
        with pytest.raises(InputError, match="joint angles"):
            m.free_q(bad)
    empty = CollisionModel(iiwa, self_collision=False)
    assert empty.pairs == () and np.all(empty.free_q(np.zeros((3, 7))))


def test_free_q_with_another_obstacle_margin() -> None:
    """free_q(q, margin=m) is the model built with margin m (self pairs unchanged), whichever
    margins were asked before (per-thread geometry data switched, not rebuilt)."""
    sc, m = scene_and_model("tabletop")
    robot = m.robot
    q = np.random.default_rng(16).uniform(robot.lower, robot.upper, size=(500, 7))
    others = {mm: CollisionModel.from_scene(sc, robot, margin=mm) for mm in (0.0, 0.06)}
    want = {mm: o.free_q(q) for mm, o in others.items()}
    for mm in (0.06, 0.0, None, 0.06, m.margin, 0.0):
        got = m.free_q(q, margin=mm)
        np.testing.assert_array_equal(got, m.free_q(q) if mm in (None, m.margin) else want[mm])
    assert want[0.0].sum() > want[0.06].sum() > 0
    assert_agrees(others[0.06], q)
    with pytest.raises(InputError, match="margin"):
        m.free_q(q, margin=-0.01)
