"""Witness bounds on the (s, Ψ) grid: never below the exact margins, and the lazy programmes
that use them equal to full evaluation."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from planner.app.pipeline import robot_for_scene
from planner.app.scene import load_scene
from planner.planning.objectives.objective import Objective, joint_margins, state_margins
from planner.planning.search.types import SearchSettings
from planner.planning.strategies.margin.bottleneck import (
    grid_bottleneck,
    grid_joints,
    lattice,
    start_cell,
)
from planner.planning.strategies.margin.estimate import estimate_bottleneck
from planner.planning.strategies.margin.lazy_dp import dp_solve
from planner.planning.strategies.margin.witness import WitnessGrid
from planner.robot.ik import GC
from planner.sets.collision import CollisionModel

ROOT = Path(__file__).resolve().parents[3]
SCENES = ROOT / "configs" / "scenes"
PATH_SCENES = ["default", "mesh_bin", "paper_fig27", "shelf", "tabletop"]


def _problem(robot, col, path, obj, L, start_psi=None):  # type: ignore[no-untyped-def]
    """The PathProblem of the margin programmes (hard limits: the robot's)."""
    from planner.planning.strategies.problem import PathProblem

    settings = SearchSettings(max_dpsi_ds=L)
    return PathProblem(robot, col, path, settings, objective=obj, start_psi=start_psi)


def _scene(name):
    scene = load_scene(SCENES / f"{name}.yaml")
    robot = robot_for_scene(scene)
    return scene, robot, CollisionModel.from_scene(scene, robot), scene.task.path.build()


@pytest.mark.parametrize("name", PATH_SCENES)
def test_tightened_bounds_never_below_the_exact_margins(name):
    """Every shipped path scene, two configurations: after some states are evaluated and their
    witnesses applied, every bound is >= the exact margin of its state (state_margins), the
    states called infeasible are infeasible, and the witnesses did lower many bounds below
    the joint term."""
    scene, robot, col, path = _scene(name)
    obj = Objective()
    s, grid, _, _ = lattice(0.01, math.radians(1.0), scene.planner.max_dpsi_ds)
    s = s[:16]  # s in [0, 0.15]: 16 x 360 states
    eligible = np.ones((s.size, grid.size), dtype=bool)
    rng = np.random.default_rng(11)
    lowered = 0
    for gc in (GC(1, 1, 1), GC(-1, 1, -1)):
        q = grid_joints(robot, path, gc, s, grid, eligible)
        exact = state_margins(robot, col, q, obj).reshape(s.size, grid.size)
        upper = joint_margins(robot, q, obj).reshape(s.size, grid.size)
        vals, done = upper.copy(), np.isneginf(upper)
        wg = WitnessGrid(robot, col, obj, q, vals.shape, reach_rows=3, reach_cells=20)
        for _ in range(4):
            r, c = np.nonzero(~done & (rng.random(vals.shape) < 0.02))
            vals[r, c] = wg.exact(r, c)
            assert np.array_equal(vals[r, c], exact[r, c])
            done[r, c] = True
            wg.tighten(r, c, vals, done)
        open_ = ~np.isneginf(upper)
        assert np.all(vals[open_] >= exact[open_] - 1e-12)
        assert np.all(np.isneginf(exact[done]) | (vals[done] == exact[done]))
        lowered += int(np.count_nonzero(vals[open_ & ~done] < upper[open_ & ~done] - 1e-9))
    assert wg.n_lowered > 0 and lowered > 500


@pytest.mark.parametrize("name", PATH_SCENES)
def test_lazy_coarse_estimate_equals_full_evaluation(name):
    """The lazily solved coarse estimate has the value of the programme with every coarse
    margin evaluated (one batch, as the estimate was computed before), for all eight
    configurations of every shipped path scene."""
    scene, robot, col, path = _scene(name)
    obj = Objective()
    L = scene.planner.max_dpsi_ds
    s, grid, _, w = lattice(0.05, math.radians(5.0), L)
    n = grid.size
    for gc in GC.all():
        q = robot.ik_batch(path.pose(np.repeat(s, n)), np.tile(grid, s.size), gc,
                           on_unreachable="nan")  # fmt: skip
        m = state_margins(robot, col, q, obj).reshape(s.size, n)
        for start_psi in (None, 0.4):
            ref, _ = dp_solve(m, w, start_cell(grid, start_psi))
            got = estimate_bottleneck(_problem(robot, col, path, obj, L, start_psi), gc)
            assert got == ref


def _brute(robot, col, path, gc, obj, L):
    s, grid, _, w = lattice(0.01, math.radians(1.0), L)
    q = grid_joints(robot, path, gc, s, grid, np.ones((s.size, grid.size), dtype=bool))
    m = state_margins(robot, col, q, obj).reshape(s.size, grid.size)
    return dp_solve(m, w)[0]


@pytest.mark.parametrize(
    ("name", "gc"),
    [
        ("default", GC(-1, -1, -1)),
        pytest.param("tabletop", GC(1, 1, 1), marks=pytest.mark.slow),
        pytest.param("mesh_bin", GC(1, 1, 1), marks=pytest.mark.slow),
        pytest.param("shelf", GC(1, 1, 1), marks=pytest.mark.slow),
    ],
)
def test_map_free_programme_with_witnesses_equals_full_evaluation(name, gc):
    """The fine lazy programme (witness bounds) has the full grid's optimum exactly, asking
    far fewer clearances than the grid has states."""
    scene, robot, col, path = _scene(name)
    obj = Objective()
    L = scene.planner.max_dpsi_ds
    lazy = grid_bottleneck(_problem(robot, col, path, obj, L), gc)
    assert lazy.complete
    assert lazy.value == _brute(robot, col, path, gc, obj, L)
    assert lazy.n_states < 101 * 360 // 4


@pytest.mark.parametrize("name", ["default", "shelf"])
def test_best_first_ranking_is_the_sorted_estimates(name):
    """CoarseRanking yields the configurations in the stable order of their exact estimates,
    skipping those at or below a floor, and needs fewer coarse states than all estimates."""
    from planner.planning.strategies.margin.estimate import CoarseRanking

    scene, robot, col, path = _scene(name)
    obj = Objective()
    L = scene.planner.max_dpsi_ds
    gcs = list(GC.all())
    est = {g: estimate_bottleneck(_problem(robot, col, path, obj, L), g) for g in gcs}
    want = sorted(gcs, key=lambda g: -est[g])
    full = CoarseRanking(_problem(robot, col, path, obj, L), gcs)
    got: list[GC] = []
    while (g := full.next(set(got))) is not None:
        assert full.known(g) and full.exact(g) == est[g]
        got.append(g)
    assert got == want
    floor = sorted(est.values())[len(est) // 2]  # the median estimate
    part = CoarseRanking(_problem(robot, col, path, obj, L), gcs)
    got = []
    while (g := part.next(set(got), floor)) is not None:
        got.append(g)
    assert got == [g for g in want if est[g] > floor]
    assert all(part.upper(g) >= est[g] for g in gcs)
    assert part.n_evaluated < full.n_evaluated
    single = CoarseRanking(_problem(robot, col, path, obj, L), gcs[:1])
    assert single.next(set()) == gcs[0] and single.exact(gcs[0]) == math.inf
    assert single.n_evaluated == 0


@pytest.mark.parametrize("name", ["default", "tabletop"])
def test_coarse_witnesses_seed_the_fine_programme(name):
    """Seeded with the coarse estimate's witnesses, the fine programme has the same optimum
    (and path value) as unseeded, and asks fewer clearances."""
    from planner.planning.strategies.margin.bottleneck import GridProgramme
    from planner.planning.strategies.margin.estimate import CoarseRanking

    scene, robot, col, path = _scene(name)
    obj = Objective()
    L = scene.planner.max_dpsi_ds
    gc, other = GC(1, 1, 1), GC(-1, -1, -1)
    ranking = CoarseRanking(_problem(robot, col, path, obj, L), [gc, other])
    ranking.exact(gc)
    seed = ranking.witnesses(gc)
    assert seed is not None and seed.s.size > 20
    runs = []
    for sd in (None, seed):
        gp = GridProgramme(_problem(robot, col, path, obj, L), gc, seed=sd)
        while not gp.prog.complete:
            gp.prog.step()
        runs.append(gp.bottleneck())
    plain, seeded = runs
    assert seeded.value == plain.value
    assert seeded.n_states < plain.n_states
