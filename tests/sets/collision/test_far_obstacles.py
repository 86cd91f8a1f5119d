"""Obstacles wholly beyond the robot's reach (plus CROP_SLACK_M) are left out of the model:
soundly (brute-force coal distances at random configurations exceed the slack) and so that a
scene's plan does not depend on them while its work stays that of the near obstacles."""

from __future__ import annotations

import dataclasses

import coal
import numpy as np
import pinocchio as pin
import pytest

from planner.core.poses import pose_from_xyz_rpy
from planner.robot.model import Robot
from planner.sets.collision import CollisionModel
from planner.sets.collision.cloud import CROP_SLACK_M, reach_ball
from planner.sets.collision.geometry import random_configs
from planner.sets.obstacles import Obstacle


def _sphere(name: str, xyz: np.ndarray, radius: float = 0.05) -> Obstacle:
    return Obstacle(name, "sphere", pose=pose_from_xyz_rpy(xyz, [0, 0, 0]), radius=radius)


def _shell(robot: Robot, gap: float, n: int, seed: int) -> list[Obstacle]:
    """n spheres (radius 5 cm) whose nearest point lies `gap` [m] beyond the reach ball."""
    centre, radius = reach_ball(robot)
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(n, 3))
    v /= np.linalg.norm(v, axis=1)[:, None]
    return [_sphere(f"far{i}", centre + (radius + gap + 0.05) * u) for i, u in enumerate(v)]


def _min_distance(robot: Robot, ob: Obstacle, q: np.ndarray) -> float:
    """Brute force with Pinocchio's placements: the smallest coal distance from any robot
    collision shape (those fixed to the base too) to `ob` over the joint vectors q (M, 7)."""
    model, gm = robot.model, robot.collision_model
    data, gd = model.createData(), gm.createData()
    geom = ob.geometry()
    tf_ob = coal.Transform3s(ob.placement[:3, :3], ob.placement[:3, 3])
    best = np.inf
    for qi in q:
        pin.updateGeometryPlacements(model, data, gm, gd, qi)
        for k, go in enumerate(gm.geometryObjects):
            X = robot.base @ gd.oMg[k].homogeneous
            tf = coal.Transform3s(X[:3, :3], X[:3, 3])
            res = coal.DistanceResult()
            d = coal.distance(go.geometry, tf, geom, tf_ob, coal.DistanceRequest(), res)
            best = min(best, float(d))
    return float(best)


def test_far_spheres_are_left_out_and_truly_far(iiwa: Robot) -> None:
    far = _shell(iiwa, CROP_SLACK_M + 0.05, 40, seed=0)
    near = _shell(iiwa, CROP_SLACK_M - 0.05, 5, seed=1)
    model = CollisionModel(iiwa, [*far, *near], margin=0.02)
    assert sorted(p.name for p in model.parts) == sorted(o.name for o in near)
    q = random_configs(iiwa, 200, seed=2)
    for ob in far[:8]:  # what is left out is farther than the slack in every configuration tried
        assert _min_distance(iiwa, ob, q) > CROP_SLACK_M


def test_a_scene_plans_the_same_with_far_obstacles(iiwa: Robot) -> None:
    from planner.app.pipeline import plan_scene
    from planner.app.scene import load_scene
    from planner.app.scene.packaged import packaged_scene_path

    scene = load_scene(packaged_scene_path("default"))
    far = _shell(iiwa, CROP_SLACK_M + 0.2, 300, seed=3)
    crowded = dataclasses.replace(scene, obstacles=(*scene.obstacles, *far))
    # the work is the near obstacles': the same pairs are checked
    pairs = [len(CollisionModel.from_scene(s, iiwa).pairs) for s in (scene, crowded)]
    assert pairs[0] == pairs[1]
    base = plan_scene(scene, plots=False)
    with_far = plan_scene(crowded, plots=False)
    optimum = base.objective.get("optimum")
    assert optimum is not None
    assert with_far.objective.get("optimum") == pytest.approx(optimum, abs=1e-9)
    assert np.allclose(with_far.trajectory.q, base.trajectory.q, atol=1e-9)
    assert with_far.min_clearance_m == pytest.approx(base.min_clearance_m, abs=1e-9)
