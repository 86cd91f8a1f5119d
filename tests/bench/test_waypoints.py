"""bench.waypoints: the waypoint grid along a Cartesian path."""

from __future__ import annotations

from bench.waypoints import waypoint_grid
from bench_scenes import DOWN, PI

from planner.core.poses import pose_from_xyz_rpy
from planner.planning.paths.spec import LinePath


def test_waypoint_grid_spacing() -> None:
    T0 = pose_from_xyz_rpy([0.4, -0.2, 0.4], DOWN)
    T1 = pose_from_xyz_rpy([0.4, 0.2, 0.4], DOWN)
    s = waypoint_grid(LinePath(T0, T1), step_m=0.01, step_rad=0.05)
    assert s.size == 41 and s[0] == 0.0 and s[-1] == 1.0
    T2 = pose_from_xyz_rpy([0.4, 0.2, 0.4], [PI, 0.0, 1.0])  # a 1 rad turn dominates
    assert waypoint_grid(LinePath(T0, T2), step_m=0.01, step_rad=0.01).size == 101
    assert waypoint_grid(LinePath(T0, T1), step_m=0.001, n_max=50).size == 50
