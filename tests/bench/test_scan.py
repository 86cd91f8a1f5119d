"""Tests for bench.scan: the paper's uniform Ψ scan against the certified scan and clearances."""

from __future__ import annotations

import math
from typing import Any

import coal
import numpy as np
import pytest
from bench.scan import uniform_scan

from planner.core.intervals import IntervalSet
from planner.core.poses import pose_from_xyz_rpy
from planner.robot.model import Robot
from planner.sets.collision import CollisionModel
from planner.sets.obstacles import Obstacle


def T_at(x: float, y: float, z: float) -> np.ndarray:
    return pose_from_xyz_rpy([x, y, z], [0.0, 0.0, 0.0])


@pytest.fixture(scope="module")
def obstacles3() -> list[Obstacle]:
    return [
        Obstacle("post", "cylinder", pose=T_at(0.25, 0.25, 0.5), radius=0.05, length=1.0),
        Obstacle("ball", "sphere", pose=T_at(0.1, -0.35, 0.7), radius=0.1),
        Obstacle("table", "box", pose=T_at(0.6, 0.0, 0.1), size=(0.6, 0.8, 0.04)),
    ]


def poses_near_obstacles(m: CollisionModel, n: int, seed: int) -> np.ndarray:
    """n tip poses of random in-limit configurations 0-15 cm from the obstacles."""
    robot = m.robot
    rng = np.random.default_rng(seed)
    q = rng.uniform(robot.lower, robot.upper, size=(20 * n, 7))
    c = m.clearance_q(q)
    keep = q[(c.obstacle_distance > 0.0) & (c.obstacle_distance < 0.15)]
    assert keep.shape[0] >= n, "not enough configurations near the obstacles"
    return robot.fk_batch(keep[:n])


def count_coal_queries(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """Count ``coal.distance`` calls from now on, in a one-item list."""
    calls = [0]
    original = coal.distance

    def counted(*args: Any) -> Any:
        calls[0] += 1
        return original(*args)

    monkeypatch.setattr(coal, "distance", counted)
    return calls


def test_uniform_scan_against_the_certified_scan(
    iiwa: Robot, obstacles3: list[Obstacle], monkeypatch: pytest.MonkeyPatch
) -> None:
    """(Moved from tests/sets: the uniform scan is benchmark code.)"""
    m = CollisionModel(iiwa, obstacles3, margin=0.0, self_collision=False)
    T = poses_near_obstacles(m, 1, seed=8)[0]
    gc = (1, 1, 1)
    r0 = m.collision_free(T, gc)
    calls = count_coal_queries(monkeypatch)
    u = uniform_scan(m, T, gc, 3600)
    assert u.stats.n_samples == 3600
    assert u.stats.n_queries == calls[0]
    assert r0.stats.n_queries < 0.1 * u.stats.n_queries
    assert (u.free - r0.free).measure() < 0.01 and (r0.free - u.free).measure() < 0.01


def test_uniform_scan_samples_agree_with_clearance(iiwa: Robot, obstacles3: list[Obstacle]) -> None:
    m = CollisionModel(iiwa, obstacles3, margin=0.02)
    T = poses_near_obstacles(m, 1, seed=3)[0]
    gc = iiwa.arm_angle(np.zeros(7))[1]
    n = 360
    psi = -math.pi + 2.0 * math.pi * np.arange(n) / n
    u = uniform_scan(m, T, gc, n)
    c = m.clearance(T, gc, psi)
    np.testing.assert_array_equal(u.free.contains(psi), c.free)
    # within: only the samples inside, and the result lies inside
    within = IntervalSet([(-1.0, 0.5)])
    w = uniform_scan(m, T, gc, n, within=within)
    assert w.stats.n_samples == int(within.contains(psi).sum())
    assert (w.free - within).measure() == 0.0 and w.scanned == within
    # a larger margin only shrinks the set
    big = uniform_scan(m, T, gc, n, margin=0.1)
    assert (big.free - u.free).measure() < 1e-12
