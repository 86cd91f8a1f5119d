"""Tests for planning.paths.spec: arc length, endpoints, slerp, vectorisation, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from planner.core.poses import pose_from_xyz_rpy, rotation_distance, rpy_to_matrix, slerp
from planner.errors import InputError, SceneError
from planner.planning.paths.spec import (
    ROTATION_WEIGHT_M_PER_RAD,
    CartesianPath,
    CirclePath,
    EllipsePath,
    LinePath,
    PathInputError,
    PathSpec,
    WaypointsPath,
    build_path,
)

R_DOWN = rpy_to_matrix([math.pi, 0.0, 0.0])


def make_paths() -> dict[str, CartesianPath]:
    return {
        "line": LinePath(
            pose_from_xyz_rpy([0.5, -0.2, 0.3], [math.pi, 0.0, 0.0]),
            pose_from_xyz_rpy([0.4, 0.3, 0.6], [2.5, 0.4, -0.7]),
        ),
        "circle": CirclePath([0.5, 0.0, 0.4], [0.3, -0.2, 1.0], 0.12, (1.0, -2.5), R_DOWN),
        # the paper's ellipse (eq. 41), here a circle of radius 0.2 in the x = 0.3 plane
        "paper_ellipse": EllipsePath([0.3, 0.2, 0.4], [[0, 0.2, 0], [0, 0, 0.2]]),
        "ellipse": EllipsePath(
            [0.55, 0.0, 0.5], [[0.05, 0.25, 0.0], [0.0, 0.05, 0.08]], (-2.0, 2.5), R_DOWN
        ),
        "waypoints": WaypointsPath(
            [
                pose_from_xyz_rpy([0.5, 0.0, 0.5], [math.pi, 0, 0]),
                pose_from_xyz_rpy([0.5, 0.2, 0.5], [math.pi, 0, 0.5]),
                pose_from_xyz_rpy([0.6, 0.2, 0.3], [math.pi, 0.3, 0.5]),
                pose_from_xyz_rpy([0.6, -0.1, 0.3], [math.pi, 0.3, -0.5]),
            ]
        ),
    }


PATHS = make_paths()
NAMES = sorted(PATHS)


def ellipse_speed(u: np.ndarray, v: np.ndarray, a: float) -> float:
    return float(np.linalg.norm(-u * math.sin(a) + v * math.cos(a)))


@pytest.mark.parametrize("name", NAMES)
def test_speed_is_constant_and_equals_length(name: str) -> None:
    path = PATHS[name]
    rng = np.random.default_rng(0)
    s = rng.uniform(1e-3, 1 - 1e-3, 200)
    if isinstance(path, WaypointsPath):  # keep finite differences inside one segment
        s = s[np.min(np.abs(s[:, None] - path.breaks[None, :]), axis=1) > 1e-4]
    h = 1e-6
    fd = (path.position(s + h) - path.position(s - h)) / (2 * h)
    speed = np.linalg.norm(fd, axis=1)
    np.testing.assert_allclose(speed, path.length, rtol=1e-5)
    # analytic tangent agrees with the finite difference, and has norm = length
    np.testing.assert_allclose(path.tangent(s), fd, atol=1e-5 * path.length)
    np.testing.assert_allclose(np.linalg.norm(path.tangent(s), axis=1), path.length, rtol=1e-12)


@pytest.mark.parametrize("name", NAMES)
def test_position_is_continuous(name: str) -> None:
    path = PATHS[name]
    s = np.linspace(0.0, 1.0, 20001)
    steps = np.linalg.norm(np.diff(path.position(s), axis=0), axis=1)
    # Lipschitz bound |p(s2) - p(s1)| <= L |s2 - s1| (no jumps) and no stalls
    assert steps.max() <= path.length * (s[1] - s[0]) * (1 + 1e-6)
    if isinstance(path, WaypointsPath):  # a step across a corner is a shorter chord
        inside = np.searchsorted(path.breaks, s[:-1], "right") == np.searchsorted(
            path.breaks, s[1:], "right"
        )
        steps = steps[inside]
    assert steps.min() >= path.length * (s[1] - s[0]) * (1 - 1e-3)
    # orientation is continuous too
    R = path.rotation(s)
    assert rotation_distance(R[:-1], R[1:]).max() < 1e-3


@pytest.mark.parametrize("name", NAMES)
def test_tangent_is_the_derivative_of_the_position(name: str) -> None:
    """Oracle: central finite differences of `position` (h = 1e-6), away from waypoints."""
    path = PATHS[name]
    s = np.linspace(0.01, 0.99, 57)
    if isinstance(path, WaypointsPath):
        s = s[np.min(np.abs(s[:, None] - np.asarray(path.breaks)[None, :]), axis=1) > 1e-4]
    h = 1e-6
    fd = (path.position(s + h) - path.position(s - h)) / (2 * h)
    np.testing.assert_allclose(path.tangent(s), fd, atol=1e-6 * max(1.0, path.length))


@pytest.mark.parametrize("name", NAMES)
def test_vectorised_shapes(name: str) -> None:
    """The shape contract of scalar and array s (one code path: the values are checked by the
    oracles of the other tests; here only that both forms and grids give the same rows)."""
    path = PATHS[name]
    s = np.array([0.0, 0.1, 0.37, 0.5, 0.93, 1.0])
    P = path.pose(s)
    assert P.shape == (6, 4, 4)
    assert path.position(s).shape == (6, 3)
    assert path.rotation(s).shape == (6, 3, 3)
    assert path.tangent(s).shape == (6, 3)
    for k, sk in enumerate(s):
        T = path.pose(float(sk))
        assert T.shape == (4, 4)
        np.testing.assert_allclose(P[k], T, atol=1e-15)
        np.testing.assert_allclose(path.position(sk), T[:3, 3], atol=1e-15)
        np.testing.assert_allclose(path.rotation(sk), T[:3, :3], atol=1e-15)
        np.testing.assert_allclose(path.tangent(sk), path.tangent(s)[k], atol=1e-15)
    np.testing.assert_array_equal(P[:, 3], np.broadcast_to([0, 0, 0, 1], (6, 4)))
    grid = path.pose(s.reshape(2, 3))
    assert grid.shape == (2, 3, 4, 4)
    np.testing.assert_allclose(grid.reshape(6, 4, 4), P, atol=1e-15)


def test_line_endpoints_and_slerp() -> None:
    T0 = pose_from_xyz_rpy([0.5, -0.2, 0.3], [math.pi, 0.0, 0.0])
    T1 = pose_from_xyz_rpy([0.4, 0.3, 0.6], [2.5, 0.4, -0.7])
    line = LinePath(T0, T1)
    np.testing.assert_allclose(line.pose(0.0), T0, atol=1e-15)
    np.testing.assert_allclose(line.pose(1.0), T1, atol=1e-12)
    np.testing.assert_allclose(line.start_pose, T0, atol=1e-15)
    assert abs(line.length - np.linalg.norm(T1[:3, 3] - T0[:3, 3])) < 1e-15
    s = np.linspace(0, 1, 9)
    np.testing.assert_allclose(line.rotation(s), slerp(T0[:3, :3], T1[:3, :3], s), atol=1e-14)
    theta = rotation_distance(T0[:3, :3], T1[:3, :3])
    np.testing.assert_allclose(
        rotation_distance(T0[:3, :3], line.rotation(s)), s * theta, atol=1e-12
    )
    np.testing.assert_allclose(line.position(0.25), 0.75 * T0[:3, 3] + 0.25 * T1[:3, 3], atol=1e-15)


def test_line_pure_rotation() -> None:
    T0 = pose_from_xyz_rpy([0.5, 0.0, 0.3], [0.0, 0.0, 0.0])
    T1 = pose_from_xyz_rpy([0.5, 0.0, 0.3], [0.0, 0.0, 1.2])
    line = LinePath(T0, T1)
    assert line.length == 0.0
    np.testing.assert_array_equal(line.tangent([0.2, 0.8]), np.zeros((2, 3)))
    # s proportional to the rotation angle
    np.testing.assert_allclose(rotation_distance(T0[:3, :3], line.rotation(0.25)), 0.3, atol=1e-14)


def test_circle_frame_endpoints_and_direction() -> None:
    c = CirclePath([0.1, 0.2, 0.3], [0, 0, 2.0], 0.1, (0.0, math.pi / 2))
    np.testing.assert_allclose(c.u, [1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(c.v, [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(c.position(0.0), [0.2, 0.2, 0.3], atol=1e-15)
    np.testing.assert_allclose(c.position(1.0), [0.1, 0.3, 0.3], atol=1e-15)  # counter-clockwise
    assert abs(c.length - 0.1 * math.pi / 2) < 1e-15
    np.testing.assert_allclose(c.angle([0.0, 0.5, 1.0]), [0.0, math.pi / 4, math.pi / 2])
    # normal along x: the start direction falls back to the projection of y
    cx = CirclePath([0, 0, 0], [-1.0, 0, 0], 0.2)
    np.testing.assert_allclose(cx.u, [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(cx.v, np.cross([-1.0, 0, 0], [0, 1, 0]), atol=1e-15)
    # general normal: u is the normalised projection of x, (u, v, n) right-handed orthonormal
    g = PATHS["circle"]
    assert isinstance(g, CirclePath)
    proj = np.array([1.0, 0, 0]) - g.normal * g.normal[0]
    np.testing.assert_allclose(g.u, proj / np.linalg.norm(proj), atol=1e-15)
    np.testing.assert_allclose(np.cross(g.u, g.v), g.normal, atol=1e-15)
    dist = np.linalg.norm(g.position(np.linspace(0, 1, 50)) - g.center, axis=1)
    np.testing.assert_allclose(dist, g.radius, atol=1e-15)
    np.testing.assert_allclose(g.rotation([0.0, 0.7]), np.stack([R_DOWN, R_DOWN]), atol=1e-15)
    assert abs(g.length - 0.12 * 3.5) < 1e-15


def test_ellipse_arc_length_against_quadrature() -> None:
    for name in ("ellipse", "paper_ellipse"):
        e = PATHS[name]
        assert isinstance(e, EllipsePath)
        u, v = e.axes
        a0, a1 = e.angles

        def speed(a: float, u: np.ndarray = u, v: np.ndarray = v) -> float:
            return ellipse_speed(u, v, a)

        total = quad(speed, a0, a1, epsabs=1e-13, epsrel=1e-12, limit=500)[0]
        assert abs(e.length - total) < 1e-10
        rng = np.random.default_rng(1)
        for a in rng.uniform(a0, a1, 15):
            sigma = quad(speed, a0, a, epsabs=1e-13, epsrel=1e-12, limit=500)[0]
            p_true = e.center + u * math.cos(a) + v * math.sin(a)
            assert np.linalg.norm(e.position(sigma / total) - p_true) < 1e-9
            assert abs(e.angle(sigma / total) - a) < 1e-8
    paper = PATHS["paper_ellipse"]
    assert abs(paper.length - 2 * math.pi * 0.2) < 1e-12
    np.testing.assert_allclose(paper.position(0.0), [0.3, 0.0, 0.4], atol=1e-15)
    np.testing.assert_allclose(paper.position(1.0), [0.3, 0.0, 0.4], atol=1e-12)


def test_ellipse_eccentric_and_reversed() -> None:
    u, v = np.array([0.4, 0.0, 0.0]), np.array([0.0, 0.004, 0.0])
    e = EllipsePath([0, 0, 0], [u, v], (math.pi, -math.pi / 3))
    total = quad(lambda a: ellipse_speed(u, v, a), -math.pi / 3, math.pi, epsabs=1e-14, limit=500)[
        0
    ]
    assert abs(e.length - total) < 1e-10
    np.testing.assert_allclose(e.position(0.0), -u, atol=1e-15)
    p_end = u * math.cos(-math.pi / 3) + v * math.sin(-math.pi / 3)
    np.testing.assert_allclose(e.position(1.0), p_end, atol=1e-12)
    a = 0.3
    sigma = quad(lambda x: ellipse_speed(u, v, x), a, math.pi, epsabs=1e-14, limit=500)[0]
    assert np.linalg.norm(e.position(sigma / total) - (u * math.cos(a) + v * math.sin(a))) < 1e-9


@settings(deadline=None, max_examples=25)
@given(
    st.lists(st.floats(-0.5, 0.5), min_size=6, max_size=6),
    st.floats(-3.0, 3.0),
    st.floats(0.3, 6.0),
)
def test_ellipse_speed_property(ax: list[float], a0: float, span: float) -> None:
    u, v = np.array(ax[:3]), np.array(ax[3:])
    nu, nv = np.linalg.norm(u), np.linalg.norm(v)
    assume(min(nu, nv) > 0.02 and np.linalg.norm(np.cross(u, v)) > 0.05 * nu * nv)
    e = EllipsePath([0.0, 0.0, 0.0], [u, v], (a0, a0 + span))
    s = np.linspace(0.02, 0.98, 40)
    h = 1e-6
    speed = np.linalg.norm(e.position(s + h) - e.position(s - h), axis=1) / (2 * h)
    np.testing.assert_allclose(speed, e.length, rtol=1e-5)


def test_waypoints_endpoints_breaks_and_slerp() -> None:
    w = PATHS["waypoints"]
    assert isinstance(w, WaypointsPath)
    seg = np.linalg.norm(np.diff(w.poses[:, :3, 3], axis=0), axis=1)
    assert abs(w.length - seg.sum()) < 1e-15
    np.testing.assert_allclose(w.breaks, np.concatenate([[0], np.cumsum(seg)]) / seg.sum())
    np.testing.assert_allclose(w.pose(w.breaks), w.poses, atol=1e-12)
    # inside a segment: linear position, slerped orientation
    i, u = 2, 0.3
    s = w.breaks[i] + u * (w.breaks[i + 1] - w.breaks[i])
    Ti, Tj = w.poses[i], w.poses[i + 1]
    np.testing.assert_allclose(w.position(s), (1 - u) * Ti[:3, 3] + u * Tj[:3, 3], atol=1e-15)
    np.testing.assert_allclose(w.rotation(s), slerp(Ti[:3, :3], Tj[:3, :3], u), atol=1e-14)


def test_waypoints_rotation_only_segment() -> None:
    poses = [
        pose_from_xyz_rpy([0, 0, 0], [0, 0, 0]),
        pose_from_xyz_rpy([0.2, 0, 0], [0, 0, 0]),
        pose_from_xyz_rpy([0.2, 0, 0], [0, 0, 1.0]),  # turn in place by 1 rad
        pose_from_xyz_rpy([0.2, 0.3, 0], [0, 0, 1.0]),
    ]
    w = WaypointsPath(poses)
    weights = np.array([0.2, ROTATION_WEIGHT_M_PER_RAD * 1.0, 0.3])
    np.testing.assert_allclose(w.breaks, np.concatenate([[0], np.cumsum(weights)]) / weights.sum())
    assert abs(w.length - 0.5) < 1e-15
    mid = 0.5 * (w.breaks[1] + w.breaks[2])
    np.testing.assert_array_equal(w.tangent(mid), np.zeros(3))
    np.testing.assert_allclose(w.position(mid), [0.2, 0, 0], atol=1e-15)
    assert abs(rotation_distance(np.eye(3), w.rotation(mid)) - 0.5) < 1e-12
    # translating segments move at the weighted total speed
    np.testing.assert_allclose(np.linalg.norm(w.tangent(0.1)), weights.sum(), rtol=1e-12)
    heavier = WaypointsPath(poses, rotation_weight=1.0)
    assert heavier.breaks[2] - heavier.breaks[1] > w.breaks[2] - w.breaks[1]


def test_s_validation() -> None:
    line = PATHS["line"]
    with pytest.raises(InputError, match=r"s: path parameter must be in \[0, 1\]"):
        line.pose(1.01)
    with pytest.raises(InputError, match="s: path parameter must be in"):
        line.position(np.array([0.5, -0.1]))
    with pytest.raises(InputError, match="finite"):
        line.pose(np.nan)
    np.testing.assert_allclose(line.pose(1.0 + 1e-12), line.pose(1.0))


@pytest.mark.parametrize(
    ("factory", "key", "message"),
    [
        (lambda: CirclePath([0, 0, 0], [0, 0, 1], 0.0), "radius", "must be > 0"),
        (lambda: CirclePath([0, 0, 0], [0, 0, 1], -0.1), "radius", "must be > 0"),
        (lambda: CirclePath([0, 0, 0], [0, 0, 0], 0.1), "normal", "nonzero"),
        (lambda: CirclePath([0, 0, 0], [0, 0, 1], 0.1, (1.0, 1.0)), "angles", "must differ"),
        (lambda: CirclePath([0, 0], [0, 0, 1], 0.1), "center", "expected 3 numbers"),
        (lambda: EllipsePath([0, 0, 0], [[1, 0, 0], [2, 0, 0]]), "axes", "not be parallel"),
        (lambda: EllipsePath([0, 0, 0], [[0, 0, 0], [0, 1, 0]]), "axes[0]", "nonzero"),
        (lambda: EllipsePath([0, 0, 0], [[1, 0, 0]]), "axes", "two 3-vectors"),
        (lambda: EllipsePath([0, 0, 0], [[1, 0, 0], [0, 1, 0]], (2, 2)), "angles", "differ"),
        (lambda: LinePath(np.eye(4), np.eye(4)), "to", "must differ"),
        (lambda: LinePath(np.eye(4), 2 * np.eye(4)), "to", "last row"),
        (lambda: LinePath(np.eye(3), np.eye(4)), "from", "(4, 4)"),
        (lambda: WaypointsPath([np.eye(4)]), "poses", "at least 2"),
        (lambda: WaypointsPath([np.eye(4), np.eye(4)]), "poses[1]", "same pose as poses[0]"),
    ],
)
def test_constructor_errors(factory: object, key: str, message: str) -> None:
    with pytest.raises(PathInputError, match=re_escape(message)) as info:
        factory()  # type: ignore[operator]
    assert info.value.key == key
    assert str(info.value).startswith(f"{key}: ")


def re_escape(text: str) -> str:
    import re

    return re.escape(text)


def test_line_rejects_non_rotation() -> None:
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, 1.0, -1.0])
    with pytest.raises(PathInputError, match="determinant") as info:
        LinePath(np.eye(4), T)
    assert info.value.key == "to"


def test_immutable() -> None:
    for path in PATHS.values():
        with pytest.raises(AttributeError):
            path.length = 3.0  # type: ignore[misc]
    e = PATHS["ellipse"]
    assert isinstance(e, EllipsePath)
    with pytest.raises(ValueError, match="read-only"):
        e.center[0] = 1.0


def test_build_path_variants() -> None:
    spec = {
        "type": "ellipse",
        "center": [0.55, 0.0, 0.5],
        "axes": [[0, 0.2, 0], [0, 0, 0.15]],
        "orientation": {"rpy": [math.pi, 0, 0]},
    }
    path = build_path(spec)
    assert isinstance(path, EllipsePath)
    assert path.angles == (-math.pi, math.pi)
    np.testing.assert_allclose(path.orientation, R_DOWN, atol=1e-15)
    assert build_path(path) is path
    ps = PathSpec("circle", {"center": [0, 0, 0], "normal": [0, 0, 1], "radius": 0.1})
    built = build_path(ps)
    assert isinstance(built, CirclePath) and built is ps.build() and built is ps.path
    with pytest.raises(SceneError) as info:
        build_path({"type": "circle", "center": [0, 0, 0], "normal": [0, 0, 1], "radius": -1})
    assert info.value.field == "path.radius"
    with pytest.raises(SceneError) as info:
        build_path({"type": "spiral"}, field="task.path")
    assert info.value.field == "task.path.type"
    with pytest.raises(InputError, match="unknown path type"):
        PathSpec("spiral", {})
    with pytest.raises(InputError, match="expected a PathSpec"):
        build_path(3)  # type: ignore[arg-type]
