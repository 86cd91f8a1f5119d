"""Collision scan cases the mutation run showed untested: pairs that do not move with Ψ.

The tool links (link 7 and what is fixed to it) are placed by the pose alone, so their pairs
with obstacles are the same at every Ψ: the scan decides them once, before scanning. A ball
1 cm above the flange's cylinder with a 2 cm margin must then block the whole circle (the pair
is clear of contact but not of the margin), and with a 5 mm margin it must not. Oracle:
brute-force coal (`BruteForce`, independent of the scan's placements) at 64 Ψ per configuration.
"""

from __future__ import annotations

import numpy as np
import pytest

from planner.robot.ik import GC
from planner.robot.model import Robot
from planner.sets.collision.model import CollisionModel
from planner.sets.obstacles import Obstacle

from .helpers import BruteForce

Q = np.array([0.2, 0.6, -0.3, -1.3, 0.4, 1.0, 0.2])
PSI = np.linspace(-np.pi, np.pi, 64, endpoint=False)


def _ball_above_the_flange(robot: Robot, gap: float) -> tuple[np.ndarray, Obstacle]:
    """The tip pose of Q and a 3 cm ball `gap` [m] above link 7's cylinder.

    Link 7's frame sits at the wrist centre; its cylinder (z in [0.074, 0.126]) ends in the
    flange plane, which is the tip frame iiwa_link_ee.
    """
    T = robot.fk(Q)
    centre = T @ np.array([0.0, 0.0, gap + 0.03, 1.0])
    pose = np.eye(4)
    pose[:3, 3] = centre[:3]
    return T, Obstacle("ball", "sphere", pose=pose, radius=0.03)


@pytest.mark.parametrize(("margin", "blocked"), [(0.02, True), (0.005, False)])
def test_a_constant_pair_inside_the_margin_blocks_every_psi(
    iiwa: Robot, margin: float, blocked: bool
) -> None:
    T, ball = _ball_above_the_flange(iiwa, gap=0.01)
    m = CollisionModel(iiwa, [ball], margin=margin, self_collision=False)
    bf = BruteForce(iiwa, [ball], margin)
    n_free = 0
    for gc in GC.all():
        res = m.collision_free(T, gc)
        clear, _ = bf.classify(iiwa.ik(T, PSI, gc))
        if blocked:
            assert not clear.any()
            assert res.free.is_empty, (gc, res.free.intervals)
            assert res.blocking is not None and "ball" in res.blocking
        else:
            np.testing.assert_array_equal(res.free.contains(PSI), clear)
            n_free += int(clear.sum())
    if not blocked:
        assert n_free > 0  # the 5 mm case is not blocked somewhere else
