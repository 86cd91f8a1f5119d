"""The placement's files: placement.json (atomically), placement.png and the placed scene.yaml."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from planner.app.placement.result import Candidate, PlacementResult

if TYPE_CHECKING:
    from planner.app.scene import Scene

#: Files `place` writes beside the plan's own outputs.
PLACEMENT_NAMES = ("placement.json", "placement.png", "scene.yaml")


def prepare_folder(out: Path) -> Path:
    from planner.app.outputs import prepare_out_dir

    folder = prepare_out_dir(out)
    for name in PLACEMENT_NAMES:
        p = folder / name
        if p.is_file() or p.is_symlink():
            p.unlink()
    return folder


def write_json(path: Path, payload: dict[str, Any]) -> None:
    import json
    import os

    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(payload, indent=2) + "\n")
    os.replace(tmp, path)


def write_placement(
    out: Path,
    payload: dict[str, Any],
    scene: Scene,
    result: PlacementResult | None,
    candidates: Sequence[Candidate],
    plots: bool,
) -> None:
    write_json(out / "placement.json", payload)
    if plots:
        from planner.app.placement.plot import plot_placement

        chosen = None if result is None else result.candidate
        plot_placement(scene, candidates, chosen, out / "placement.png")
    if result is not None:
        from planner.app.placement.scene import write_placed_scene

        write_placed_scene(scene, result.base, out / "scene.yaml")
