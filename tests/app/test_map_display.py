"""The map plot's feasible grid for plans made without a map, against coal distances."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from planner.app.outputs import write_outputs
from planner.app.outputs.map_display import feasible_grid
from planner.app.pipeline import plan_scene
from planner.app.scene import load_scene, packaged_scene_path
from planner.sets.collision import CollisionModel


def test_grid_candidate_plot_shows_the_collision_free_cells(tmp_path: Path) -> None:
    scene = load_scene(packaged_scene_path("default"))
    result = plan_scene(scene)
    follow = result.task.pieces[0].follow
    assert follow.fmap.collision is None  # planned from the grid candidate, no map
    s, psi, free = feasible_grid(follow.fmap, scene, result.robot, follow.margin_grid)
    assert free.shape == (s.size, psi.size) and psi.size == 360
    assert 0.05 < free.mean() < 0.95
    # oracle: IK at sampled cells, URDF limits and per-pair coal distances (clearance_q)
    rng = np.random.default_rng(3)
    k, n = rng.integers(0, s.size, 600), rng.integers(0, psi.size, 600)
    q = result.robot.ik_batch(follow.fmap.path.pose(s[k]), psi[n], follow.fmap.gc,
                              on_unreachable="nan")  # fmt: skip
    ok = np.all(np.isfinite(q), axis=1)
    ok[ok] = result.robot.within_limits(q[ok])
    collision = CollisionModel.from_scene(scene, result.robot)
    cl = collision.clearance_q(q[ok])
    want = ok.copy()
    want[ok] = cl.free
    got = free[k, n]
    assert not np.any(got & ~want)  # nothing in collision or out of limits drawn free
    near = np.zeros_like(want)
    near[ok] = (cl.obstacle_distance - collision.margin < 2e-5) | (
        cl.self_distance - collision.self_margin < 2e-5
    )
    assert np.all(got[want & ~near])  # every clearly free cell drawn free
    # the outputs draw it without error
    write_outputs(result, tmp_path, plots=True, view=False)
    assert (tmp_path / "feasibility_map.png").stat().st_size > 10_000
