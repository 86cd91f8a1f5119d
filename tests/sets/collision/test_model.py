"""Tests for sets.collision.model: construction errors and error reporting of the queries."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from planner.errors import InputError, PlannerError, UnreachableError
from planner.robot.model import Robot, load_robot
from planner.sets.collision import CollisionModel
from planner.sets.feasible import BlockerKind, feasible_set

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
