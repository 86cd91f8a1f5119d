"""Tests for sets.collision.scan: certified collision-free Ψ sets vs brute force, shipped scenes."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.core.intervals import IntervalSet
from planner.robot.ik import GC
from planner.robot.model import Robot, load_robot
from planner.sets.collision import CollisionModel
from planner.sets.feasible import BlockerKind, feasible_set
from planner.sets.obstacles import Obstacle

from .helpers import (
    GRID,
    N_FULL_POSES,
    SHIPPED,
    BruteForce,
    boundaries,
    brute_for,
    certify_scan,
    count_coal_queries,
    near_any,
    poses_near_obstacles,
    scene_and_model,
)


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


@pytest.mark.slow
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
            certify_scan(F, bf, robot, T, gc, GRID)


def test_margin_monotone_and_stats(
    iiwa: Robot, obstacles3: list[Obstacle], monkeypatch: pytest.MonkeyPatch
) -> None:
    m = CollisionModel(iiwa, obstacles3, margin=0.0, self_collision=False)
    T = poses_near_obstacles(m, 1, seed=8)[0]
    gc = (1, 1, 1)
    calls = count_coal_queries(monkeypatch)
    r0 = m.collision_free(T, gc)
    assert calls[0] == r0.stats.n_queries > 0  # the result counts every coal query it made
    assert r0.stats.n_samples > 0
    r1 = m.collision_free(T, gc, margin=0.05)
    assert (r1.free - r0.free).measure() < 1e-3  # a larger margin only shrinks the set
    assert r1.free.measure() < r0.free.measure()
    assert calls[0] == r0.stats.n_queries + r1.stats.n_queries
    c = m.clearance(T, gc, [0.0, 1.0])
    assert calls[0] == r0.stats.n_queries + r1.stats.n_queries + c.n_queries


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


@pytest.mark.slow
@pytest.mark.parametrize("name", SHIPPED)
def test_scene_against_brute_force(name: str) -> None:
    """Random reachable poses near the obstacles, all 8 GC, 1e-3 grid, full-arm coal queries.

    Half of the (pose, GC) cases scan the whole circle, half only the joint-limit set (as
    `feasible_set` does); brute force checks every grid point of the scanned set and refines
    around every reported boundary (`certify_scan`).
    """
    _, m = scene_and_model(name)
    bf = brute_for(name)
    robot = m.robot
    for k, T in enumerate(poses_near_obstacles(m, N_FULL_POSES, seed=100 + len(name))):
        for gc in GC.all():
            lim = robot.joint_limit_intervals(T, gc)
            if (k + gc.arm) % 2:
                F, grid, within = m.collision_free_intervals(T, gc), GRID, None
            else:
                F = m.collision_free_intervals(T, gc, within=lim)
                grid, within = GRID[lim.contains(GRID)], lim
            if grid.size == 0:
                assert F.is_empty
                continue
            certify_scan(F, bf, robot, T, gc, grid, within=within)


@pytest.mark.slow
@pytest.mark.parametrize("name", SHIPPED)
def test_scene_boundaries_against_brute_force(name: str) -> None:
    """14 random poses x 8 GC per scene, the whole circle on a 2e-3 grid, full-arm coal
    queries: sound to the stated clearance deficit, every boundary within the stated 1e-4 rad
    of a true one (brute force refined there), no free run wider than 1e-4 missed."""
    _, m = scene_and_model(name)
    bf = brute_for(name)
    robot = m.robot
    grid = GRID[::2]
    for T in poses_near_obstacles(m, 14, seed=7 + len(name)):
        for gc in GC.all():
            certify_scan(m.collision_free_intervals(T, gc), bf, robot, T, gc, grid)
