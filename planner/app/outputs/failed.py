"""Outputs of a failed plan: summary.json (success false, reason, per-GC furthest s), map plot."""

from __future__ import annotations

import json
import logging
import math
from pathlib import Path
from typing import Any

from planner.errors import NoPlanError

log = logging.getLogger(__name__)


def write_failure(
    exc: NoPlanError,
    out: Path,
    *,
    plots: bool = True,
    view: bool = False,
    scene: Any = None,
) -> dict[str, Any]:
    """Write summary.json (and feasibility_map.png with the blocking point, and the 3-D view of
    the blocking pose) for a failed plan: a set that replaces the previous run's whole
    (`planner.app.outputs.atomic`), summary.json last.

    Args:
        exc: the refusal; a `planner.planning.maps.connectivity.BlockedPathError` also gives the
            per-configuration analysis and the map of the configuration that got furthest.
        out: the output folder (created).
        plots: write the PNG.
        view: write scene.html (needs `scene`); a view that cannot be drawn is logged and left
            out, the failure to report stays the plan's.
        scene: the scene that failed (for the view).

    Returns:
        The summary written.
    """
    from planner.app.outputs import prepare_out_dir, release_out_dir

    gc = getattr(exc, "gc", None)
    summary: dict[str, Any] = {
        "success": False,
        "reason": str(exc),
        "s": None if not math.isfinite(exc.s) else round(float(exc.s), 6),
        "gc": None if gc is None else list(gc),
        "psi": None if exc.psi is None else round(float(exc.psi), 6),
        "blocker": None if exc.blocker is None else str(exc.blocker),
        "segment": exc.segment,
        "files": {},
    }
    components = getattr(exc, "components", None)
    if components:
        from planner.planning.strategies.follow import furthest_json

        summary["configurations"] = furthest_json(components)
    maps = getattr(exc, "maps", None) or {}
    fmap = maps.get(gc) if gc is not None else None
    out = prepare_out_dir(out)
    try:
        _write_set(summary, exc, out, fmap, plots=plots, view=view, scene=scene)
    finally:
        release_out_dir(out)
    return summary


def _write_set(
    summary: dict[str, Any],
    exc: NoPlanError,
    out: Path,
    fmap: Any,
    *,
    plots: bool,
    view: bool,
    scene: Any,
) -> None:
    from planner.app.outputs import output_names
    from planner.app.outputs.atomic import AtomicFiles

    gc = getattr(exc, "gc", None)
    with AtomicFiles(out, replaces=output_names(out)) as files:
        if plots and fmap is not None and gc is not None:
            from planner.app.outputs.plots import plot_feasibility_map

            label = f"blocked: {exc.blocker}" if exc.blocker is not None else "blocked"
            plot_feasibility_map(
                fmap,
                files.path("feasibility_map.png"),
                blocked=(float(exc.s), exc.psi, label),
                title=f"no plan: gc {tuple(gc)} (grey: limits only, green: feasible)",
            )
            summary["files"]["feasibility_map"] = str(out / "feasibility_map.png")
        if view and scene is not None:
            from planner.app.outputs.view import write_failure_view

            try:
                write_failure_view(scene, exc, files.path("scene.html"))
                summary["files"]["view"] = str(out / "scene.html")
            except Exception as view_exc:  # the failure to report is the plan's, not the view's
                log.warning("no 3-D view of the failure: %s: %s", type(view_exc).__name__, view_exc)
        summary["files"]["summary"] = str(out / "summary.json")
        files.path("summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        files.commit()
