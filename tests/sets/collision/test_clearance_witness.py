"""Witness points of the obstacle clearance: exact distances, and an upper bound at other states."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from planner.app.scene import load_scene
from planner.sets.collision import CollisionModel

SCENES = Path(__file__).resolve().parents[3] / "configs" / "scenes"
NAMES = sorted(p.stem for p in SCENES.glob("*.yaml"))


def _world_points(model: CollisionModel, q: np.ndarray, joint: np.ndarray, local: np.ndarray):
    """The robot witness points at joint vectors q (N, 7): T_joint(q) local, world frame."""
    L = model.robot.link_placements(q)
    T = L[np.arange(q.shape[0]), joint]
    return np.einsum("nij,nj->ni", T[:, :3, :3], local) + T[:, :3, 3]


@pytest.mark.parametrize("name", NAMES)
def test_witness_points_bound_the_clearance_at_other_states(name: str) -> None:
    """Every shipped scene: the obstacle clearance and the free flag are clearance_q's (the
    self pairs decided yes/no only, with fewer queries); the two points are that distance
    apart; at nearby and far joint vectors the obstacle clearance (coal, exhaustive minimum
    with pruning) never exceeds their distance, and where it is below the required clearance
    the state is not free."""
    scene = load_scene(SCENES / f"{name}.yaml")
    model = CollisionModel.from_scene(scene)
    robot = model.robot
    rng = np.random.default_rng(7)
    q = rng.uniform(robot.lower, robot.upper, size=(120, 7))
    # folded configurations too: some self-colliding, some not
    q = np.vstack([q, q[:60] * np.array([1, 1, 1, 0, 1, 1, 1]) + [0, 0, 0, 2.0, 0, 2.0, 0]])
    cl = model.obstacle_clearance_q(q)
    wit = cl.witness
    ref = model.clearance_q(q)
    assert np.array_equal(cl.obstacle_distance, ref.obstacle_distance)
    assert np.array_equal(cl.free, ref.free)
    assert (~ref.free).sum() >= 10 and (ref.self_distance < model.self_margin).sum() >= 5
    assert cl.n_queries < ref.n_queries
    has = wit.joint >= 0
    pos = (cl.obstacle_distance > 0) & np.isfinite(cl.obstacle_distance)
    assert np.array_equal(has, pos)  # a witness exactly where the clearance is positive
    assert has.sum() >= 30
    p = _world_points(model, q[has], wit.joint[has], wit.local[has])
    gap = np.linalg.norm(p - wit.obstacle[has], axis=1)
    assert np.allclose(gap, cl.obstacle_distance[has], atol=1e-8, rtol=0)
    checked = 0
    for step in (0.01, 0.05, 0.3, None):
        if step is None:
            q2 = rng.uniform(robot.lower, robot.upper, size=(int(has.sum()), 7))
        else:
            q2 = q[has] + rng.normal(scale=step, size=(int(has.sum()), 7))
        c2 = model.clearance_q(q2)
        bound = np.linalg.norm(
            _world_points(model, q2, wit.joint[has], wit.local[has]) - wit.obstacle[has], axis=1
        )
        assert np.all(c2.obstacle_distance <= bound + 1e-7)
        assert not np.any(c2.free[bound + 1e-7 < model.margin])
        checked += int(np.count_nonzero(bound < 2.0 * np.maximum(c2.obstacle_distance, 1e-3)))
    assert checked > 0  # the bound is near the clearance somewhere (not vacuous)


def test_no_witness_without_obstacles(iiwa) -> None:
    model = CollisionModel(iiwa)
    cl = model.obstacle_clearance_q(np.zeros((3, 7)))
    wit = cl.witness
    assert np.all(np.isinf(cl.obstacle_distance)) and np.all(wit.joint == -1)
    assert np.array_equal(cl.free, model.clearance_q(np.zeros((3, 7))).free)
    assert np.all(np.isnan(wit.local)) and np.all(np.isnan(wit.obstacle))
