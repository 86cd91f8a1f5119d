"""Plots: the feasible (s, Ψ) map with the planned Ψ(s), and joints against time with limits."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from planner.core.angles import wrap_angle


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _slabs(edges: Any, sets: Sequence[Any], color: str, alpha: float) -> Any:
    """One collection of rectangles: slice k's intervals of ``sets`` between edges k and k+1
    (one artist for the whole map: a fill per interval costs ~5 ms each to draw)."""
    from matplotlib.collections import PolyCollection

    boxes = [
        ((x0, lo), (x1, lo), (x1, hi), (x0, hi))
        for x0, x1, slice_set in zip(edges[:-1], edges[1:], sets, strict=True)
        for lo, hi in slice_set.intervals
    ]
    return PolyCollection(boxes, facecolors=color, alpha=alpha, linewidths=0, edgecolors="none")


def plot_feasibility_map(
    fmap: Any,
    out: Path,
    *,
    psi_path: Any = None,
    title: str = "",
    margin: Any = None,
    blocked: tuple[float, float | None, str] | None = None,
    free_grid: Any = None,
) -> Path:
    """Draw F(s) with Ψ(s) on top; write PNG.

    Args:
        fmap: the feasibility map.
        out: the PNG file.
        psi_path: the planned Ψ(s) (black line), or None.
        title: the title (default: names the configuration).
        margin: optional ``(s (K,), psi (N,), values (K, N))``: the margin objective on a grid,
            shaded inside the feasible set (darker green: more margin); without it the
            feasible set is plain green.
        blocked: optional ``(s, psi or None, label)``: the point where the plan is blocked,
            marked with a red cross (a red line at s when psi is None).
        free_grid: optional ``(s (K,), psi (N,), free (K, N))``: collision-free cells of a map
            without collision sets (`planner.app.outputs.map_display.feasible_grid`), drawn
            light green under the margin shading.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.5), dpi=110)
    s = fmap.s
    edges = np.concatenate([[s[0]], 0.5 * (s[1:] + s[:-1]), [s[-1]]])
    ax.add_collection(_slabs(edges, fmap.limits, "0.82", 1.0))
    if margin is None and free_grid is None:  # a limits-only map's "feasible" is its limits
        ax.add_collection(_slabs(edges, fmap.feasible, "tab:green", 0.55))
    if free_grid is not None:
        from matplotlib.colors import ListedColormap

        gs, gp, gfree = free_grid
        cells = np.ma.masked_where(~np.asarray(gfree, dtype=bool), np.ones(np.shape(gfree))).T
        ax.pcolormesh(gs, gp, cells, cmap=ListedColormap(["#b8e0b0"]), shading="nearest")
    if margin is not None:
        ms, mp, mv = margin
        vals = np.ma.masked_invalid(np.where(np.isfinite(mv), mv, np.nan)).T
        mesh = ax.pcolormesh(ms, mp, vals, cmap="Greens", shading="nearest", vmin=0.0)
        fig.colorbar(mesh, ax=ax, label="margin (joint / joint_scale, clearance / scale)")
    if psi_path is not None:
        ss = np.linspace(0.0, 1.0, 1000)
        psi = wrap_angle(np.asarray(psi_path.psi_at(ss), dtype=float))
        jumps = np.flatnonzero(np.abs(np.diff(psi)) > np.pi)
        psi[jumps] = np.nan
        ax.plot(ss, psi, color="black", lw=1.8, label="planned Ψ(s)")
    if blocked is not None:
        bs, bp, label = blocked
        if bp is None:
            ax.axvline(bs, color="tab:red", lw=1.5, label=label)
        else:
            ax.plot([bs], [bp], "x", color="tab:red", ms=12, mew=3, label=label)
    if psi_path is not None or blocked is not None:
        ax.legend(loc="upper right")
    ax.set_xlim(0, 1)
    ax.set_ylim(-np.pi, np.pi)
    ax.set_xlabel("path parameter s")
    ax.set_ylabel("arm angle Ψ [rad]")
    note = "; light green: free on a 1° grid" if free_grid is not None else ""
    ax.set_title(title or f"feasible arm angles, gc {tuple(fmap.gc)} (grey: limits only{note})")
    # a fixed layout: tight_layout measures every text twice (~0.3 s per figure)
    fig.subplots_adjust(left=0.08, right=0.99 if margin is None else 1.0, bottom=0.11, top=0.93)
    fig.savefig(out)
    plt.close(fig)
    return out


def plot_joints(
    traj: Any,
    robot: Any,
    out: Path,
    *,
    segments: Sequence[tuple[float, float]] | None = None,
    names: Sequence[str] = (),
    jerk_limits: Any = None,
) -> Path:
    """Joint positions, velocities and jerks against time, with their limits; write PNG.

    The jerk is that of the control steps
    (`planner.planning.timing.jerk_profile.sampled_jerk`), drawn as a step per control period.

    Args:
        traj: the trajectory (t, q, dq).
        robot: the arm (limits).
        out: the PNG file.
        segments: (start, end) time [s] of each task segment: the boundaries are drawn as
            vertical lines and the segments named (from `names`) above the top row.
        names: the segments' names.
        jerk_limits: (7,) jerk limits [rad/s^3] drawn dashed (None: none drawn).
    """
    from planner.planning.timing.jerk_profile import sampled_jerk

    plt = _pyplot()
    fig, axes = plt.subplots(7, 3, figsize=(14, 11), dpi=100, sharex=True)
    jerk = sampled_jerk(traj.t, traj.ddq)
    vel = robot.velocity_limits
    cuts = sorted({t for _, t in segments[:-1]}) if segments else []
    for j in range(7):
        for ax in axes[j]:
            for t in cuts:
                ax.axvline(t, color="0.45", ls=":", lw=0.9)
        a, b, c = axes[j]
        a.plot(traj.t, traj.q[:, j], color="tab:blue", lw=1.2)
        for lim in (robot.lower[j], robot.upper[j]):
            a.axhline(lim, color="tab:red", ls="--", lw=0.8)
        a.set_ylabel(f"q{j + 1} [rad]")
        b.plot(traj.t, traj.dq[:, j], color="tab:orange", lw=1.2)
        for lim in (-vel[j], vel[j]):
            b.axhline(lim, color="tab:red", ls="--", lw=0.8)
        b.set_ylabel(f"dq{j + 1} [rad/s]")
        if jerk.size:
            c.step(traj.t[:-1], jerk[:, j], where="post", color="tab:purple", lw=1.0)
        if jerk_limits is not None:
            for lim in (-jerk_limits[j], jerk_limits[j]):
                c.axhline(lim, color="tab:red", ls="--", lw=0.8)
        c.set_ylabel(f"jerk{j + 1} [rad/s³]")
    axes[-1][0].set_xlabel("t [s]")
    axes[-1][1].set_xlabel("t [s]")
    axes[-1][2].set_xlabel("t [s]")
    for ax in axes[0] if segments else ():
        for k, (t0, t1) in enumerate(segments or ()):
            if t1 > t0 and k < len(names):
                ax.text(0.5 * (t0 + t1), 1.02, names[k], transform=ax.get_xaxis_transform(),
                        ha="center", va="bottom", fontsize=7, color="0.3")  # fmt: skip
    top = " (segments dotted)" if segments else ""
    axes[0][0].set_title(f"joint positions (limits dashed){top}", pad=14 if segments else 6)
    axes[0][1].set_title(f"joint velocities (limits dashed){top}", pad=14 if segments else 6)
    axes[0][2].set_title(f"joint jerks per control step (limits dashed){top}",
                         pad=14 if segments else 6)  # fmt: skip
    fig.subplots_adjust(left=0.06, right=0.99, bottom=0.045, top=0.955, hspace=0.18, wspace=0.3)
    fig.savefig(out)
    plt.close(fig)
    return out
