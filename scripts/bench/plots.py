"""Benchmark plots: success rate, planning time, adjustments and tool deviation per task."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from bench.metrics import values
from bench.suite import PATH_METHODS, REACH_METHODS, Suite


def write_plots(rows: list[dict[str, Any]], suite: Suite, out: Path) -> list[str]:
    """Success rate, planning time, adjustments and tool deviation per task and method."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    methods = [
        m for m in PATH_METHODS + REACH_METHODS if m in suite.path_methods + suite.reach_methods
    ]
    colors = {m: plt.get_cmap("tab10")(i) for i, m in enumerate(methods)}
    files = []

    def grouped(kind: str, ax: Any, key: str, how: str, log: bool, ylabel: str) -> None:
        tasks = [t.name for t in suite.tasks if t.kind == kind]
        ms = suite.path_methods if kind == "path" else suite.reach_methods
        width = 0.8 / max(1, len(ms))
        for j, m in enumerate(ms):
            xs, ys, pts = [], [], []
            for i, t in enumerate(tasks):
                rs = [r for r in rows if r["task"] == t and r["method"] == m]
                if not rs:
                    continue
                x = i + (j - (len(ms) - 1) / 2) * width
                if how == "rate":
                    xs.append(x)
                    ys.append(100.0 * sum(bool(r["success"]) for r in rs) / len(rs))
                else:
                    v = values(rs, key, success_only=(how == "success"))
                    v = v[v > 0] if log else v
                    if v.size:
                        xs.append(x)
                        ys.append(float(np.median(v)))
                    for ok, marker in ((True, "."), (False, "x")):
                        sel = [r for r in rs if bool(r["success"]) == ok]
                        w = values(sel, key, success_only=(how == "success"))
                        w = w[w > 0] if log else w
                        if w.size:
                            pts.append((x, w, marker))
            ax.bar(xs, ys, width=width, color=colors[m], label=m, alpha=0.8)
            for x, v, marker in pts:
                color = "k" if marker == "." else "r"
                ax.plot(np.full(v.size, x), v, marker, color=color, ms=3, alpha=0.6)
        ax.set_xticks(range(len(tasks)))
        ax.set_xticklabels(tasks, rotation=20, ha="right", fontsize=8)
        ax.set_ylabel(ylabel)
        if log:
            ax.set_yscale("log")
        ax.legend(fontsize=7)
        ax.grid(axis="y", alpha=0.3)

    specs = [
        ("success_rate", "planning_time_s", "rate", False, "success [%]"),
        (
            "planning_time",
            "planning_time_s",
            "all",
            True,
            "planning time [s] (bar: median; x: failed run)",
        ),
        ("adjustments", "adjustments", "all", True, "adjustments (bar: median; x: failed run)"),
    ]
    for name, key, how, log, label in specs:
        kinds = [k for k in ("path", "reach") if any(t.kind == k for t in suite.tasks)]
        fig, axes = plt.subplots(1, len(kinds), figsize=(6.5 * len(kinds), 4.2), squeeze=False)
        for ax, kind in zip(axes[0], kinds, strict=True):
            grouped(kind, ax, key, how, log, label)
            ax.set_title(f"{kind} tasks")
        fig.tight_layout()
        f = out / f"{name}.png"
        fig.savefig(f, dpi=110)
        plt.close(fig)
        files.append(str(f))
    if any(t.kind == "reach" for t in suite.tasks):
        fig, ax = plt.subplots(figsize=(6.5, 4.2))
        grouped(
            "reach",
            ax,
            "goal_adjustments",
            "all",
            True,
            "goal adjustments (bar: median; x: failed run)",
        )
        ax.set_title("choosing the goal configuration (paper section VI)")
        fig.tight_layout()
        f = out / "goal_adjustments.png"
        fig.savefig(f, dpi=110)
        plt.close(fig)
        files.append(str(f))
    if any(t.kind == "path" for t in suite.tasks):
        fig, ax = plt.subplots(figsize=(6.5, 4.2))
        grouped("path", ax, "tool_dev_mm", "success", True, "max tool deviation [mm] (successes)")
        ax.set_title("tool deviation from the required path")
        fig.tight_layout()
        f = out / "tool_deviation.png"
        fig.savefig(f, dpi=110)
        plt.close(fig)
        files.append(str(f))
    return files
