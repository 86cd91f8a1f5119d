"""scene.yaml of `planner place`: the input scene with the chosen ``robot.base``, no placement."""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml
from numpy.typing import NDArray

from planner.errors import OutputError

if TYPE_CHECKING:
    from planner.app.scene import Scene

__all__ = ["placed_scene_mapping", "write_placed_scene"]


def _plain(value: Any) -> Any:
    """The YAML value as plain dicts, lists and Python scalars."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def placed_scene_mapping(scene: Scene, base: NDArray[np.float64]) -> dict[str, Any]:
    """The scene's YAML mapping with ``robot.base`` set to `base` and ``placement`` removed.

    File names (``robot.urdf`` as a path, ``robot.package_paths``, mesh ``file``) are made
    absolute, so that the file works from any folder.

    Args:
        scene: a scene loaded from a file (`Scene.source` set).
        base: (4, 4) base pose in the world frame [m].

    Raises:
        OutputError: the scene has no source file.
    """
    from planner.app.scene.yaml_loader import load_yaml_file
    from planner.core.poses import matrix_to_rpy

    if scene.source is None:
        raise OutputError("scene.yaml: the scene was not read from a file", "scene.yaml")
    folder = scene.source.parent
    data = _plain(load_yaml_file(scene.source))
    data.pop("placement", None)
    robot = dict(data.get("robot") or {})
    robot["base"] = {
        "xyz": [round(float(v), 12) for v in base[:3, 3]],
        "rpy": [round(float(v), 12) for v in matrix_to_rpy(base[:3, :3])],
    }
    if isinstance(scene.robot.urdf, Path):
        robot["urdf"] = str(scene.robot.urdf)
    if scene.robot.package_paths:
        robot["package_paths"] = [str(p) for p in scene.robot.package_paths]
    data["robot"] = robot
    for obs in data.get("obstacles") or []:
        if isinstance(obs, dict) and isinstance(obs.get("file"), str):
            p = Path(obs["file"]).expanduser()
            obs["file"] = str(p if p.is_absolute() else (folder / p).resolve())
    order = ["robot", *[k for k in data if k != "robot"]]
    return {k: data[k] for k in order}


def write_placed_scene(scene: Scene, base: NDArray[np.float64], path: Path) -> None:
    """Write `placed_scene_mapping` to `path` (YAML; replaced atomically)."""
    text = "# written by `planner place`: the input scene at the chosen base\n" + yaml.safe_dump(
        placed_scene_mapping(scene, base), sort_keys=False, default_flow_style=None
    )
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)
