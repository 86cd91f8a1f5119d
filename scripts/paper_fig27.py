"""Reproduce Figure 27 of the seed paper: the obstacle-free arm-angle range of one goal pose.

The scene configs/scenes/paper_fig27.yaml places a cuboid and a cylinder beside the arm; the
goal pose is the end of its task path, the configuration the scene's ``task.gc``. The script

* computes the collision-free Ψ set (certified scan, boundaries to 1e-4 rad) and prints it next
  to the paper's [1.5584, 2.1784];
* plots the clearance (minimum signed distance over all checked pairs, and over the obstacle
  pairs alone) against Ψ with the free intervals shaded -> ``fig27_clearance.png``;
* draws the arm as the segments S-E-W-T with the obstacles, in 3-D, at both ends and the middle
  of every free interval (Figure 28 of the paper) -> ``fig27_arm.png``.

Run:
    python scripts/paper_fig27.py --out DIR [--scene configs/scenes/paper_fig27.yaml]
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from planner.app.scene import load_scene
from planner.robot.ik import GC
from planner.sets.collision import CollisionModel, arm_points

REPO = Path(__file__).resolve().parents[1]
PAPER_INTERVAL = (1.5584, 2.1784)


def _box_edges(size: Any, pose: np.ndarray) -> list[np.ndarray]:
    h = np.asarray(size, dtype=float) / 2
    c = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * h
    w = c @ pose[:3, :3].T + pose[:3, 3]
    return [w[[i, j]] for i in range(8) for j in range(i + 1, 8) if bin(i ^ j).count("1") == 1]


def _cylinder_edges(radius: float, length: float, pose: np.ndarray) -> list[np.ndarray]:
    a = np.linspace(0, 2 * math.pi, 41)
    out = []
    for z in (-length / 2, length / 2):
        ring = np.stack([radius * np.cos(a), radius * np.sin(a), np.full_like(a, z)], axis=1)
        out.append(ring @ pose[:3, :3].T + pose[:3, 3])
    for t in a[:-1:10]:
        seg = np.array(
            [
                [radius * math.cos(t), radius * math.sin(t), -length / 2],
                [radius * math.cos(t), radius * math.sin(t), length / 2],
            ]
        )
        out.append(seg @ pose[:3, :3].T + pose[:3, 3])
    return out


def _sphere_edges(radius: float, pose: np.ndarray) -> list[np.ndarray]:
    a = np.linspace(0, 2 * math.pi, 41)
    rings = [
        np.stack([np.cos(a), np.sin(a), 0 * a], 1),
        np.stack([np.cos(a), 0 * a, np.sin(a)], 1),
        np.stack([0 * a, np.cos(a), np.sin(a)], 1),
    ]
    return [radius * r + pose[:3, 3] for r in rings]


def obstacle_edges(ob: Any) -> list[np.ndarray]:
    """Polylines (each (k, 3), world frame) outlining a scene obstacle."""
    pose = np.asarray(ob.pose, dtype=float)
    if ob.type == "box":
        return _box_edges(ob.size, pose)
    if ob.type in ("cylinder", "capsule"):
        length = ob.length + (2 * ob.radius if ob.type == "capsule" else 0.0)
        return _cylinder_edges(ob.radius, length, pose)
    if ob.type == "sphere":
        return _sphere_edges(ob.radius, pose)
    v = np.asarray(ob.vertices) @ pose[:3, :3].T + pose[:3, 3]
    return [v[[f[0], f[1], f[2], f[0]]] for f in np.asarray(ob.faces)]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, required=True, help="folder for the PNG files")
    ap.add_argument("--scene", type=Path, default=REPO / "configs" / "scenes" / "paper_fig27.yaml")
    ap.add_argument("--samples", type=int, default=2000, help="Ψ samples of the clearance plot")
    args = ap.parse_args(argv)

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scene = load_scene(args.scene)
    if scene.task is None or scene.task.path is None:
        ap.error(f"{args.scene}: the scene needs a task path (its end is the goal pose)")
    model = CollisionModel.from_scene(scene)
    robot = model.robot
    T = scene.task.path.build().pose(1.0)
    gc = GC.coerce(scene.task.gc if scene.task.gc is not None else (1, 1, 1))
    res = model.collision_free(T, gc)
    free = res.free
    print(f"goal pose (tip, world):\n{np.array2string(T, precision=4, suppress_small=True)}")
    print(f"configuration {tuple(gc)}; collision-free Ψ: {free.to_list()}")
    print(f"paper, Figure 27: [{PAPER_INTERVAL[0]}, {PAPER_INTERVAL[1]}]")
    print(
        f"scan: {res.stats.n_queries} coal queries, {res.stats.n_samples} samples, "
        f"{res.stats.time_s * 1e3:.1f} ms; joint-limit set {robot.joint_limit_intervals(T, gc)}"
    )

    psi = np.linspace(-math.pi, math.pi, args.samples)
    c = model.clearance(T, gc, psi)
    args.out.mkdir(parents=True, exist_ok=True)

    fig, ax = plt.subplots(figsize=(9, 4.5))
    ax.plot(psi, c.distance, color="k", lw=1.2, label="clearance (all pairs)")
    ax.plot(psi, c.obstacle_distance, color="tab:blue", lw=0.8, ls="--", label="robot-obstacle")
    ax.axhline(model.margin, color="tab:red", lw=0.8, label=f"margin {model.margin:g} m")
    for k, (lo, hi) in enumerate(free.intervals):
        ax.axvspan(
            lo, hi, color="tab:green", alpha=0.25, label="collision-free" if k == 0 else None
        )
        for x in (lo, hi):
            ax.axvline(x, color="tab:green", lw=0.8)
            ax.annotate(f"{x:.4f}", (x, ax.get_ylim()[1]), fontsize=8, ha="center", va="bottom")
    ax.axvspan(*PAPER_INTERVAL, ymax=0.04, color="tab:orange", label="paper [1.5584, 2.1784]")
    ax.set_xlabel("arm angle Ψ [rad]")
    ax.set_ylabel("minimum signed distance [m]")
    ax.set_xlim(-math.pi, math.pi)
    ax.legend(loc="lower left", fontsize=8)
    ax.set_title(f"Figure 27 set-up: clearance over Ψ, GC {tuple(gc)}", fontsize=10)
    fig.tight_layout()
    p1 = args.out / "fig27_clearance.png"
    fig.savefig(p1, dpi=130)
    plt.close(fig)

    marks = [v for lo, hi in free.intervals for v in (lo, 0.5 * (lo + hi), hi)]
    fig = plt.figure(figsize=(7, 6))
    ax3: Any = fig.add_subplot(projection="3d")
    for ob in scene.obstacles:
        for e in obstacle_edges(ob):
            ax3.plot(*e.T, color="0.5", lw=0.7)
    if marks:
        pts = arm_points(robot, robot.ik(T, np.array(marks), gc))
        colours = plt.cm.viridis(np.linspace(0, 1, len(marks)))
        for p, col, m in zip(pts, colours, marks, strict=True):
            ax3.plot(*p.T, "-o", color=col, lw=2, ms=3, label=f"Ψ = {m:.4f}")
        ax3.scatter(*pts[0, 0], color="k", s=20)
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("z [m]")
    ax3.set_box_aspect((1, 1, 1))
    lim = np.array([ax3.get_xlim(), ax3.get_ylim(), ax3.get_zlim()])
    mid, half = lim.mean(axis=1), (lim[:, 1] - lim[:, 0]).max() / 2
    ax3.set_xlim(mid[0] - half, mid[0] + half)
    ax3.set_ylim(mid[1] - half, mid[1] + half)
    ax3.set_zlim(mid[2] - half, mid[2] + half)
    ax3.legend(fontsize=7, loc="upper left")
    ax3.set_title("arm S-E-W-T at the ends and middle of the free interval", fontsize=10)
    fig.tight_layout()
    p2 = args.out / "fig27_arm.png"
    fig.savefig(p2, dpi=130)
    plt.close(fig)
    print(f"wrote {p1} and {p2}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
