"""margin_at_least (yes/no, C++ collision) against state_margins (coal distances) >= threshold."""

from __future__ import annotations

import numpy as np
import pytest

from planner.app.pipeline import robot_for_scene
from planner.app.scene import load_scene, packaged_scene_path
from planner.planning.objectives.objective import (
    Objective,
    margin_at_least,
    state_margins,
    with_joint_margin,
)
from planner.sets.collision import CollisionModel

#: free_q's conservative band [m]: states this close to the threshold may be refused.
BAND_M = 2e-5


@pytest.mark.parametrize("name", ["default", "tabletop", "shelf"])
def test_margin_at_least_agrees_with_the_distances(name: str) -> None:
    scene = load_scene(packaged_scene_path(name))
    robot = robot_for_scene(scene)
    collision = CollisionModel.from_scene(scene, robot)
    rng = np.random.default_rng(7)
    q = rng.uniform(robot.lower - 0.05, robot.upper + 0.05, size=(3000, 7))
    q[::50] = np.nan  # unreachable rows
    objective = Objective(joint_scale=0.1, clearance_scale=0.02)
    for joint_margin in (0.0, 0.05):
        reduced = with_joint_margin(robot, joint_margin)  # it carries the margin
        margins = state_margins(reduced, collision, q, objective)
        finite = margins[np.isfinite(margins)]
        for t in (-0.5, 0.0, *np.quantile(finite, [0.2, 0.5, 0.8])):
            got = margin_at_least(reduced, collision, q, objective, float(t))
            want = margins >= t
            assert not np.any(got & ~want), "a state below the threshold was accepted"
            refused = want & ~got
            # only states within the band of the threshold (clearance term) may be refused (on
            # tabletop many states sit exactly on one: the base's constant 8 cm to the table)
            assert np.all(margins[refused] - t < BAND_M / objective.clearance_scale)
            assert want.sum() > 100 and (~want).sum() > 100  # both outcomes exercised
