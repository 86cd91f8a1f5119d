"""Roadmap and tree graphs of a planner, oriented by s: queries, repairs, the reached front."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planner.core.angles import wrap_angle
from planner.core.types import FloatArray
from planner.planning.maps.arcs import distance_to_set, project_to_set
from planner.planning.search.motion_check import MotionChecker

__all__ = ["GOAL_MARGIN", "RoadmapGraph", "query_roadmap", "reached_front"]

GOAL_MARGIN = 1e-7  # [rad] goal states are placed this far inside the goal pieces
_GRAPH_LINKS = 24  # start/goal connection attempts when querying a roadmap ourselves


@dataclass
class RoadmapGraph:
    """Vertices (s, Ψ wrapped) and edges oriented towards increasing s."""

    s: FloatArray
    psi: FloatArray
    edges: NDArray[np.int64]  # (E, 2), s[edges[:, 0]] < s[edges[:, 1]]
    starts: NDArray[np.int64]

    @classmethod
    def from_planner_data(cls, pd: Any) -> RoadmapGraph:
        """The graph of an ``ompl.base.PlannerData``, edges oriented towards increasing s."""
        n = int(pd.numVertices())
        s = np.empty(n)
        psi = np.empty(n)
        pairs: list[tuple[int, int]] = []
        for i in range(n):
            st = pd.getVertex(i).getState()
            s[i] = st[0][0]
            psi[i] = st[1].value
            pairs.extend((i, j) for j in pd.getEdges(i))
        starts = np.array(
            [pd.getStartIndex(k) for k in range(int(pd.numStartVertices()))], dtype=np.int64
        )
        e = np.array(pairs, dtype=np.int64).reshape(-1, 2)
        if e.size:
            e = e[(e[:, 0] < n) & (e[:, 1] < n)]
            swap = s[e[:, 0]] > s[e[:, 1]]
            e[swap] = e[swap][:, ::-1]
            e = e[s[e[:, 0]] < s[e[:, 1]]]
            e = np.unique(e, axis=0)
        return cls(s, psi, e, starts[starts < n])

    def add_vertices(self, s: FloatArray, psi: FloatArray) -> NDArray[np.int64]:
        """Append vertices (s, Ψ wrapped); returns their indices."""
        idx = np.arange(self.s.size, self.s.size + s.size, dtype=np.int64)
        self.s = np.concatenate([self.s, s])
        self.psi = np.concatenate([self.psi, wrap_angle(psi)])
        return idx

    def add_edges(self, e: NDArray[np.int64]) -> None:
        """Append (E, 2) directed edges."""
        if e.size:
            self.edges = np.concatenate([self.edges, e.reshape(-1, 2)])

    def shortest(self, sources: NDArray[np.int64]) -> tuple[FloatArray, NDArray[np.int32]]:
        """Dijkstra over the directed edges: (dist, predecessor) from any source."""
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import dijkstra

        n = self.s.size
        e = self.edges
        if sources.size == 0:
            return np.full(n, np.inf), np.full(n, -9999, dtype=np.int32)
        w = np.hypot(
            self.s[e[:, 1]] - self.s[e[:, 0]], wrap_angle(self.psi[e[:, 1]] - self.psi[e[:, 0]])
        )
        mat = coo_matrix((np.maximum(w, 1e-12), (e[:, 0], e[:, 1])), shape=(n, n)).tocsr()
        dist, pred, _ = dijkstra(
            mat, directed=True, indices=sources, return_predecessors=True, min_only=True
        )
        return np.asarray(dist), np.asarray(pred)

    def connect_starts(self, checker: MotionChecker, starts: Sequence[float]) -> NDArray[np.int64]:
        """Add start states (s = 0) linked to nearby vertices by checked motions."""
        idx = self.add_vertices(np.zeros(len(starts)), np.asarray(starts, dtype=np.float64))
        new: list[tuple[int, int]] = []
        for i in idx:
            cand = np.flatnonzero(
                checker.within_bound(self.s - self.s[i], wrap_angle(self.psi - self.psi[i]))
            )
            d = np.hypot(self.s[cand], wrap_angle(self.psi[cand] - self.psi[i]))
            for j in cand[np.argsort(d, kind="stable")][:_GRAPH_LINKS]:
                if checker.motion_ok(0.0, self.psi[i], self.s[j], self.psi[j]):
                    new.append((int(i), int(j)))
        self.add_edges(np.array(new, dtype=np.int64))
        return idx

    def connect_goal(
        self, checker: MotionChecker, pieces: Sequence[tuple[float, float]]
    ) -> NDArray[np.int64]:
        """Goal vertices: existing ones at s = 1 in the set, plus checked links to new ones."""
        at_goal = np.array(
            [
                i
                for i in np.flatnonzero(self.s >= 1.0 - 1e-12)
                if distance_to_set(float(self.psi[i]), pieces) == 0.0
            ],
            dtype=np.int64,
        )
        target = project_to_set(self.psi, pieces, margin=GOAL_MARGIN)
        gap = 1.0 - self.s
        dpsi = wrap_angle(target - self.psi)
        cand = np.flatnonzero(checker.within_bound(gap, dpsi))
        order = cand[np.lexsort((np.abs(dpsi[cand]), gap[cand]))][:_GRAPH_LINKS]
        ok = [int(j) for j in order if checker.motion_ok(self.s[j], self.psi[j], 1.0, target[j])]
        if ok:
            gidx = self.add_vertices(np.ones(len(ok)), target[ok])
            self.add_edges(np.stack([np.array(ok, dtype=np.int64), gidx], axis=1))
            return np.concatenate([at_goal, gidx])
        return at_goal

    def path_to(self, pred: NDArray[np.int32], end: int) -> tuple[FloatArray, FloatArray]:
        """(s, Ψ) of the chain of predecessors ending at vertex ``end``."""
        chain = [end]
        while pred[chain[-1]] >= 0:
            chain.append(int(pred[chain[-1]]))
        chain.reverse()
        return self.s[chain].copy(), self.psi[chain].copy()


def query_roadmap(
    graph: RoadmapGraph,
    checker: MotionChecker,
    sources: NDArray[np.int64],
    goal_pieces: Sequence[tuple[float, float]],
) -> tuple[FloatArray, FloatArray] | None:
    """Shortest path (s, Ψ wrapped) from the sources to the goal set, linking goal states
    first; None if there is none.
    """
    goals = graph.connect_goal(checker, goal_pieces)
    if goals.size == 0 or sources.size == 0:
        return None
    dist, pred = graph.shortest(sources)
    reach = goals[np.isfinite(dist[goals])]
    if reach.size == 0:
        return None
    return graph.path_to(pred, int(reach[np.argmin(dist[reach])]))


def reached_front(
    graph: RoadmapGraph, sources: NDArray[np.int64], k: int = 8
) -> tuple[FloatArray, FloatArray]:
    """The k vertices of largest s reachable from the sources."""
    dist, _ = graph.shortest(sources)
    reach = np.flatnonzero(np.isfinite(dist))
    reach = reach[np.argsort(-graph.s[reach], kind="stable")][:k]
    return graph.s[reach], graph.psi[reach]
