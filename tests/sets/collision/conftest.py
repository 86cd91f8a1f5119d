"""Fixtures of the collision tests: the Drake iiwa model and three primitive obstacles."""

from __future__ import annotations

import pytest

from planner.robot.model import Robot, load_robot
from planner.sets.obstacles import Obstacle

from .helpers import DRAKE_URDF, T_at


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
