"""The margin objective: plan value and grid optimum against a brute-force bottleneck search."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from planner.app.pipeline import robot_for_scene
from planner.app.scene import load_scene
from planner.planning.maps.blocking import BlockedPathError
from planner.planning.objectives.objective import Objective
from planner.planning.search.types import SearchSettings
from planner.planning.strategies.follow import follow_path
from planner.planning.strategies.margin.lazy_dp import Budget
from planner.robot.ik import GC
from planner.sets.collision import CollisionModel

SCENES = Path(__file__).resolve().parents[3] / "configs" / "scenes"


def _problem(robot, col, path, obj, L, start_psi=None):  # type: ignore[no-untyped-def]
    """The PathProblem of the margin programmes (hard limits: the robot's)."""
    from planner.planning.strategies.problem import PathProblem

    settings = SearchSettings(max_dpsi_ds=L)
    return PathProblem(robot, col, path, settings, objective=obj, start_psi=start_psi)


def brute_force(robot, col, path, gcs, obj, L, joint_margin=0.0):
    """Bottleneck DP on a 1 deg x 1 % grid, written independently of planner.planning."""
    s = np.linspace(0, 1, 101)
    psi = np.radians(np.arange(-180, 180) + 0.5)
    w = math.floor(L * 0.01 / math.radians(1.0) + 1e-9)
    best = -np.inf
    lo, hi = robot.lower + joint_margin, robot.upper - joint_margin
    for g in gcs:
        poses = path.pose(s)
        m = np.full((s.size, psi.size), -np.inf)
        for k, T in enumerate(poses):
            q = robot.ik_batch(np.repeat(T[None], psi.size, 0), psi, g, on_unreachable="nan")
            ok = np.all(np.isfinite(q), axis=1)
            if not ok.any():
                continue
            qq = q[ok]
            d = np.minimum(qq - lo, hi - qq).min(axis=1)
            cl = col.clearance_q(qq)
            v = np.minimum(
                (d + joint_margin) / obj.joint_scale,
                (cl.obstacle_distance - col.margin) / obj.clearance_scale,
            )
            v[(d < 0) | ~cl.free] = -np.inf
            m[k, ok] = v
        V = m[0]
        for k in range(1, s.size):
            win = np.max([np.roll(V, r) for r in range(-w, w + 1)], axis=0)
            V = np.minimum(m[k], win)
        best = max(best, float(V.max()))
    return best


@pytest.mark.parametrize(
    "name",
    [
        "paper_fig27",
        # all eight configurations each: the brute force alone is ~290,000 coal queries
        pytest.param("default", marks=pytest.mark.slow),
        pytest.param("tabletop", marks=pytest.mark.slow),
        pytest.param("shelf", marks=pytest.mark.slow),
        pytest.param("mesh_bin", marks=pytest.mark.slow),
    ],
)
def test_plan_value_against_brute_force(name):
    scene = load_scene(SCENES / f"{name}.yaml")
    robot = robot_for_scene(scene)
    col = CollisionModel.from_scene(scene, robot)
    path = scene.task.path.build()
    gcs = (GC.coerce(scene.task.gc),) if scene.task.gc is not None else GC.all()
    obj = Objective()
    settings = SearchSettings(max_dpsi_ds=scene.planner.max_dpsi_ds, s_resolution=0.01)
    fol = follow_path(robot, col, path, settings, gcs=gcs, objective=obj)
    opt = brute_force(robot, col, path, gcs, obj, settings.max_dpsi_ds)
    assert opt > 0
    assert fol.objective_value >= 0.8 * opt
    assert fol.objective_optimum <= opt + 1e-9  # the corridor never adds grid paths
    assert fol.objective_optimum >= 0.95 * opt


def test_joint_margin_is_kept_at_every_joint_path_sample():
    scene = load_scene(SCENES / "paper_fig27.yaml")
    robot = robot_for_scene(scene)
    col = CollisionModel.from_scene(scene, robot)
    path = scene.task.path.build()
    settings = SearchSettings(s_resolution=0.01)
    gcs = (GC(1, 1, -1),)
    free = follow_path(robot, col, path, settings, gcs=gcs, objective=Objective(type="length"))
    d_free = np.minimum(free.q - robot.lower, robot.upper - free.q).min()
    margin = 0.05
    fol = follow_path(robot, col, path, settings, gcs=gcs, joint_margin=margin)
    assert np.all(fol.q >= robot.lower + margin - 1e-9)
    assert np.all(fol.q <= robot.upper - margin + 1e-9)
    # a margin the path cannot keep (joint 4 is within 0.15 rad of its limit somewhere on
    # every path) is refused, naming the joint
    with pytest.raises(BlockedPathError, match=r"joint limits \(joint 4\)"):
        follow_path(robot, col, path, settings, gcs=gcs, joint_margin=0.15)
    assert d_free >= 0.0


@pytest.mark.parametrize(
    ("extra", "field"),
    [
        ({"planner": {"objective": {"type": "speed"}}}, "planner.objective.type"),
        ({"planner": {"objective": {"joint_scale": -1}}}, "planner.objective.joint_scale"),
        ({"planner": {"objective": {"typo": 1}}}, "planner.objective"),
        ({"limits": {"joint_margin": -0.1}}, "limits.joint_margin"),
    ],
)
def test_scene_objective_and_joint_margin_are_validated(extra, field):
    from planner.app.scene import parse_scene
    from planner.errors import SceneError

    data = {"task": {"goal": {"xyz": [0.5, 0, 0.5]}}, **extra}
    with pytest.raises(SceneError) as info:
        parse_scene(data, SCENES)
    assert info.value.field.startswith(field)


def test_scene_objective_parsed():
    from planner.app.scene import parse_scene

    data = {
        "task": {"goal": {"xyz": [0.5, 0, 0.5]}},
        "planner": {"objective": {"type": "length"}},
        "limits": {"joint_margin": 0.1},
    }
    scene = parse_scene(data, SCENES)
    assert Objective(*scene.planner.objective).type == "length"
    assert scene.limits.joint_margin == 0.1
    assert Objective(*parse_scene({"task": data["task"]}, SCENES).planner.objective) == Objective()


def _fig27():
    scene = load_scene(SCENES / "paper_fig27.yaml")
    robot = robot_for_scene(scene)
    col = CollisionModel.from_scene(scene, robot)
    return scene, robot, col, scene.task.path.build(), GC(1, 1, -1)


def test_map_free_lazy_programme_equals_brute_force():
    """The lazy programme over the whole grid (no map) has the brute force's value exactly,
    asking fewer clearances than the grid has states; stopped by a budget it is incomplete with
    a value that bounds the optimum from above."""
    from planner.planning.strategies.margin.bottleneck import grid_bottleneck

    scene, robot, col, path, g = _fig27()
    obj = Objective()
    L = scene.planner.max_dpsi_ds
    opt = brute_force(robot, col, path, (g,), obj, L)
    lazy = grid_bottleneck(_problem(robot, col, path, obj, L), g)
    assert lazy.complete and lazy.value == pytest.approx(opt, abs=1e-12)
    assert lazy.n_states < 101 * 360
    part = grid_bottleneck(
        _problem(robot, col, path, obj, L), g, budget=Budget(max_evaluations=2000)
    )
    assert not part.complete and part.n_states <= 2000 and part.value >= opt
    # the margins it did evaluate are exact
    known = np.isfinite(part.values)
    s, psi = np.meshgrid(part.s, part.grid_psi, indexing="ij")
    q = robot.ik_batch(path.pose(s[known]), psi[known], g, on_unreachable="nan")
    from planner.planning.objectives.objective import state_margins

    assert np.allclose(state_margins(robot, col, q, obj), part.values[known], atol=1e-12)


def test_corridor_programme_reuses_prior_margins():
    from planner.planning.maps.connectivity import analyse_connectivity
    from planner.planning.maps.feasibility import build_feasibility_map
    from planner.planning.strategies.margin.bottleneck import bottleneck_dp, grid_bottleneck

    scene, robot, col, path, g = _fig27()
    obj = Objective()
    L = scene.planner.max_dpsi_ds
    con, fmap = analyse_connectivity(build_feasibility_map(robot, path, g, col), L)
    pb = _problem(robot, col, path, obj, L)
    plain = bottleneck_dp(pb, fmap, con)
    part = grid_bottleneck(pb, g, budget=Budget(max_evaluations=2000))
    reused = bottleneck_dp(pb, fmap, con, prior=part.values, prior_bounds=part.bounds)
    assert reused.value == plain.value and reused.n_states <= plain.n_states
    alone = bottleneck_dp(pb, fmap, con, prior=part.values)  # the margins without the bounds
    assert alone.value == plain.value
    # given what the corridor programme asked and bounded, it asks nothing again
    again = bottleneck_dp(pb, fmap, con, prior=plain.values, prior_bounds=plain.bounds)
    assert again.value == plain.value and again.n_states == 0


def test_grid_candidate_plan_is_valid_at_every_joint_path_sample():
    """tabletop: planned from the grid candidate with no map; every joint-path sample is within
    the limits and collision-free (coal, independently of the check), with the objective kept."""
    scene = load_scene(SCENES / "tabletop.yaml")
    robot = robot_for_scene(scene)
    col = CollisionModel.from_scene(scene, robot)
    path = scene.task.path.build()
    settings = SearchSettings(max_dpsi_ds=scene.planner.max_dpsi_ds)
    fol = follow_path(robot, col, path, settings, objective=Objective())
    assert fol.psi_path.planner_name == "grid candidate" and fol.maps == {}
    assert np.all(fol.q >= robot.lower) and np.all(fol.q <= robot.upper)
    assert np.all(col.clearance_q(fol.q).free)
    for i in range(0, fol.s.size, 25):  # the tool on the path (Pinocchio FK)
        assert np.allclose(robot.fk(fol.q[i]), path.pose(float(fol.s[i])), atol=1e-9)
    assert fol.objective_value >= 0.8 * fol.objective_optimum > 0


def _all_grid_paths(k_n: int, n: int, w: int) -> np.ndarray:
    """Every path of cells (one per row, each step within w on the circle): (P, k_n)."""
    paths = np.arange(n, dtype=np.int64)[:, None]
    for _ in range(k_n - 1):
        steps = np.arange(-w, w + 1)
        nxt = (paths[:, -1:] + steps[None, :]) % n
        paths = np.concatenate([np.repeat(paths, steps.size, axis=0), nxt.reshape(-1, 1)], axis=1)
    return paths


def test_grid_optimum_across_pi_is_one_continuous_psi_path() -> None:
    """Test gap: a grid optimum whose Ψ crosses ±π (cells 10, 11, 0, 1 of 12 and back), checked
    against an exact search over every grid path; its Ψ(s) must step by at most w cells, with
    no 2π jump where the cells wrap (a step taken without wrapping would be 11 cells)."""
    from planner.planning.strategies.margin.bottleneck import _result, lattice
    from planner.planning.strategies.margin.lazy_dp import lazy_bottleneck

    lat = lattice(0.1, math.radians(30.0), 6.0)  # 11 rows, 12 cells of 30°, w = 1
    k_n, n = lat.s.size, lat.grid.size
    assert (k_n, n, lat.w) == (11, 12, 1)
    rng = np.random.default_rng(7)
    m = rng.uniform(0.0, 1.0, (k_n, n))
    band = np.array([9, 10, 11, 0, 1, 2, 1, 0, 11, 10, 11])  # high values along the wrap
    m[np.arange(k_n), band] = 1.5 + 0.1 * rng.random(k_n)
    paths = _all_grid_paths(k_n, n, lat.w)
    assert paths.shape == (n * 3 ** (k_n - 1), k_n)
    values = m[np.arange(k_n)[None, :], paths].min(axis=1)
    best = paths[int(np.argmax(values))]
    assert np.array_equal(best, band) and np.sum(values == values.max()) == 1  # the premise

    res = lazy_bottleneck(m, lambda r, c: m[r, c], lat.w)
    b = _result(GC(1, 1, 1), res, lat.s, lat.grid, lat.cell, res.values)
    assert b.value == pytest.approx(float(values.max()), abs=0.0)
    wrapped = (b.psi + np.pi) % (2 * np.pi) - np.pi
    np.testing.assert_allclose(wrapped, lat.grid[band], atol=1e-12)
    assert np.max(np.abs(np.diff(b.psi))) <= lat.w * lat.cell + 1e-12
    assert abs(b.psi[3] - b.psi[2]) == pytest.approx(lat.cell, abs=1e-12)  # 11 -> 0: one cell
