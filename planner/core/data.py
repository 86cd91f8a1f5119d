"""Locate data shipped with the package (robot models, scenes) in a wheel or a source checkout."""

from __future__ import annotations

import logging
from pathlib import Path

from planner.errors import PlannerError

logger = logging.getLogger(__name__)

_PACKAGE_DIR = Path(__file__).resolve().parents[1]

#: Where data is searched, in order: inside an installed wheel (pyproject force-includes
#: ``urdf`` and ``configs`` into ``planner/_data/``), then the root of a source checkout.
DATA_ROOTS: tuple[Path, ...] = (_PACKAGE_DIR / "_data", _PACKAGE_DIR.parent)


def data_path(*parts: str) -> Path:
    """Absolute path of a packaged data file or folder, e.g. ``data_path("urdf", "iiwa14.urdf")``.

    Args:
        parts: path components below the data root (``urdf/...`` or ``configs/...``).

    Returns:
        The first existing candidate among :data:`DATA_ROOTS`.

    Raises:
        PlannerError: no candidate exists.
    """
    for root in DATA_ROOTS:
        candidate = root.joinpath(*parts)
        if candidate.exists():
            return candidate
    rel = "/".join(parts)
    tried = ", ".join(str(root.joinpath(*parts)) for root in DATA_ROOTS)
    raise PlannerError(f"packaged data not found: {rel} (looked in {tried})")
