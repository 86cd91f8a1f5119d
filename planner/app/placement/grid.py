"""The placement grid: cell keys, neighbours of a candidate, diverse batches, refinement centres."""

from __future__ import annotations

import math
from collections.abc import Sequence

from planner.app.placement.result import Candidate
from planner.app.scene.placement import PlacementSpec

#: Exact candidates refined around in each refinement round.
REFINE_CENTRES = 2


def best_centres(candidates: Sequence[Candidate]) -> list[Candidate]:
    """The `REFINE_CENTRES` best exact candidates of distinct (x, y) (best first)."""
    out: list[Candidate] = []
    for c in sorted((c for c in candidates if c.value is not None), key=lambda c: -c.value):  # type: ignore[arg-type,operator]
        if all((round(c.x, 9), round(c.y, 9)) != (round(o.x, 9), round(o.y, 9)) for o in out):
            out.append(c)
        if len(out) == REFINE_CENTRES:
            break
    return out


def diverse_first(
    ranked: list[tuple[tuple[float, float, float], float]], n: int
) -> tuple[
    list[tuple[tuple[float, float, float], float]], list[tuple[tuple[float, float, float], float]]
]:
    """The first `n` of the ranked cells, the best of each distinct (x, y) first (turning an
    iiwa about its first joint's axis changes only q1, so cells differing in yaw alone mostly
    rank alike), and the rest in rank order."""
    picked: set[int] = set()
    xy: set[tuple[float, float]] = set()
    for i, ((x, y, _), _) in enumerate(ranked):
        if len(picked) == n:
            break
        if (round(x, 9), round(y, 9)) not in xy:
            xy.add((round(x, 9), round(y, 9)))
            picked.add(i)
    for i in range(len(ranked)):
        if len(picked) == n:
            break
        picked.add(i)
    batch = [ranked[i] for i in sorted(picked)]
    return batch, [r for i, r in enumerate(ranked) if i not in picked]


def cell_key(x: float, y: float, yaw: float, spec: PlacementSpec) -> tuple[float, float, float]:
    if spec.full_turn:
        yaw = spec.yaw[0] + (yaw - spec.yaw[0]) % (2 * math.pi)
    return (round(x, 9), round(y, 9), round(yaw, 9))


def neighbours(
    c: Candidate, dxy: float, dyaw: float, spec: PlacementSpec
) -> list[tuple[float, float, float]]:
    """The 8 neighbours in (x, y) and the 2 in yaw of a candidate, inside the region."""
    out = []
    steps = [(i, j, 0) for i in (-1, 0, 1) for j in (-1, 0, 1) if (i, j) != (0, 0)]
    for i, j, k in [*steps, (0, 0, -1), (0, 0, 1)]:
        x, y, w = c.x + i * dxy, c.y + j * dxy, c.yaw + k * dyaw
        if spec.full_turn:
            w = spec.yaw[0] + (w - spec.yaw[0]) % (2 * math.pi)
        tol = 1e-12
        inside = (spec.x[0] - tol <= x <= spec.x[1] + tol and spec.y[0] - tol <= y <= spec.y[1]
                  + tol and spec.yaw[0] - tol <= w <= spec.yaw[1] + tol)  # fmt: skip
        if inside:
            out.append((x, y, w))
    return out
