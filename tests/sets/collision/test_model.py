"""Tests for sets.collision.model: construction and query errors, threads sharing a model."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from planner.errors import InputError, PlannerError, UnreachableError
from planner.robot.ik import GC
from planner.robot.model import Robot, load_robot
from planner.sets.collision import CollisionModel
from planner.sets.feasible import BlockerKind, feasible_set
from planner.sets.obstacles import Obstacle

from .helpers import T_at, variant_urdf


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


def test_threads_share_one_model(iiwa: Robot, obstacles3: list[Obstacle]) -> None:
    """4 threads running collision_free and clearance_q on one model give the sequential results."""
    m = CollisionModel(iiwa, obstacles3, margin=0.02)
    rng = np.random.default_rng(41)
    q = rng.uniform(iiwa.lower, iiwa.upper, size=(60, 7))
    cases = [(T, gc) for T in iiwa.fk_batch(q[:5]) for gc in GC.all()]

    def work(k: int) -> list[Any]:
        out: list[Any] = []
        for T, gc in cases[k:] + cases[:k]:  # each thread in its own order
            r = m.collision_free(T, gc)
            out.append((r.free.intervals, r.stats[:4], r.blocking))
            c = m.clearance_q(q[k::4])
            out.append((c.distance.tolist(), c.pair_index.tolist(), c.n_queries))
        return out

    sequential = [work(k) for k in range(4)]
    with ThreadPoolExecutor(max_workers=4) as pool:
        threaded = list(pool.map(work, range(4)))
    assert threaded == sequential
    with ThreadPoolExecutor(max_workers=2) as pool:
        ids = set(pool.map(lambda _: id(m.scratch()), range(2)))
    assert id(m.scratch()) not in ids  # per-thread coal objects
