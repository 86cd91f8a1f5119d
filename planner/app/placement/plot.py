"""placement.png: the best exact margin optimum over yaw on the (x, y) grid, the base, the path."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from planner.app.placement import Candidate
    from planner.app.scene import Scene

__all__ = ["plot_placement"]


def _path_xy(scene: Scene) -> list[Any]:
    """The (x, y) [m] of every path of the task, sampled, in the world frame."""
    from planner.planning.task.spec import SegmentKind

    out = []
    for seg in scene.task.segment_list() if scene.task is not None else ():
        if seg.kind is SegmentKind.PATH:
            out.append(np.asarray(seg.path.build().position(np.linspace(0, 1, 101)))[:, :2])  # type: ignore[union-attr]
    return out


def plot_placement(
    scene: Scene, candidates: Sequence[Candidate], chosen: Candidate | None, out: Path
) -> None:
    """Heat map over the coarse (x, y) grid of the best exact value over yaw and stage.

    Each candidate planned exactly counts in its nearest coarse cell; cells without one are
    left blank (pruned or not planned). Pruned bases are grey dots, bases planned without a
    plan red crosses; the chosen base is a star with its x axis drawn; the task's paths are
    drawn in (x, y).

    Args:
        scene: the scene searched (its ``placement`` gives the grid).
        candidates: the candidates of `place_base`.
        chosen: the chosen base, or None.
        out: the PNG file.
    """
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    spec = scene.placement
    if spec is None:
        return
    xs, ys, _ = spec.axes()
    grid = np.full((len(ys), len(xs)), np.nan)
    for c in candidates:
        if c.value is None:
            continue
        i = int(np.argmin(np.abs(ys - c.y)))
        j = int(np.argmin(np.abs(xs - c.x)))
        grid[i, j] = c.value if np.isnan(grid[i, j]) else max(grid[i, j], c.value)
    dx = (xs[1] - xs[0]) if len(xs) > 1 else spec.xy_step
    dy = (ys[1] - ys[0]) if len(ys) > 1 else spec.xy_step
    extent = (xs[0] - dx / 2, xs[-1] + dx / 2, ys[0] - dy / 2, ys[-1] + dy / 2)
    fig = Figure(figsize=(7, 6), dpi=100)
    ax = fig.add_subplot(1, 1, 1)
    ax.set_facecolor("0.92")
    if np.isfinite(grid).any():
        im = ax.imshow(grid, origin="lower", extent=extent, cmap="viridis", aspect="equal",
                       interpolation="nearest")  # fmt: skip
        fig.colorbar(im, ax=ax, label="margin optimum (best over yaw)")
    pruned = [c for c in candidates if c.status == "pruned"]
    if pruned:
        ax.plot([c.x for c in pruned], [c.y for c in pruned], ".", color="0.55", ms=3,
                label="pruned (no plan can exist)")  # fmt: skip
    failed = [c for c in candidates if c.status in ("no plan", "failed")]
    if failed:
        ax.plot([c.x for c in failed], [c.y for c in failed], "x", color="tab:red", ms=5,
                label="planned, no plan")  # fmt: skip
    for k, xy in enumerate(_path_xy(scene)):
        ax.plot(xy[:, 0], xy[:, 1], "-", color="tab:orange", lw=2, label="path" if k == 0 else None)
    if chosen is not None:
        ax.plot([chosen.x], [chosen.y], "*", color="white", mec="black", ms=16,
                label=f"base (value {chosen.value:.4f})")  # fmt: skip
        r = 0.5 * max(dx, dy, 0.05)
        tip = (chosen.x + r * math.cos(chosen.yaw), chosen.y + r * math.sin(chosen.yaw))
        ax.annotate("", xy=tip, xytext=(chosen.x, chosen.y),
                    arrowprops={"arrowstyle": "->", "color": "black", "lw": 1.5})  # fmt: skip
    pts = [np.array([[extent[0], extent[2]], [extent[1], extent[3]]]), *_path_xy(scene)]
    lo, hi = (
        np.min([p.min(axis=0) for p in pts], axis=0),
        np.max([p.max(axis=0) for p in pts], axis=0),
    )
    pad = 0.05 * float(max(hi - lo)) + 0.02
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_xlabel("base x [m] (world)")
    ax.set_ylabel("base y [m] (world)")
    ax.set_title("base placement: exact margin optimum" + ("" if chosen else " (no base works)"))
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(out)
