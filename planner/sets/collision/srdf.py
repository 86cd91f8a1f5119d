"""SRDF files beside a URDF: read and write the ``<disable_collisions>`` entries.

Only ``<disable_collisions link1="" link2="" reason=""/>`` is used (every other SRDF element
is ignored). Every listed pair is skipped whatever its reason, as in MoveIt ("Adjacent",
"Always", "Never", "Default", "User").

The file is parsed with ``xml.etree.ElementTree`` rather than Pinocchio's SRDF support
(``pinocchio.removeCollisionPairs``): that function edits the collision pairs of a Pinocchio
``GeometryModel``, which this package does not use (it checks link pairs itself), and it does not
say which entry of a bad file is wrong. Expat, behind ElementTree, fetches no external entities.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Iterable
from pathlib import Path
from typing import NamedTuple
from xml.sax.saxutils import quoteattr

from planner.errors import InputError

#: Reason MoveIt's setup assistant gives to pairs of links joined by a joint.
ADJACENT = "Adjacent"
#: Reason MoveIt's setup assistant gives to pairs found in contact in every sample.
ALWAYS = "Always"


class DisabledPair(NamedTuple):
    """One ``<disable_collisions>`` entry.

    Attributes:
        link1, link2: URDF link names.
        reason: the entry's reason ("" if none is given).
        where: ``FILE: disable_collisions[k]`` (k counts from 0), for error messages.
    """

    link1: str
    link2: str
    reason: str
    where: str


def srdf_path(urdf_path: Path) -> Path:
    """The SRDF beside a robot description: same folder, same stem, suffix ``.srdf``.

    ``arm.urdf`` and ``arm.urdf.xacro`` both map to ``arm.srdf``.
    """
    name = urdf_path.name
    for suffix in (".xacro", ".urdf"):
        if name.endswith(suffix):
            name = name[: -len(suffix)]
    return urdf_path.with_name(name + ".srdf")


def read_disabled_pairs(path: Path) -> tuple[DisabledPair, ...]:
    """The ``<disable_collisions>`` entries of an SRDF file, in file order.

    Raises:
        InputError: the file cannot be read, is not XML, has no ``<robot>`` root, or an entry
            lacks ``link1`` / ``link2`` (one line naming the file and the entry).
    """
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise InputError(f"{path}: not a valid SRDF (XML): {exc}") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read the SRDF: {exc.strerror or exc}") from None
    if root.tag != "robot":
        raise InputError(f"{path}: not an SRDF: the root element is <{root.tag}>, not <robot>")
    out = []
    for k, el in enumerate(root.iter("disable_collisions")):
        where = f"{path}: disable_collisions[{k}]"
        links = []
        for attr in ("link1", "link2"):
            value = (el.get(attr) or "").strip()
            if not value:
                raise InputError(f"{where}: missing attribute {attr}")
            links.append(value)
        out.append(DisabledPair(links[0], links[1], el.get("reason", ""), where))
    return tuple(out)


def srdf_text(robot_name: str, pairs: Iterable[tuple[str, str, str]], comment: str = "") -> str:
    """An SRDF document that disables the given (link1, link2, reason) pairs.

    Args:
        robot_name: the ``<robot name>``.
        pairs: (link1, link2, reason) per ``<disable_collisions>`` entry.
        comment: a line written as an XML comment above the entries ("" for none).
    """
    lines = ['<?xml version="1.0"?>']
    if comment:
        lines.append(f"<!-- {comment.replace('--', '- -')} -->")
    lines.append(f"<robot name={quoteattr(robot_name)}>")
    lines += [
        f"  <disable_collisions link1={quoteattr(a)} link2={quoteattr(b)} reason={quoteattr(r)}/>"
        for a, b, r in pairs
    ]
    lines.append("</robot>")
    return "\n".join(lines) + "\n"
