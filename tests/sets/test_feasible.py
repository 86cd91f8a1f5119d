"""Tests for sets.feasible: limits ∩ collision-free with a typed blocker, against oracles."""

from __future__ import annotations

import math
from typing import Any

import coal
import numpy as np
import pytest

from planner.core.intervals import IntervalSet
from planner.robot.ik import GC
from planner.robot.model import Robot
from planner.sets.collision import CollisionModel
from planner.sets.feasible import Blocker, BlockerKind, feasible_set
from planner.sets.obstacles import Obstacle

PSI = np.linspace(-math.pi, math.pi, 2001)


def T_at(x: float, y: float, z: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def test_without_collision_model_it_is_the_joint_limit_set(iiwa: Robot) -> None:
    T = iiwa.fk(np.array([0.3, 0.6, -0.2, 1.2, 0.4, -0.7, 0.1]))
    for gc in GC.all():
        f = feasible_set(iiwa, None, T, gc)
        lim = iiwa.joint_limit_intervals(T, gc)
        assert f.limits == lim and f.feasible == lim and f.free.is_full
        assert (f.blocker is None) == (not lim.is_empty)


def test_unreachable_pose(iiwa: Robot) -> None:
    f = feasible_set(iiwa, CollisionModel(iiwa), T_at(2.0, 0.0, 0.5), (1, 1, 1))
    assert f.is_empty and f.limits.is_empty and f.free.is_empty
    assert f.blocker is not None and f.blocker.kind is BlockerKind.UNREACHABLE
    assert "mm" in f.blocker.detail
    # the cause says by how much: the wrist centre's distance from the shoulder minus the reach
    g, T = iiwa.geometry, T_at(2.0, 0.0, 0.5)
    wrist = T[:3, 3] - g.d_wt * T[:3, 2]  # the wrist centre, d_wt behind the flange along z
    beyond = 1000 * (np.linalg.norm(wrist - [0, 0, g.d_bs]) - (g.d_se + g.d_ew))
    assert (
        str(f.blocker) == f"unreachable (the wrist centre lies {beyond:.1f} mm beyond the "
        "reachable shell)"
    )


def test_joint_limit_blocker_names_the_joint(iiwa: Robot) -> None:
    """q4 beyond its limit is fixed by the pose (|S-W|): joint 4's own set is empty."""
    q = np.array([0.2, 0.5, 0.1, 2.5, 0.3, 0.4, 0.0])  # q4 = 2.5 > 2.094
    T = iiwa.fk(q)
    _, gc = iiwa.arm_angle(q)
    qs = iiwa.ik(T, PSI, gc)
    assert np.all(np.abs(qs[:, 3]) > iiwa.upper[3])  # the oracle: no Ψ brings q4 into range
    f = feasible_set(iiwa, CollisionModel(iiwa), T, gc)
    assert f.is_empty
    assert f.blocker == Blocker(BlockerKind.JOINT_LIMITS, joint=4)
    assert str(f.blocker) == "joint limits (joint 4)"


def test_obstacle_blocker_names_the_obstacle(iiwa: Robot) -> None:
    """A ball around the flange collides at every Ψ (the flange is fixed by the pose)."""
    q = np.array([0.3, 0.6, -0.2, 1.2, 0.4, -0.7, 0.1])
    T = iiwa.fk(q)
    _, gc = iiwa.arm_angle(q)
    ball = Obstacle("ball", "sphere", pose=T_at(*T[:3, 3]), radius=0.05)
    m = CollisionModel(iiwa, [ball], margin=0.01)
    assert not m.clearance(T, gc, PSI).free.any()  # the oracle: every sampled Ψ collides
    f = feasible_set(iiwa, m, T, gc)
    assert f.is_empty and not f.limits.is_empty
    assert f.blocker is not None and f.blocker.kind is BlockerKind.OBSTACLE
    link = f.blocker.names[0]  # type: ignore[index]
    assert link in {f.name for f in iiwa.model.frames}, link  # the robot link that meets it
    assert f.blocker.obstacle == "ball" and str(f.blocker) == f"collision with ball ({link})"


def test_self_blocker_names_the_links(iiwa: Robot) -> None:
    folded = np.array([0.0, 2.0, 0.0, 2.09, 0.0, 2.0, 0.0])  # hand folded back into the base
    m = CollisionModel(iiwa)
    T = iiwa.fk(folded)
    psi, gc = iiwa.arm_angle(folded)
    f = feasible_set(iiwa, m, T, gc)
    assert f.limits.contains(psi, tol=1e-9)
    assert f.is_empty and f.blocker is not None and f.blocker.kind is BlockerKind.SELF
    assert f.blocker.names == ("iiwa_link_0", "iiwa_link_7")
    assert str(f.blocker) == "self-collision iiwa_link_0 / iiwa_link_7"


@pytest.mark.parametrize("free_everywhere", [False, True])
def test_feasible_is_limits_and_free_against_sampling(iiwa: Robot, free_everywhere: bool) -> None:
    """Membership on a grid agrees with IK + limits + clearance away from the boundaries."""
    post = Obstacle("post", "cylinder", pose=T_at(0.35, 0.25, 0.5), radius=0.06, length=1.0)
    m = CollisionModel(iiwa, [post], margin=0.02)
    rng = np.random.default_rng(4)
    checked = 0
    for _ in range(6):
        q = rng.uniform(iiwa.lower * 0.8, iiwa.upper * 0.8)
        T = iiwa.fk(q)
        for gc in GC.all():
            f = feasible_set(iiwa, m, T, gc, free_everywhere=free_everywhere)
            if f.limits.is_empty:
                continue
            qs = iiwa.ik(T, PSI, gc)
            ok = iiwa.within_limits(qs) & m.clearance_q(qs).free
            ends = np.array([e for a in f.feasible.intervals for e in a] or [99.0])
            away = np.min(np.abs(PSI[:, None] - ends[None, :]), axis=1) > 2e-4
            np.testing.assert_array_equal(f.feasible.contains(PSI)[away], ok[away])
            assert (f.feasible - f.limits).measure() == 0.0
            assert (f.blocker is None) == (not f.feasible.is_empty)
            checked += 1
    assert checked >= 10


def test_arc_midpoint_and_central_point() -> None:
    s = IntervalSet([(-3.0, -2.0), (0.0, 2.0), (3.0, math.pi), (-math.pi, -3.1)])
    assert s.arc_midpoint() == pytest.approx(1.0)  # (0, 2) is widest
    # near inside the middle half of (0, 2): itself; near 0.1: clamped to 0.5
    assert s.central_point(1.2) == pytest.approx(1.2)
    assert s.central_point(0.1) == pytest.approx(0.5)
    # near the arc across ±pi [3.0, -3.1] (width 0.2 - 2pi + 2pi ~ 0.18): its middle half
    mid_wrap = s.central_point(3.05)
    assert s.contains(mid_wrap) and abs(mid_wrap - 3.05) < 1e-12
    assert IntervalSet.full().central_point(0.3) == 0.3
    with pytest.raises(ValueError, match="empty"):
        IntervalSet.empty().arc_midpoint()


def test_clearance_reports_its_coal_queries(iiwa: Robot, monkeypatch: pytest.MonkeyPatch) -> None:
    post = Obstacle("post", "cylinder", pose=T_at(0.35, 0.25, 0.5), radius=0.06, length=1.0)
    m = CollisionModel(iiwa, [post], margin=0.02)
    q = np.random.default_rng(1).uniform(iiwa.lower * 0.8, iiwa.upper * 0.8, size=(20, 7))
    calls = [0]
    distance = coal.distance

    def counted(*args: Any) -> Any:
        calls[0] += 1
        return distance(*args)

    monkeypatch.setattr(coal, "distance", counted)  # the oracle: every coal query is counted
    c = m.clearance_q(q)
    assert c.n_queries == calls[0] > 0
