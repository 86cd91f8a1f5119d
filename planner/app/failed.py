"""Outputs of a failed plan: summary.json (success false, reason, per-GC furthest s), map plot."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from planner.errors import NoPlanError


def write_failure(exc: NoPlanError, out: Path, *, plots: bool = True) -> dict[str, Any]:
    """Write summary.json (and feasibility_map.png with the blocking point) for a failed plan.

    Args:
        exc: the refusal; a `planner.planning.connectivity.BlockedPathError` also gives the
            per-configuration analysis and the map of the configuration that got furthest.
        out: the output folder (created).
        plots: write the PNG.

    Returns:
        The summary written.
    """
    out.mkdir(parents=True, exist_ok=True)
    gc = getattr(exc, "gc", None)
    summary: dict[str, Any] = {
        "success": False,
        "reason": str(exc),
        "s": None if not math.isfinite(exc.s) else round(float(exc.s), 6),
        "gc": None if gc is None else list(gc),
        "psi": None if exc.psi is None else round(float(exc.psi), 6),
        "blocker": None if exc.blocker is None else str(exc.blocker),
        "files": {},
    }
    components = getattr(exc, "components", None)
    if components:
        from planner.planning.follow import furthest_json

        summary["configurations"] = furthest_json(components)
    maps = getattr(exc, "maps", None) or {}
    fmap = maps.get(gc) if gc is not None else None
    if plots and fmap is not None and gc is not None:
        from planner.app.plots import plot_feasibility_map

        png = out / "feasibility_map.png"
        label = f"blocked: {exc.blocker}" if exc.blocker is not None else "blocked"
        plot_feasibility_map(
            fmap,
            png,
            blocked=(float(exc.s), exc.psi, label),
            title=f"no plan: gc {tuple(gc)} (grey: limits only, green: feasible)",
        )
        summary["files"]["feasibility_map"] = str(png)
    path = out / "summary.json"
    summary["files"]["summary"] = str(path)
    path.write_text(json.dumps(summary, indent=2) + "\n")
    return summary
