"""Broad phase of the yes/no checks of joint vectors: bounding balls that decide "clear by far".

The robot's geometries are covered by a few balls each and the obstacle pieces by primitives
that contain them (`spheres`); the compiled `kernels.decided_rows` calls a configuration
*decided* when every checked pair's lower bound exceeds the pair's required clearance plus
`SLACK`. `SLACK` is the C++ check's own band (`pin_world.FREE_SLACK` + `pin_world.BOUNDARY_TOL`)
plus `FK_SLACK` (the compiled frames agree with Pinocchio's to `chain.FK_TOL`), so a decided
configuration is one `PinWorld.free` certainly calls free: `CollisionModel.free_q` skips the C++
check for it and gives the same answer. Undecided configurations go to the C++ check as before;
point-cloud pairs are not the broad phase's (`cloud.check` decides them as before).
"""

from __future__ import annotations

from collections.abc import Collection
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planner.core.types import FloatArray
from planner.sets.collision.broad.kernels import decided_rows
from planner.sets.collision.broad.spheres import obstacle_primitive, shape_balls
from planner.sets.collision.cloud import shape_params
from planner.sets.collision.pin_world import BOUNDARY_TOL, FREE_SLACK

__all__ = ["SLACK", "BroadPhase", "supported"]

#: Extra distance [m] for the compiled placements (>> `chain.FK_TOL` and rounding).
FK_SLACK = 1e-6
#: Distance [m] by which a lower bound must exceed a pair's required clearance to decide it.
SLACK = FREE_SLACK + BOUNDARY_TOL + FK_SLACK


def supported(data: Any) -> bool:
    """Whether a collision model (`tables.CollisionData`) can have a broad phase: a plain 7-R
    chain, no shape inflated by a swept sphere (the bounds above ignore it)."""
    shapes = [go.geometry for go in data.robot.collision_model.geometryObjects]
    shapes += [p.geometry for p in data.parts]
    swept = [float(getattr(s, "getSweptSphereRadius", lambda: 0.0)()) for s in shapes]
    return data.chain is not None and not any(swept)


class BroadPhase:
    """The bounding balls and primitives of a collision model's C++-checked pairs.

    Args:
        data: the model's `tables.CollisionData` (`supported`).
        skip: indices of pairs left out (the point-cloud pairs).

    Attributes:
        balls: per robot geometry, (centres (k, 3) in its joint frame, radii (k,)).
    """

    def __init__(self, data: Any, skip: Collection[int]) -> None:
        if not supported(data):
            raise ValueError("BroadPhase: not a plain 7-R chain, or a swept-sphere shape")
        self._chain = data.chain
        t = data.tables
        G = len(data.geometries)
        gobj = data.robot.collision_model.geometryObjects
        self.balls: list[tuple[FloatArray, FloatArray]] = []
        for g, go in enumerate(gobj):
            c, r = shape_balls(go.geometry)
            P = t.placement[g]
            self.balls.append((c @ P[:3, :3].T + P[:3, 3], r))
        count = np.array([len(r) for _, r in self.balls], dtype=np.int64)
        self._ball_joint = np.repeat(t.joint_index, count)
        self._ball_local = np.ascontiguousarray(np.concatenate([c for c, _ in self.balls]))
        self._ball_radius = np.concatenate([r for _, r in self.balls])
        self._geo_first = np.concatenate([[0], np.cumsum(count)[:-1]]).astype(np.int64)
        self._geo_count = count
        prims = [obstacle_primitive(p.geometry, p.placement) for p in data.parts]
        self._obs_kind = np.array([k for k, _ in prims], dtype=np.int64)
        self._obs_par = np.array([v for _, v in prims], dtype=float).reshape(-1, 15)
        kept = [p for i, p in enumerate(data.pairs) if i not in skip]
        obstacle = [p for p in kept if p.kind == "obstacle"]
        own = [p for p in kept if p.kind != "obstacle"]
        self._pair_a = np.array([p.a for p in obstacle + own], dtype=np.int64)
        self._pair_b = np.array([p.b - G for p in obstacle] + [p.b for p in own], dtype=np.int64)
        self._n_obstacle = len(obstacle)
        params = [shape_params(go.geometry) for go in gobj]
        self._geo_joint = np.ascontiguousarray(t.joint_index, dtype=np.int64)
        self._geo_kind = np.array([k for k, _, _, _ in params], dtype=np.int64)
        self._geo_dims = np.array([d for _, d, _, _ in params], dtype=float).reshape(-1, 5)
        local = np.array(t.placement, dtype=float)
        for g, (_, _, _, off) in enumerate(params):
            local[g, :3, 3] += local[g, :3, :3] @ off
        self._geo_local = local
        self._geo_rho = np.array([rho for _, _, rho, _ in params], dtype=float)
        self._margin = float(data.margin)
        self._self_margin = float(data.self_margin)

    def decided(self, q: FloatArray, margin: float | None = None) -> NDArray[np.bool_]:
        """(N,) per joint vector of q (N, 7) [rad] (finite), whether every pair's lower bound
        exceeds its required clearance (obstacle pairs: `margin` [m] if given) plus `SLACK`."""
        c = self._chain
        need = self._margin if margin is None else float(margin)
        qa = np.asarray(q, dtype=np.float64).reshape(-1, 7)
        if not (qa.flags.c_contiguous and qa.flags.writeable):  # one compiled specialisation
            qa = np.array(qa, dtype=np.float64, order="C")
        got: NDArray[np.bool_] = decided_rows(
            c.base, c.placements, c.axes, qa, self._ball_joint, self._ball_local,
            self._ball_radius, self._geo_first, self._geo_count, self._geo_joint,
            self._geo_local, self._geo_kind, self._geo_dims, self._geo_rho, self._obs_kind,
            self._obs_par,
            self._pair_a, self._pair_b, self._n_obstacle, need + SLACK, self._self_margin + SLACK,
        )  # fmt: skip
        return got
