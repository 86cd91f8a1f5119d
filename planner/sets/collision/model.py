"""CollisionModel: robot collision geometry against obstacles and itself, with certified Ψ scans."""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Iterable, Sequence
from typing import Any

import coal
import numpy as np
from numpy.typing import ArrayLike, NDArray

from planner.core.intervals import IntervalSet
from planner.errors import InputError, SceneError
from planner.robot import ik as _ik
from planner.robot.ik import GC, FloatArray
from planner.sets.collision.checker import Clearance
from planner.sets.collision.geometry import (
    _RATE,
    _line_distance,
    _sin_window,
    _world_frames,
    classify_geometry,
)
from planner.sets.collision.pairs import (
    SELF_SAMPLES,
    Pair,
    _candidate_link_pairs,
    _PairError,
    always_touching_pairs,
)
from planner.sets.collision.scan import (
    _COLL,
    _FREE,
    DEFAULT_TOL,
    INITIAL_STEP,
    SPLIT,
    CollisionFreeResult,
    ScanStats,
    _names,
    _Pose,
    _rodrigues,
)
from planner.sets.collision.world import (
    _is_bvh,
    _query,
    _request,
    _transform,
    _world_aabb,
    obstacle_parts,
)

log = logging.getLogger(__name__)


class CollisionModel:
    """Robot collision geometry against obstacles and itself, with certified Ψ scans.

    Build once per scene, then query per pose. Distances are coal signed distances [m];
    obstacle pairs need ``margin``, self pairs ``self_margin``. Per pose and configuration:
    `clearance` (distances at given Ψ), `collision_free_intervals` / `collision_free`
    (certified set of clear Ψ; `planner.sets.feasible` intersects it with the joint limits),
    `uniform_scan` (the paper's fixed grid, for comparison); `clearance_q` for joint vectors.

    Args:
        robot: a `planner.robot.model.Robot` with collision geometry.
        obstacles: objects with ``name``, ``placement`` (4, 4) and ``geometry()`` (e.g.
            `planner.sets.obstacles.Obstacle`); meshes are split as in `obstacle_parts`.
        margin: required clearance between robot and obstacles [m], >= 0.
        self_margin: required clearance between robot links [m], >= 0.
        self_collision: check self-collisions at all.
        allowed_collision_pairs: link-name pairs never checked; when given (even empty) it
            replaces the automatically found always-touching pairs (adjacent links are never
            checked in any case).
        n_self_samples: configurations sampled to find always-touching link pairs.
        seed: seed of that sampling.

    Raises:
        PlannerError: the robot's collision meshes could not be loaded.
        InputError: a negative margin or an unknown link name in ``allowed_collision_pairs``.

    Attributes:
        robot, margin, self_margin: as given.
        geometries: `GeometryInfo` of every robot geometry.
        parts: obstacle pieces (`ObstaclePart`).
        pairs: every checked `Pair` (obstacle pairs first, then self pairs).
        skipped_link_pairs: non-adjacent link pairs not checked (override or always touching).
        n_queries: coal distance queries made so far (all methods).
        last_stats: `ScanStats` of the last scan.
    """

    def __init__(
        self,
        robot: Any,
        obstacles: Iterable[Any] = (),
        margin: float = 0.0,
        *,
        self_margin: float = 0.0,
        self_collision: bool = True,
        allowed_collision_pairs: Sequence[Sequence[str]] | None = None,
        n_self_samples: int = SELF_SAMPLES,
        seed: int = 0,
    ) -> None:
        for label, value in (("margin", margin), ("self_margin", self_margin)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise InputError(f"{label}: expected a finite clearance >= 0 [m], got {value!r}")
        self.robot = robot
        self.margin = float(margin)
        self.self_margin = float(self_margin)
        self.geometries = classify_geometry(robot)
        self.parts = [p for ob in obstacles for p in obstacle_parts(ob)]
        self.n_queries = 0
        self.last_stats = ScanStats(0, 0, 0, 0, 0.0)
        self._req, self._res = _request(), coal.DistanceResult()

        G = len(self.geometries)
        gobj = robot.collision_model.geometryObjects
        self._shapes: list[Any] = [g.geometry for g in gobj] + [p.geometry for p in self.parts]
        self._tfs: list[Any] = [coal.Transform3s() for _ in range(G)] + [
            _transform(p.placement) for p in self.parts
        ]
        bvh = [_is_bvh(s) for s in self._shapes]
        bvh[G:] = [p.surface_only for p in self.parts]
        group = [g.motion for g in self.geometries] + ["fixed"] * len(self.parts)

        pairs: list[Pair] = []
        for gi, g in enumerate(self.geometries):
            for pi, p in enumerate(self.parts):
                o = G + pi
                pairs.append(
                    Pair(gi, o, "obstacle", (g.link, p.name), (g.name, p.name), bvh[gi] or bvh[o])
                )
        self.skipped_link_pairs: tuple[tuple[str, str], ...] = ()
        if self_collision:
            for a, b in self._self_pairs(allowed_collision_pairs, n_self_samples, seed):
                ga, gb = self.geometries[a], self.geometries[b]
                pairs.append(
                    Pair(a, b, "self", (ga.link, gb.link), (ga.name, gb.name), bvh[a] or bvh[b])
                )
        self.pairs: tuple[Pair, ...] = tuple(pairs)
        self._req_clear = [self.margin if p.kind == "obstacle" else self.self_margin for p in pairs]
        self._constant = [group[p.a] == group[p.b] for p in pairs]
        self._scan_pairs = [i for i, c in enumerate(self._constant) if not c]
        self._moving = [g.index for g in self.geometries if g.motion != "fixed"]
        self._slot = {k: s for s, k in enumerate(self._moving)}
        self._col = {i: c for c, i in enumerate(self._scan_pairs)}
        self._qargs = [
            (self._shapes[p.a], self._tfs[p.a], self._shapes[p.b], self._tfs[p.b]) for p in pairs
        ]
        self._surface = [p.surface_only for p in pairs]
        self._movers = [
            tuple((k, self._slot[k]) for k in (p.a, p.b) if k in self._slot) for p in pairs
        ]
        self._radius = np.array([g.radius for g in self.geometries])
        boxes = [_world_aabb(p.geometry, p.placement) for p in self.parts]
        self._aabb_lo = np.array([b[0] for b in boxes]).reshape(-1, 3)
        self._aabb_hi = np.array([b[1] for b in boxes]).reshape(-1, 3)
        self._lb_scan = self._lb_tables(self._scan_pairs)
        self._lb_all = self._lb_tables(list(range(len(pairs))))
        self._swing = [g.index for g in self.geometries if g.motion == "swing"]
        self._general = [g.index for g in self.geometries if g.motion not in ("fixed", "swing")]
        self._all_swing = self._swing == self._moving
        log.debug(
            "collision model: %d geometries (%d moving, %d general), %d obstacle pieces, "
            "%d pairs (%d vary with psi)",
            G,
            len(self._moving),
            len(self._general),
            len(self.parts),
            len(pairs),
            len(self._scan_pairs),
        )

    @property
    def stats(self) -> ScanStats:
        """Work counters of the last scan (same as `last_stats`)."""
        return self.last_stats

    # ---------------------------------------------------------------- construction helpers
    @classmethod
    def from_scene(cls, scene: Any, robot: Any | None = None, **kwargs: Any) -> CollisionModel:
        """Model of a `planner.app.scene.Scene` (robot loaded from the scene unless given).

        Raises:
            SceneError: ``robot.allowed_collision_pairs`` names an unknown link.
        """
        spec = scene.robot
        if robot is None:
            from planner.robot.model import load_robot

            robot = load_robot(spec.urdf, tip=spec.tip, base=spec.base)
        kwargs.setdefault("margin", spec.margin)
        kwargs.setdefault("self_collision", spec.self_collision)
        kwargs.setdefault("allowed_collision_pairs", spec.allowed_collision_pairs)
        try:
            return cls(robot, scene.obstacles, **kwargs)
        except _PairError as exc:
            raise SceneError(exc.message, field=f"robot.{exc.field}") from None

    def _self_pairs(
        self, allowed: Sequence[Sequence[str]] | None, n_samples: int, seed: int
    ) -> list[tuple[int, int]]:
        robot = self.robot
        model = robot.model
        if allowed is None:
            skip_names = always_touching_pairs(robot, n_samples, seed)
        else:
            skip_names = tuple((str(p[0]), str(p[1])) for p in allowed)
        skip: set[tuple[int, int]] = set()
        for i, names in enumerate(skip_names):
            where = f"allowed_collision_pairs[{i}]"
            if len(names) != 2:
                raise _PairError(where, f"expected [linkA, linkB], got {list(names)}")
            js = []
            for nm in names:
                if not model.existFrame(nm):
                    known = ", ".join(sorted({g.link for g in self.geometries}))
                    raise _PairError(where, f"unknown link {nm!r} (links with geometry: {known})")
                js.append(int(model.frames[model.getFrameId(nm)].parentJoint))
            skip.add((min(js), max(js)))
        self.skipped_link_pairs = tuple(skip_names)
        out = []
        for (i, j), gp in _candidate_link_pairs(robot).items():
            if (i, j) not in skip:
                out.extend(gp)
        return out

    # ---------------------------------------------------------------- per-pose context
    def _pose(self, T: ArrayLike, gc: ArrayLike | GC) -> _Pose:
        robot = self.robot
        g = GC.coerce(gc)
        T = _ik.check_pose(T)
        q0 = robot.ik(T, 0.0, g)  # raises UnreachableError
        L0 = robot.link_placements(q0)
        Fw = _world_frames(robot, q0)
        S, W = Fw[0, :3, 3], Fw[4, :3, 3]
        u = (W - S) / np.linalg.norm(W - S)
        X0 = np.array([L0[gi.carrier] @ gi.placement for gi in self.geometries]).reshape(-1, 4, 4)
        speed = [0.0] * len(self.geometries)
        for k in self._swing:
            speed[k] = _line_distance(X0[k, :3, 3], S, u) + self.geometries[k].radius
        for k in self._general:
            speed[k] = self.geometries[k].speed_const
        terms = None
        if self._general:
            terms, _ = _ik.arm_angle_terms(robot.to_canonical_pose(T), robot.geometry, g.elbow)
        G = len(speed)
        pair_speed = [speed[p.a] + (speed[p.b] if p.b < G else 0.0) for p in self.pairs]
        pose = _Pose(T, g, terms, S, u, X0, speed, {}, pair_speed)
        const = [i for i, c in enumerate(self._constant) if c]
        if const:
            self._set_all(X0)
            pose.const_dist = {i: self._pair_distance(i) for i in const}
        return pose

    def _placements(
        self, pose: _Pose, psi: FloatArray
    ) -> tuple[FloatArray, FloatArray | None, FloatArray | None]:
        """Set-equivalent world placements (M, n_moving, 4, 4) and θ_s, θ_w (M,) at psi."""
        M = psi.shape[0]
        X = np.empty((M, len(self._moving), 4, 4))
        if self._swing:
            R = _rodrigues(pose.u, psi)
            X0 = pose.X0[self._swing]
            Xs = X if self._all_swing else np.empty((M, len(self._swing), 4, 4))
            Xs[:, :, :3, :3] = R[:, None] @ X0[None, :, :3, :3]
            Xs[:, :, :3, 3] = pose.S + np.einsum("mij,kj->mki", R, X0[:, :3, 3] - pose.S)
            Xs[:, :, 3, :] = (0.0, 0.0, 0.0, 1.0)
            if not self._all_swing:
                X[:, [self._slot[k] for k in self._swing]] = Xs
        th_s = th_w = None
        if self._general:
            robot = self.robot
            qc = _ik.joints_from_terms(pose.terms, psi, pose.gc.arm, pose.gc.wrist)
            L = robot.link_placements(robot.srs.from_canonical(qc))
            for k in self._general:
                gi = self.geometries[k]
                X[:, self._slot[k]] = L[:, gi.carrier] @ gi.placement
            th_s, th_w = np.abs(qc[:, 1]), np.abs(qc[:, 5])
        return X, th_s, th_w

    # ---------------------------------------------------------------- coal evaluation
    def _set_all(self, X: FloatArray) -> None:
        """Set every robot geometry's transform from placements X (G, 4, 4)."""
        for k in range(len(self.geometries)):
            tf = self._tfs[k]
            tf.setRotation(X[k, :3, :3])
            tf.setTranslation(X[k, :3, 3])

    def _pair_distance(self, i: int) -> float:
        p = self.pairs[i]
        self.n_queries += 1
        return _query(self._qargs[i], self._req, self._res, p.surface_only)

    def _distances_at(self, pair_ids: Sequence[int], X: FloatArray) -> list[float]:
        """Distances of pairs with robot geometry at world placements X (G, 4, 4)."""
        self._set_all(X)
        return [self._pair_distance(i) for i in pair_ids]

    def _speed_fn(self, pose: _Pose, th_s: float, th_w: float) -> Any:
        """Per-pair speed bound as a function of the window half-width h."""
        geoms = self.geometries
        spd = pose.speed

        def member(k: int, h: float) -> float:
            if k >= len(geoms):
                return 0.0
            gi = geoms[k]
            if gi.carrier not in _RATE:
                return spd[k]
            which, const = _RATE[gi.carrier]
            s = _sin_window(th_s if which == 0 else th_w, h)
            return math.inf if s <= 0.0 else spd[k] + gi.speed_rate * (const + 1.0 / s)

        def speed(i: int, h: float) -> float:
            p = self.pairs[i]
            return member(p.a, h) + member(p.b, h)

        return speed

    # ---------------------------------------------------------------- clearance
    def clearance(self, T: ArrayLike, gc: ArrayLike | GC, psi: ArrayLike) -> Clearance:
        """Minimum signed distance over all checked pairs at arm angles psi.

        Args:
            T: (4, 4) tip pose in the world frame [m].
            gc: configuration (arm, elbow, wrist).
            psi: (N,) arm angles [rad] (a scalar is treated as (1,)).

        Raises:
            UnreachableError: the pose is out of reach.
        """
        psi_arr = np.atleast_1d(np.asarray(psi, dtype=float))
        if psi_arr.ndim != 1 or not np.all(np.isfinite(psi_arr)):
            raise InputError("psi: expected a finite 1-D array of arm angles [rad]")
        q0 = self.n_queries
        pose = self._pose(T, gc)
        N = psi_arr.shape[0]
        seed = {"obstacle": (math.inf, -1), "self": (math.inf, -1)}
        for i, d in pose.const_dist.items():
            kind = self.pairs[i].kind
            if d < seed[kind][0]:
                seed[kind] = (d, i)
        Xall = np.broadcast_to(pose.X0, (N, *pose.X0.shape)).copy()
        if self._moving:
            Xall[:, self._moving] = self._placements(pose, psi_arr)[0]
        mins = self._minima(Xall, self._scan_pairs, self._lb_scan, seed["obstacle"], seed["self"])
        return self._summarise(psi_arr, *mins, n_queries=self.n_queries - q0)

    def clearance_q(self, q: ArrayLike) -> Clearance:
        """Minimum signed distance over all checked pairs for joint vectors q (N, 7) [rad].

        Uses the true (Pinocchio-equivalent) placements of every geometry.
        """
        q = np.asarray(q, dtype=float)
        if q.ndim == 1:
            q = q[None]
        if q.ndim != 2 or q.shape[1] != 7 or not np.all(np.isfinite(q)):
            raise InputError(f"q: expected (N, 7) finite joint angles, got shape {q.shape}")
        q0 = self.n_queries
        L = self.robot.link_placements(q)
        gobj = self.robot.collision_model.geometryObjects
        P = np.array([np.asarray(g.placement.homogeneous) for g in gobj]).reshape(-1, 4, 4)
        J = [int(g.parentJoint) for g in gobj]
        X = L[:, J] @ P  # (N, G, 4, 4)
        ids = list(range(len(self.pairs)))
        inf = (math.inf, -1)
        mins = self._minima(X, ids, self._lb_all, inf, inf)
        return self._summarise(None, *mins, n_queries=self.n_queries - q0)

    def _minima(
        self,
        X: FloatArray,
        ids: list[int],
        tables: tuple[Any, Any],
        seed_obs: tuple[float, int],
        seed_self: tuple[float, int],
    ) -> tuple[FloatArray, NDArray[np.int64], FloatArray, NDArray[np.int64]]:
        """Exact minimum distance and attaining pair of the obstacle and self pairs among ids.

        Pairs are visited in order of their bounding-volume lower bound; a pair whose bound is
        not below the best distance of its kind found so far cannot attain the minimum.

        Args:
            X: (N, G, 4, 4) world placements of every robot geometry.
            ids: pair indices; tables: their lower-bound tables (`_lb_tables`).
            seed_obs, seed_self: (distance, pair index) known beforehand (inf, -1 if none).
        """
        N = X.shape[0]
        obs_d, obs_i = np.full(N, seed_obs[0]), np.full(N, seed_obs[1], dtype=np.int64)
        slf_d, slf_i = np.full(N, seed_self[0]), np.full(N, seed_self[1], dtype=np.int64)
        if not ids or N == 0:
            return obs_d, obs_i, slf_d, slf_i
        LB = self._bounds(X[..., :3, 3], tables, len(ids))
        LB[LB <= 0.0] = -math.inf  # overlapping bounding volumes: no bound on the penetration
        order = np.argsort(LB, axis=1)
        lbs = np.take_along_axis(LB, order, axis=1).tolist()
        order_l = order.tolist()
        kinds = [self.pairs[i].kind == "obstacle" for i in ids]
        R, t = X[..., :3, :3], X[..., :3, 3]
        tfs, qargs, surface, pairs = self._tfs, self._qargs, self._surface, self.pairs
        req, res = self._req, self._res
        G = len(self.geometries)
        n_queries = 0
        for n in range(N):
            bo, bs = float(obs_d[n]), float(slf_d[n])
            io, js = int(obs_i[n]), int(slf_i[n])
            done: set[int] = set()
            Rn, tn = R[n], t[n]
            for c, lb in zip(order_l[n], lbs[n], strict=True):
                if lb >= bo and lb >= bs:
                    break
                ob = kinds[c]
                if lb >= (bo if ob else bs):
                    continue
                i = ids[c]
                p = pairs[i]
                for k in (p.a, p.b):
                    if k < G and k not in done:
                        tf = tfs[k]
                        tf.setRotation(Rn[k])
                        tf.setTranslation(tn[k])
                        done.add(k)
                d = _query(qargs[i], req, res, surface[i])
                n_queries += 1
                if ob:
                    if d < bo:
                        bo, io = d, i
                elif d < bs:
                    bs, js = d, i
            obs_d[n], obs_i[n], slf_d[n], slf_i[n] = bo, io, bs, js
        self.n_queries += n_queries
        return obs_d, obs_i, slf_d, slf_i

    def _summarise(
        self,
        psi: FloatArray | None,
        obs: FloatArray,
        obs_i: NDArray[np.int64],
        slf: FloatArray,
        slf_i: NDArray[np.int64],
        *,
        n_queries: int,
    ) -> Clearance:
        use_obs = obs <= slf
        dist = np.where(use_obs, obs, slf)
        idx = np.where(use_obs, obs_i, slf_i).astype(np.int64)
        free = (obs >= self.margin) & (slf >= self.self_margin)
        names = tuple(self.pairs[i].names if i >= 0 else ("", "") for i in idx.tolist())
        return Clearance(psi, dist, names, obs, slf, free, idx, n_queries)

    # ---------------------------------------------------------------- collision-free sets
    def collision_free_intervals(
        self,
        T: ArrayLike,
        gc: ArrayLike | GC,
        *,
        margin: float | None = None,
        tol: float = DEFAULT_TOL,
        within: IntervalSet | None = None,
    ) -> IntervalSet:
        """The set of Ψ where every pair is clear (see the module docstring for guarantees).

        Args:
            T: (4, 4) tip pose in the world frame [m].
            gc: configuration (arm, elbow, wrist).
            margin: obstacle clearance [m]; None for the model's.
            tol: width [rad] below which uncertified windows are not split further.
            within: scan only this set (e.g. the joint-limit set); None for the whole circle.

        Raises:
            UnreachableError: the pose is out of reach.
        """
        return self.collision_free(T, gc, margin=margin, tol=tol, within=within).free

    def collision_free(
        self,
        T: ArrayLike,
        gc: ArrayLike | GC,
        *,
        margin: float | None = None,
        tol: float = DEFAULT_TOL,
        within: IntervalSet | None = None,
    ) -> CollisionFreeResult:
        """Like `collision_free_intervals`, with the scanned set, work counters and blocker."""
        if not (math.isfinite(tol) and tol > 0):
            raise InputError(f"tol: expected a positive width [rad], got {tol!r}")
        t0 = time.perf_counter()
        q0 = self.n_queries
        req_clear = self._req_clear
        if margin is not None:
            if not (math.isfinite(margin) and margin >= 0):
                raise InputError(f"margin: expected a finite clearance >= 0 [m], got {margin!r}")
            req_clear = [margin if p.kind == "obstacle" else self.self_margin for p in self.pairs]
        scanned = IntervalSet.full() if within is None else within
        pose = self._pose(T, gc)
        blocking_pair: Pair | None = None
        bad = [i for i, d in pose.const_dist.items() if d < req_clear[i]]
        if bad or scanned.is_empty:
            if bad:
                blocking_pair = self.pairs[min(bad, key=lambda i: pose.const_dist[i])]
            stats = ScanStats(self.n_queries - q0, 0, 0, 0, time.perf_counter() - t0)
            self.last_stats = stats
            return CollisionFreeResult(
                IntervalSet.empty(), scanned, stats, _names(blocking_pair), blocking_pair
            )
        pieces, n_samples, n_levels, n_windows, blocker = self._scan(
            pose, scanned.intervals, tol, req_clear
        )
        free = IntervalSet(pieces)
        if blocker is not None:
            blocking_pair = self.pairs[blocker]
        stats = ScanStats(
            self.n_queries - q0, n_samples, n_levels, n_windows, time.perf_counter() - t0
        )
        self.last_stats = stats
        return CollisionFreeResult(free, scanned, stats, _names(blocking_pair), blocking_pair)

    def _scan(
        self, pose: _Pose, ranges: list[tuple[float, float]], tol: float, req_clear: list[float]
    ) -> tuple[list[tuple[float, float]], int, int, int, int | None]:
        """Certified bisection scan over the ranges; returns free pieces and counters."""
        scan = self._scan_pairs
        if not scan:
            return list(ranges), 0, 0, 0, None
        blockers: dict[int, int] = {}
        segments: list[tuple[float, float, int]] = []
        windows: list[tuple[float, float, int, int]] = []
        n_samples = 0

        def evaluate(
            psis: list[float], needs: list[list[int]], halves: list[float]
        ) -> list[tuple[int, float, set[int]]]:
            nonlocal n_samples
            n_samples += len(psis)
            return self._evaluate(pose, psis, needs, halves, req_clear, blockers)

        # level 0: a grid including the ends of every range
        grid: list[float] = []
        spans: list[tuple[int, int]] = []
        for lo, hi in ranges:
            n = max(1, math.ceil((hi - lo) / INITIAL_STEP)) if hi > lo else 0
            pts = [lo + (hi - lo) * t / n for t in range(n)] + [hi] if n else [lo]
            spans.append((len(grid), len(grid) + len(pts)))
            grid.extend(pts)
        step = [INITIAL_STEP] * len(grid)
        res0 = evaluate(grid, [scan] * len(grid), step)
        gaps: list[tuple[float, float, list[int], int, int]] = []
        for (lo, hi), (s0, s1) in zip(ranges, spans, strict=True):
            prev_end, prev_st = lo, res0[s0][0]
            for t in range(s0, s1):
                st, r, _ = res0[t]
                a, b = max(lo, grid[t] - r), min(hi, grid[t] + r)
                segments.append((a, b, st))
                if t > s0 and a > prev_end:
                    cov = res0[t - 1][2] | res0[t][2]
                    need = [i for i in scan if i not in cov]
                    gaps.append((prev_end, a, need, prev_st, st))
                if b >= prev_end:
                    prev_end, prev_st = b, st
        # refinement levels: SPLIT evenly spaced samples inside every gap wider than tol
        n_levels = 0
        while gaps:
            todo = [g for g in gaps if g[1] - g[0] > tol]
            windows.extend((g[0], g[1], g[3], g[4]) for g in gaps if g[1] - g[0] <= tol)
            if not todo:
                break
            n_levels += 1
            psis: list[float] = []
            needs: list[list[int]] = []
            halves: list[float] = []
            ks: list[int] = []
            for a, b, need, _, _ in todo:
                k = max(1, min(SPLIT, math.ceil((b - a) / tol) - 1))
                h = (b - a) / (k + 1)
                ks.append(k)
                psis.extend(a + h * (j + 1) for j in range(k))
                needs.extend([need] * k)
                halves.extend([h] * k)
            res = evaluate(psis, needs, halves)
            gaps = []
            at = 0
            for (a, b, need, ls, rs), k in zip(todo, ks, strict=True):
                prev_end, prev_st = a, ls
                prev_cov: set[int] = set()
                for j in range(at, at + k):
                    st, r, cov = res[j]
                    lo_c, hi_c = max(a, psis[j] - r), min(b, psis[j] + r)
                    segments.append((lo_c, hi_c, st))
                    if lo_c > prev_end:
                        child = [i for i in need if i not in prev_cov and i not in cov]
                        gaps.append((prev_end, lo_c, child, prev_st, st))
                    if hi_c >= prev_end:
                        prev_end, prev_st = hi_c, st
                    prev_cov = cov
                if b > prev_end:
                    gaps.append((prev_end, b, [i for i in need if i not in prev_cov], prev_st, rs))
                at += k
        pieces = [(a, b) for a, b, st in segments if st == _FREE and b >= a]
        pieces += [(a, b) for a, b, ls, rs in windows if ls == _FREE and rs == _FREE]
        blocker = max(blockers, key=lambda i: blockers[i]) if blockers else None
        return pieces, n_samples, n_levels, len(windows), blocker

    def _lb_tables(self, ids: list[int]) -> tuple[Any, Any]:
        """Index tables of `_bounds` for the pairs ids (columns in that order)."""
        G = len(self.geometries)
        sp = [self.pairs[i] for i in ids]
        pa = np.array([p.a for p in sp], dtype=np.int64)
        pb = np.array([p.b for p in sp], dtype=np.int64)
        obs = np.array([p.kind == "obstacle" for p in sp], dtype=bool)
        t_obs = t_self = None
        if obs.any():
            part = pb[obs] - G
            t_obs = (
                np.flatnonzero(obs),
                pa[obs],
                self._aabb_lo[part],
                self._aabb_hi[part],
                self._radius[pa[obs]],
            )
        if (~obs).any():
            a, b = pa[~obs], pb[~obs]
            t_self = (np.flatnonzero(~obs), a, b, self._radius[a] + self._radius[b])
        return t_obs, t_self

    @staticmethod
    def _bounds(C: FloatArray, tables: tuple[Any, Any], n: int) -> FloatArray:
        """Lower bounds (M, n) on pair distances [m] from geometry origins C (M, G, 3).

        Robot geometries are bounded by balls about their local origins, obstacle pieces by
        world axis-aligned boxes. Only positive values are bounds: where the bounding volumes
        overlap (value <= 0) the signed distance can be anything below it.
        """
        out = np.empty((C.shape[0], n))
        t_obs, t_self = tables
        if t_obs is not None:
            cols, a, lo, hi, rad = t_obs
            ca = C[:, a]
            v = ca - np.minimum(np.maximum(ca, lo), hi)
            out[:, cols] = np.sqrt(np.einsum("mkj,mkj->mk", v, v)) - rad
        if t_self is not None:
            cols, a, b, rad = t_self
            v = C[:, a] - C[:, b]
            out[:, cols] = np.sqrt(np.einsum("mkj,mkj->mk", v, v)) - rad
        return out

    def _lower_bounds(self, pose: _Pose, X: FloatArray) -> FloatArray:
        """Lower bounds (M, n_scan) on the scan pairs' distances, moving placements X."""
        C = np.empty((X.shape[0], len(self.geometries), 3))
        C[:] = pose.X0[:, :3, 3]
        if self._moving:
            C[:, self._moving] = X[:, :, :3, 3]
        return self._bounds(C, self._lb_scan, len(self._scan_pairs))

    def _evaluate(
        self,
        pose: _Pose,
        psis: list[float],
        needs: list[list[int]],
        halves: list[float],
        req_clear: list[float],
        blockers: dict[int, int],
    ) -> list[tuple[int, float, set[int]]]:
        """Status, certified radius [rad] and the pairs certified free over ±half, per sample.

        Only the pairs in needs[m] are examined at sample m; a pair whose bounding-volume
        bound already certifies it over ±half needs no coal query. A colliding sample stops
        as soon as one pair certifies the whole ±half window as colliding.
        """
        X, th_s, th_w = self._placements(pose, np.asarray(psis))
        LB = self._lower_bounds(pose, X).tolist()
        R, t = X[..., :3, :3], X[..., :3, 3]
        out: list[tuple[int, float, set[int]]] = []
        tfs, col, qargs, movers = self._tfs, self._col, self._qargs, self._movers
        surface, pspeed = self._surface, pose.pair_speed
        req, res = self._req, self._res
        n_queries = 0
        for m in range(len(psis)):
            half = halves[m]
            lb = LB[m]
            Rm, tm = R[m], t[m]
            speed = (
                self._speed_fn(pose, float(th_s[m]), float(th_w[m]))
                if th_s is not None and th_w is not None
                else None
            )
            done: set[int] = set()
            coll_r, free_r, worst = -1.0, math.inf, -1
            covered: set[int] = set()
            for i in needs[m]:
                s = pspeed[i] if speed is None else speed(i, half)
                rq = req_clear[i]
                e_lb = lb[col[i]] - rq
                if e_lb > 0.0 and e_lb >= half * s:
                    covered.add(i)
                    if e_lb < free_r * s:
                        free_r = e_lb / s
                    continue
                for k, sl in movers[i]:
                    if k not in done:
                        tf = tfs[k]
                        tf.setRotation(Rm[sl])
                        tf.setTranslation(tm[sl])
                        done.add(k)
                d = _query(qargs[i], req, res, surface[i])
                n_queries += 1
                e = d - rq
                if speed is None:
                    r = abs(e) / s if s > 0.0 else math.inf
                else:
                    r = 0.0
                    for h in (half, half / 4, half / 16, half / 64):
                        sh = speed(i, h)
                        r = max(r, min(h, abs(e) / sh if sh > 0.0 else math.inf))
                if e < 0.0:
                    if r > coll_r:
                        coll_r, worst = r, i
                    if coll_r >= half:
                        break
                else:
                    if r < free_r:
                        free_r = r
                    if r >= half:
                        covered.add(i)
            if coll_r >= 0.0:
                blockers[worst] = blockers.get(worst, 0) + 1
                out.append((_COLL, coll_r, covered))
            else:
                out.append((_FREE, free_r, covered))
        self.n_queries += n_queries
        return out

    def uniform_scan(
        self,
        T: ArrayLike,
        gc: ArrayLike | GC,
        n: int = 3600,
        *,
        margin: float | None = None,
        within: IntervalSet | None = None,
    ) -> CollisionFreeResult:
        """The paper's fixed discretisation: every pair at n equally spaced Ψ (for comparison).

        Samples are -pi + 2 pi k / n, k = 0..n-1 (only those inside `within`); every pair that
        varies with Ψ is queried at each. Runs of free samples [first, last] form the reported
        set, so each boundary is off by up to one spacing; features narrower than the spacing
        can be missed.
        """
        t0 = time.perf_counter()
        q0 = self.n_queries
        mg = self.margin if margin is None else float(margin)
        req_clear = [mg if p.kind == "obstacle" else self.self_margin for p in self.pairs]
        scanned = IntervalSet.full() if within is None else within
        pose = self._pose(T, gc)
        psi = -math.pi + 2.0 * math.pi * np.arange(n) / n
        if within is not None:
            psi = psi[within.contains(psi)]
        ok = np.ones(psi.shape[0], dtype=bool)
        if any(d < req_clear[i] for i, d in pose.const_dist.items()):
            ok[:] = False
        elif self._scan_pairs and psi.size:
            X, _, _ = self._placements(pose, psi)
            Xall = np.broadcast_to(pose.X0, (psi.shape[0], *pose.X0.shape)).copy()
            Xall[:, self._moving] = X
            for m in range(psi.shape[0]):
                d = self._distances_at(self._scan_pairs, Xall[m])
                ok[m] = all(dd >= req_clear[i] for dd, i in zip(d, self._scan_pairs, strict=True))
        pieces = []
        start = None
        for m in range(psi.shape[0]):
            if ok[m] and start is None:
                start = m
            if start is not None and (
                not ok[m] or m == psi.shape[0] - 1 or psi[m + 1] - psi[m] > 1.5 * 2 * math.pi / n
            ):
                end = m if ok[m] else m - 1
                pieces.append((float(psi[start]), float(psi[end])))
                start = None
        free = IntervalSet(pieces).intersection(scanned)
        stats = ScanStats(self.n_queries - q0, int(psi.shape[0]), 0, 0, time.perf_counter() - t0)
        return CollisionFreeResult(free, scanned, stats, None)
