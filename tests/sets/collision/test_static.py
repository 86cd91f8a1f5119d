"""Robot geometry that never moves against obstacles: constant, checked once, never a pair.

Oracle: coal distances at the true placements of random configurations (Pinocchio's FK), which
must not vary for the geometries the model calls never-moving.
"""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pytest

from planner.robot.model import Robot
from planner.sets.collision import CollisionModel
from planner.sets.collision.static import StaticCollisionError
from planner.sets.obstacles import Obstacle

FLOOR_TOP = 0.0  # the base link's collision cylinder stands on z = 0 (its AABB: z in [0, 0.15])


def _at(x: float, y: float, z: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = [x, y, z]
    return T


def floor(top: float) -> Obstacle:
    return Obstacle("floor", "box", pose=_at(0.3, 0.0, top - 0.02), size=(2.0, 2.0, 0.04))


def _distances(robot: Robot, k: int, ob: Obstacle, q: np.ndarray) -> np.ndarray:
    """coal distance of robot geometry k to the obstacle at each configuration (Pinocchio)."""
    model, gm = robot.model, robot.collision_model
    data, gdata = model.createData(), gm.createData()
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    out = []
    for qi in q:
        pin.updateGeometryPlacements(model, data, gm, gdata, qi)
        M = gdata.oMg[k]
        res.clear()
        tf = coal.Transform3s(M.rotation, M.translation)
        out.append(coal.distance(gm.geometryObjects[k].geometry, tf, ob.geometry(),
                                 ob.coal_transform(), req, res))  # fmt: skip
    return np.array(out)


def test_never_moving_geometry_keeps_its_distance_and_is_not_a_pair(iiwa: Robot) -> None:
    ob = Obstacle("block", "box", pose=_at(0.5, 0.0, 0.15), size=(0.3, 0.3, 0.3))
    m = CollisionModel(iiwa, [ob], margin=0.02)
    static = {c.geometry: c for c in m.static}
    assert static and {iiwa.collision_model.geometryObjects[k].name for k in static} >= {
        "iiwa_link_0_0"
    }
    q = np.random.default_rng(3).uniform(iiwa.lower, iiwa.upper, (40, 7))
    for k, c in static.items():
        d = _distances(iiwa, k, ob, q)
        # constant, and the one recorded: to 2 um, the spread coal's GJK shows on a rotated
        # cylinder (link 1's, symmetric about joint 1) against a box
        np.testing.assert_allclose(d, c.distance, atol=2e-6)
    pairs = {(p.a, p.b - len(m.geometries)) for p in m.pairs if p.kind == "obstacle"}
    assert not pairs & {(k, 0) for k in static}  # never asked again
    moving = set(range(len(m.geometries))) - set(static)
    assert {(k, 0) for k in moving} <= pairs  # every other geometry still is
    for k in moving:  # and the moving ones do move (else they would be static too)
        assert np.ptp(_distances(iiwa, k, ob, q)) > 1e-3


def test_resting_on_a_floor_is_allowed_inside_it_is_refused(iiwa: Robot) -> None:
    m = CollisionModel(iiwa, [floor(FLOOR_TOP)], margin=0.02)
    assert min(c.distance for c in m.static) == pytest.approx(0.0, abs=1e-6)
    assert m.free_q(np.array([[0.0, 0.5, 0.0, -1.2, 0.0, 0.9, 0.0]]))[0]  # the margin is kept
    with pytest.raises(StaticCollisionError, match=r"iiwa_link_0, whose collision shape no "
                       r"joint moves, lies 10\.0 mm inside obstacle 'floor'") as info:  # fmt: skip
        CollisionModel(iiwa, [floor(FLOOR_TOP + 0.01)])
    assert info.value.link == "iiwa_link_0" and info.value.depth == pytest.approx(0.01, abs=1e-9)
