"""Robot description files -> checked URDF text: xacro expansion, packages, meshes, URDF quirks.

What vendors ship is not always what a URDF parser takes: xacro macro packages (``$(find pkg)``,
``package://`` meshes), negative velocity limits, meshes left out of a download. This module
reads such a file into URDF text that Pinocchio parses without surprises:

* ``.xacro`` files are expanded by xacrodoc (ROS-free; the ``xacro`` extra), with xacro
  arguments, in a child process with CPU-time and memory limits; ``$(find pkg)`` and
  ``package://pkg/...`` are looked up in the given package paths, then ``ROS_PACKAGE_PATH``,
  then the folders above the file;
* mesh file names are made absolute; a collision mesh whose file is missing is dropped, and its
  link listed in `Description.missing_meshes` (the kinematics do not need it);
* a negative velocity limit is read as its magnitude (with a warning naming the joint); a zero
  or non-finite velocity, lower > upper and non-finite origins are refused naming the joint.
"""

from __future__ import annotations

import logging
import math
import os
import re
import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import NamedTuple

from planner.errors import InputError, PlannerError
from planner.robot.xacro_guard import expand_guarded

log = logging.getLogger(__name__)

_MOVABLE = ("revolute", "continuous", "prismatic")


class Description(NamedTuple):
    """A robot description read and checked.

    Attributes:
        xml: URDF text (mesh file names absolute, missing collision meshes dropped).
        path: the file read.
        package_dirs: folders searched for packages, in order.
        missing_meshes: (link, mesh file name as written) of every collision mesh not found.
    """

    xml: str
    path: Path
    package_dirs: tuple[Path, ...]
    missing_meshes: tuple[tuple[str, str], ...]

    def missing_mesh_message(self) -> str:
        """One line naming the links whose collision geometry is missing ("" if none)."""
        if not self.missing_meshes:
            return ""
        links = list(dict.fromkeys(link for link, _ in self.missing_meshes))
        return (
            f"collision geometry missing for link{'s' if len(links) > 1 else ''} "
            f"{', '.join(links)} (mesh file not found: {self.missing_meshes[0][1]}"
            f"{f' and {len(self.missing_meshes) - 1} more' if len(self.missing_meshes) > 1 else ''}"
            "); collisions of those links cannot be checked"
        )


def is_xacro(path: Path) -> bool:
    """Whether a file is a xacro file (``.xacro``, ``.urdf.xacro``)."""
    return path.suffix.lower() == ".xacro"


def package_search_dirs(path: Path, package_paths: Sequence[str | Path] = ()) -> tuple[Path, ...]:
    """Where packages are looked for: `package_paths`, ROS_PACKAGE_PATH, the folders above path."""
    dirs = [Path(p).expanduser().resolve() for p in package_paths]
    env = os.environ.get("ROS_PACKAGE_PATH", "")
    dirs += [Path(p).expanduser().resolve() for p in env.split(os.pathsep) if p]
    dirs += list(path.resolve().parents)
    return tuple(dict.fromkeys(dirs))


def read_description(
    path: Path,
    *,
    package_paths: Sequence[str | Path] = (),
    xacro_args: Mapping[str, str] | None = None,
) -> Description:
    """Read a URDF or xacro file into checked URDF text.

    Args:
        path: ``.urdf`` (or any XML URDF) or ``.xacro`` file.
        package_paths: folders holding ROS packages (searched before ROS_PACKAGE_PATH).
        xacro_args: values of ``<xacro:arg>``s (``name -> value``); only for xacro files.

    Raises:
        PlannerError: the file does not expand or parse, or xacrodoc is missing (exit 2).
        InputError: a joint has a zero or non-finite velocity limit, lower > upper, or a
            non-finite origin (the message names the joint).
    """
    dirs = package_search_dirs(path, package_paths)
    if is_xacro(path):
        text = _expand_xacro(path, dirs, dict(xacro_args or {}))
    else:
        if xacro_args:
            raise InputError(f"--xacro-arg: {path.name} is not a .xacro file")
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise PlannerError(f"urdf: cannot read {path}: {exc}") from exc
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise PlannerError(f"urdf: {path.name} is not valid XML: {exc}") from exc
    if root.tag != "robot":
        raise PlannerError(f"urdf: {path.name} is not a URDF (root element <{root.tag}>)")
    for joint in root.iter("joint"):
        _check_joint(joint, path)
    _check_tree(root, path)
    missing = _resolve_meshes(root, path.parent, dirs)
    return Description(ET.tostring(root, encoding="unicode"), path, dirs, tuple(missing))


def _expand_xacro(path: Path, dirs: tuple[Path, ...], args: dict[str, str]) -> str:
    """The URDF text of a xacro file (xacrodoc, in a child process with CPU-time and memory
    limits: :mod:`planner.robot.xacro_guard`), with packages found in `dirs`."""
    import importlib.util

    if importlib.util.find_spec("xacrodoc") is None:  # the child process imports it, not we
        raise PlannerError(
            f"urdf: reading {path.name} needs xacrodoc, not installed: "
            "pip install 'planner[xacro]' (or expand it to a .urdf first)"
        )
    text, said = expand_guarded(path, _packages_in(dirs), args)
    if said:
        log.debug("xacro said, expanding %s: %s", path.name, said)
    return text


def _packages_in(dirs: tuple[Path, ...]) -> dict[str, str]:
    """ROS packages (folders with a package.xml) in or directly under each of `dirs`."""
    found: dict[str, str] = {}
    for d in dirs:
        for cand in (d, *_subdirs(d)):
            name = _package_name(cand)
            if name and name not in found:
                found[name] = str(cand)
    return found


def _subdirs(d: Path) -> list[Path]:
    try:
        return sorted(p for p in d.iterdir() if p.is_dir()) if d.is_dir() else []
    except OSError:
        return []


def _package_name(d: Path) -> str | None:
    xml = d / "package.xml"
    if not xml.is_file():
        return None
    try:
        name = ET.parse(xml).getroot().findtext("name")
    except (ET.ParseError, OSError):
        return None
    return name.strip() if name else None


def _find_package(pkg: str, dirs: tuple[Path, ...], cache: dict[str, Path | None]) -> Path | None:
    """Folder of package `pkg`: a dir named pkg, or one whose package.xml names it."""
    if pkg not in cache:
        hit = None
        for d in dirs:
            if d.name == pkg or _package_name(d) == pkg:
                hit = d
            elif (d / pkg).is_dir():
                hit = d / pkg
            else:
                hit = next((s for s in _subdirs(d) if _package_name(s) == pkg), None)
            if hit is not None:
                break
        cache[pkg] = hit
    return cache[pkg]


_PACKAGE = re.compile(r"^package://([^/]+)/(.*)$")


def _resolve_meshes(root: ET.Element, base: Path, dirs: tuple[Path, ...]) -> list[tuple[str, str]]:
    """Make mesh file names absolute; drop the collision elements whose mesh is missing."""
    cache: dict[str, Path | None] = {}
    missing: list[tuple[str, str]] = []
    for link in root.iter("link"):
        for kind in ("collision", "visual"):
            for el in list(link.findall(kind)):
                for mesh in el.iter("mesh"):
                    name = mesh.get("filename", "")
                    found = _mesh_file(name, base, dirs, cache)
                    if found is not None:
                        mesh.set("filename", str(found))
                    elif kind == "collision":
                        missing.append((link.get("name", "?"), name))
                        link.remove(el)
                        break
    return missing


def _mesh_file(
    name: str, base: Path, dirs: tuple[Path, ...], cache: dict[str, Path | None]
) -> Path | None:
    if name.startswith("file://"):
        name = name[len("file://") :]
    m = _PACKAGE.match(name)
    if m:
        pkg = _find_package(m.group(1), dirs, cache)
        cand = None if pkg is None else pkg / m.group(2)
    else:
        cand = Path(name) if Path(name).is_absolute() else base / name
    return cand.resolve() if cand is not None and cand.is_file() else None


def _check_joint(joint: ET.Element, path: Path) -> None:
    """Refuse or repair one joint's quirks (see the module docstring)."""
    name = joint.get("name", "?")
    origin = joint.find("origin")
    if origin is not None:
        for attr in ("xyz", "rpy"):
            vals = _numbers(origin.get(attr, "0 0 0"))
            if vals is None or len(vals) != 3 or not all(math.isfinite(v) for v in vals):
                raise InputError(
                    f"urdf: joint {name} in {path.name}: origin {attr}={origin.get(attr)!r}; "
                    "expected three finite numbers"
                )
    if joint.get("type") not in _MOVABLE:
        return
    axis = joint.find("axis")
    if axis is not None:
        vals = _numbers(axis.get("xyz", "1 0 0"))
        if (
            vals is None
            or len(vals) != 3
            or not all(math.isfinite(v) for v in vals)
            or math.hypot(*vals) < 1e-9
        ):
            raise InputError(
                f"urdf: joint {name} in {path.name}: axis xyz={axis.get('xyz')!r}; "
                "expected a finite non-zero direction"
            )
    limit = joint.find("limit")
    if limit is None:
        return
    if limit.get("velocity") is not None:
        v = _number(limit.get("velocity", ""))
        if v is None or not math.isfinite(v) or v == 0.0:
            raise InputError(
                f"urdf: joint {name} in {path.name}: velocity limit {limit.get('velocity')!r}; "
                "expected a positive finite speed [rad/s]"
            )
        if v < 0:
            log.warning("urdf: joint %s: negative velocity limit %g read as %g", name, v, -v)
            limit.set("velocity", repr(-v))
    if joint.get("type") == "continuous":
        return
    lo, hi = _number(limit.get("lower", "0")), _number(limit.get("upper", "0"))
    if lo is None or hi is None or not (math.isfinite(lo) and math.isfinite(hi)):
        raise InputError(
            f"urdf: joint {name} in {path.name}: limits lower={limit.get('lower')!r} "
            f"upper={limit.get('upper')!r}; expected finite numbers"
        )
    if lo > hi:
        raise InputError(
            f"urdf: joint {name} in {path.name}: lower limit {lo:g} > upper limit {hi:g}"
        )


def _check_tree(root: ET.Element, path: Path) -> None:
    """Links and joints form one tree (what urdfdom would refuse with a multi-line message)."""
    links = [el.get("name") for el in root.findall("link")]
    if not links:
        raise PlannerError(f"urdf: {path.name} has no <link>")
    seen: set[str | None] = set()
    for name in links:
        if name is None or name in seen:
            raise PlannerError(f"urdf: {path.name}: link name {name!r} missing or repeated")
        seen.add(name)
    parent_of: dict[str, str] = {}
    joints: set[str] = set()
    for joint in root.findall("joint"):
        name = joint.get("name", "?")
        if name in joints:
            raise PlannerError(f"urdf: {path.name}: joint name {name!r} repeated")
        joints.add(name)
        ends = []
        for tag in ("parent", "child"):
            el = joint.find(tag)
            link = None if el is None else el.get("link")
            if link not in seen:
                raise PlannerError(
                    f"urdf: joint {name} in {path.name}: {tag} link {link!r} is not a <link>"
                )
            ends.append(str(link))
        if ends[1] in parent_of:
            raise PlannerError(
                f"urdf: joint {name} in {path.name}: link {ends[1]} already has a parent joint"
            )
        parent_of[ends[1]] = ends[0]
    roots = [ln for ln in links if ln not in parent_of]
    if len(roots) != 1:
        raise PlannerError(
            f"urdf: {path.name}: expected one root link, found {len(roots)}"
            + (f" ({', '.join(str(r) for r in roots[:5])})" if roots else " (a loop)")
        )


def _number(s: str) -> float | None:
    try:
        return float(s)
    except ValueError:
        return None


def _numbers(s: str) -> list[float] | None:
    vals = [_number(t) for t in s.split()]
    return None if any(v is None for v in vals) else [v for v in vals if v is not None]
