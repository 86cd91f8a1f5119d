"""The scenes shipped in ``configs/scenes/``: their names and file paths."""

from __future__ import annotations

from pathlib import Path

from planner.core.data import data_path
from planner.errors import PlannerError, SceneError

__all__ = ["packaged_scene_path", "packaged_scenes"]


def _scenes_dir() -> Path | None:
    try:
        return data_path("configs", "scenes")
    except PlannerError:
        return None


def packaged_scenes() -> tuple[str, ...]:
    """Names (file stems) of the scenes shipped in ``configs/scenes/``, sorted."""
    folder = _scenes_dir()
    if folder is None:
        return ()
    return tuple(sorted(p.stem for p in folder.iterdir() if p.suffix in (".yaml", ".yml")))


def packaged_scene_path(name: str) -> Path:
    """Path of a packaged scene by name (``"default"`` or ``"default.yaml"``).

    Raises:
        SceneError: no such packaged scene (the message lists those available).
    """
    folder = _scenes_dir()
    if folder is not None and Path(name).name == name:
        for candidate in (name, f"{name}.yaml", f"{name}.yml"):
            p = folder / candidate
            if p.suffix in (".yaml", ".yml") and p.is_file():
                return p
    available = ", ".join(packaged_scenes()) or "none"
    raise SceneError(f"unknown packaged scene {name!r} (available: {available})")
