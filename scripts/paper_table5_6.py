"""Reproduce Tables 5 and 6, eq. 44 and Figures 23-26 of the seed paper (section V.B).

For the pose of eq. 43 with arm = elbow = wrist = +1 this prints the paper's joint-limit Ψ sets
(Table 5: joints 2, 6; Table 6: joints 1, 3, 5, 7; eq. 44: their intersection) next to the
toolkit's closed-form sets (``robot.joint_limit_intervals``) and the largest difference of an
end point (the paper prints pi as 3.1416, so differences up to ~1e-4 are rounding). It also
writes DIR/fig23_26.png: q1..q7 against Ψ over [-pi, pi] from the analytic IK, the joint
limits dashed, the computed set boundaries as vertical lines and each joint's feasible Ψ set
shaded, plus a summary panel with every per-joint set and their intersection. Exits with
status 1 if any end point differs from the paper by more than 5e-4 rad or a piece is missing.

Run:
    python scripts/paper_table5_6.py [--out DIR] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np

from planner.core.intervals import IntervalSet
from planner.robot.model import Robot, load_robot

T43 = np.array(
    [
        [0.5336, -0.7707, 0.3481, -0.5840],
        [-0.8381, -0.5372, 0.0953, 0.0320],
        [0.1136, -0.3426, -0.9326, 0.2280],
        [0.0, 0.0, 0.0, 1.0],
    ]
)
GC_PAPER = (1, 1, 1)
PI_PAPER = 3.1416
#: Agreement required with the printed 4-decimal values [rad].
AGREE_TOL = 5e-4
#: The paper's values: Table 5 (joints 2, 6), Table 6 (joints 1, 3, 5, 7), eq. 44 ("all").
PAPER: dict[str, list[tuple[float, float]]] = {
    "2": [(-2.4483, 2.4483)],
    "6": [(-2.1080, 1.8828)],
    "1": [(-2.8833, -0.2680), (0.1828, 2.9654)],
    "3": [(-3.0076, 3.0076)],
    "5": [(-PI_PAPER, 2.9363), (3.1216, PI_PAPER)],
    "7": [(-PI_PAPER, PI_PAPER)],
    "all": [(-2.1080, -0.2680), (0.1828, 1.8828)],
}
SOURCE = {"2": "Table 5", "6": "Table 5", "1": "Table 6", "3": "Table 6", "5": "Table 6",
          "7": "Table 6", "all": "eq. 44"}  # fmt: skip


def fmt(pieces: list[tuple[float, float]]) -> str:
    """Pieces as the paper writes them: [lo, hi] ∪ ..."""
    if not pieces:
        return "∅"
    return " ∪ ".join(f"[{lo:.4f}, {hi:.4f}]" for lo, hi in pieces)


def max_diff(paper: list[tuple[float, float]], ours: list[tuple[float, float]]) -> float:
    """Largest end-point difference [rad]; inf if the piece counts differ."""
    if len(paper) != len(ours):
        return math.inf
    return max(max(abs(a - c), abs(b - d)) for (a, b), (c, d) in zip(paper, ours, strict=True))


def compute(robot: Robot) -> tuple[dict[int, IntervalSet], IntervalSet]:
    per = robot.joint_limit_intervals(T43, GC_PAPER, per_joint=True)
    return per, robot.joint_limit_intervals(T43, GC_PAPER)


def table(per: dict[int, IntervalSet], total: IntervalSet) -> tuple[str, list[dict[str, Any]]]:
    rows: list[dict[str, Any]] = []
    for key in ("2", "6", "1", "3", "5", "7", "4", "all"):
        ours = (total if key == "all" else per[int(key)]).intervals
        paper = PAPER.get(key)
        rows.append(
            {
                "set": "Ψ'" if key == "all" else f"Ψ'{key}",
                "source": SOURCE.get(key, "(not tabulated)"),
                "paper": paper,
                "toolkit": [list(p) for p in ours],
                "max_abs_diff": None if paper is None else max_diff(paper, ours),
            }
        )
    lines = [
        "| Set | Paper | Paper value | Toolkit (closed form) | max abs diff [rad] |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        diff = "-" if r["max_abs_diff"] is None else f"{r['max_abs_diff']:.1e}"
        given = "-" if r["paper"] is None else fmt(r["paper"])
        mine = fmt([(p[0], p[1]) for p in r["toolkit"]])
        lines.append(f"| {r['set']} | {r['source']} | {given} | {mine} | {diff} |")
    return "\n".join(lines), rows


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _shade(ax: Any, s: IntervalSet, color: str, alpha: float) -> None:
    for lo, hi in s.intervals:
        ax.axvspan(lo, hi, color=color, alpha=alpha, linewidth=0)


def _boundaries(s: IntervalSet) -> list[float]:
    """End points of the set's arcs, without the ±pi seam of an arc crossing it."""
    out = []
    for lo, hi in s.arcs():
        if lo == -math.pi and hi == math.pi:
            continue
        out += [lo, hi]
    return sorted(set(out))


def plot(robot: Robot, per: dict[int, IntervalSet], total: IntervalSet, path: Path) -> Path:
    """Joint angles against Ψ with limits, boundaries and feasible sets (Figures 23-26)."""
    plt = _pyplot()
    psi = np.linspace(-math.pi, math.pi, 4001)
    q = np.degrees(robot.ik(T43, psi, GC_PAPER))
    fig, axes = plt.subplots(4, 2, figsize=(11, 11.5), dpi=110, sharex=True)
    ticks = [-math.pi, -math.pi / 2, 0.0, math.pi / 2, math.pi]
    labels = ["-π", "-π/2", "0", "π/2", "π"]
    for j in range(7):
        ax = axes.flat[j]
        qj = q[:, j].copy()
        qj[1:][np.abs(np.diff(qj)) > 180.0] = np.nan  # do not draw the ±180° wrap as a line
        _shade(ax, per[j + 1], "tab:green", 0.18)
        ax.plot(psi, qj, color="tab:blue", lw=1.6, label=f"q{j + 1}(Ψ)")
        for lim in (robot.lower[j], robot.upper[j]):
            ax.axhline(np.degrees(lim), color="tab:red", ls="--", lw=1.1)
        bounds = _boundaries(per[j + 1])
        for k, b in enumerate(bounds):
            ax.axvline(b, color="0.25", lw=0.9)
            crowded = k + 1 < len(bounds) and bounds[k + 1] - b < 0.3
            ax.annotate(f"{b:.4f}", (b, 1.0), xycoords=("data", "axes fraction"),
                        xytext=(-9 if crowded else 2, -10), textcoords="offset points",
                        fontsize=7, rotation=90, va="top")  # fmt: skip
        lo, hi = np.degrees(robot.lower[j]), np.degrees(robot.upper[j])
        ax.set_ylim(min(lo, np.nanmin(qj)) - 15, max(hi, np.nanmax(qj)) + 15)
        ax.set_ylabel(f"q{j + 1} [deg]")
        ax.set_title(f"q{j + 1}: feasible Ψ'{j + 1} = {fmt(per[j + 1].intervals)}", fontsize=8.5)
        ax.grid(alpha=0.3)
    ax = axes.flat[7]
    for j in range(7):
        for lo, hi in per[j + 1].intervals:
            ax.plot([lo, hi], [7 - j, 7 - j], color="tab:green", lw=6, solid_capstyle="butt")
    for lo, hi in total.intervals:
        ax.plot([lo, hi], [0, 0], color="black", lw=8, solid_capstyle="butt")
        ax.axvspan(lo, hi, color="0.6", alpha=0.25, linewidth=0)
    ax.set_yticks(range(8), ["Ψ' (eq. 44)"] + [f"Ψ'{j}" for j in range(7, 0, -1)])
    ax.set_ylim(-0.8, 7.8)
    ax.set_title(f"Intersection Ψ' = {fmt(total.intervals)}", fontsize=8.5)
    ax.grid(alpha=0.3, axis="x")
    for ax in axes[-1]:
        ax.set_xlabel("arm angle Ψ [rad]")
        ax.set_xticks(ticks, labels)
        ax.set_xlim(-math.pi, math.pi)
    for ax in axes.flat:
        ax.tick_params(labelbottom=True)
    fig.suptitle(
        "Joint angles over the self-motion of the eq. 43 pose, arm = elbow = wrist = +1\n"
        "(cf. paper Figs. 23-26; dashed: joint limits, vertical lines: computed set boundaries, "
        "green: feasible Ψ)",
        fontsize=10,
    )
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("out/paper"), help="output folder")
    parser.add_argument("--json", action="store_true", help="print the table as JSON instead")
    args = parser.parse_args()
    robot = load_robot()
    per, total = compute(robot)
    text, rows = table(per, total)
    png = plot(robot, per, total, args.out / "fig23_26.png")
    worst = max(r["max_abs_diff"] for r in rows if r["max_abs_diff"] is not None)
    agree = worst <= AGREE_TOL
    if args.json:
        doc = {"rows": rows, "max_abs_diff": worst, "agree": agree, "figure": str(png)}
        print(json.dumps(doc, indent=2, ensure_ascii=False))
    else:
        print("Pose of eq. 43, arm = elbow = wrist = +1 (the paper prints pi as 3.1416)\n")
        print(text)
        print(
            f"\nLargest end-point difference: {worst:.1e} rad "
            f"({'within' if agree else 'NOT within'} {AGREE_TOL:g} rad)"
        )
        print(f"Wrote {png}")
    if not agree:
        sys.exit(1)


if __name__ == "__main__":
    main()
