"""URDF -> the 7-joint Pinocchio chain of an arm: its models, and its joint axes at q = 0."""

from __future__ import annotations

import contextlib
import logging
import os
import sys
import tempfile
import threading
from collections.abc import Callable, Iterator
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from planner.core.types import FloatArray
from planner.errors import NotSRSError, PlannerError
from planner.robot.description import Description

log = logging.getLogger(__name__)
_STDERR_LOCK = threading.Lock()


class ArmChain(NamedTuple):
    """The chain from the URDF root to the tip frame, other joints locked at zero.

    Attributes:
        model, collision_model: Pinocchio model and collision GeometryModel of the chain.
        collision_error: why the collision geometry could not be loaded ("" if it was).
        joint_names: the seven joint names, root first.
        tip_frame, tip_id: the tip frame's name and id in `model`.
        axes: (7, 3) unit joint axes in the root frame at q = 0.
        points: (7, 3) joint frame origins [m] (a point on each axis) at q = 0.
        joint_frames: (7, 4, 4) joint frames in the root frame at q = 0.
        tip_pose: (4, 4) tip frame in the root frame at q = 0.
    """

    model: Any
    collision_model: Any
    collision_error: str
    joint_names: tuple[str, ...]
    tip_frame: str
    tip_id: int
    axes: FloatArray
    points: FloatArray
    joint_frames: FloatArray
    tip_pose: FloatArray


def parse_urdf(desc: Description) -> Any:
    """The full Pinocchio model of a checked robot description (`description.read_description`).

    Raises:
        PlannerError: the text does not parse.
    """
    error: Exception | None = None
    with quiet_stderr() as said:
        try:
            full = pin.buildModelFromXML(desc.xml)
        except Exception as exc:  # Pinocchio raises plain RuntimeError / ValueError
            error = exc
    if error is not None:
        # urdfdom prints its reason on stderr ("Error: ...", then where): fold it in, one line
        reason = next((ln.strip() for ln in said() if ln.strip()), "")
        lines = [ln for ln in str(error).splitlines() if ln.strip()] or [type(error).__name__]
        raise PlannerError(
            f"urdf: cannot parse {desc.path}: {lines[0]}" + (f" ({reason})" if reason else "")
        ) from error
    return full


@contextlib.contextmanager
def quiet_stderr() -> Iterator[Callable[[], list[str]]]:
    """Capture what C++ code (urdfdom, console_bridge) writes to file descriptor 2.

    Yields a function returning the captured lines (after the block). The text is also logged
    at debug level. Process-wide while the block runs: keep it short.
    """
    captured: list[str] = []
    with _STDERR_LOCK:  # two threads swapping fd 2 at once would lose the real stderr
        try:
            sys.stderr.flush()
            saved = os.dup(2)
        except (OSError, ValueError):  # no real stderr (embedded): nothing to capture
            yield lambda: captured
            return
        with _captured_fd2(saved, captured):
            yield lambda: captured


@contextlib.contextmanager
def _captured_fd2(saved: int, captured: list[str]) -> Iterator[None]:
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            text = tmp.read().decode("utf-8", "replace")
            captured.extend(text.splitlines())
            if text.strip():
                log.debug("the URDF parser said: %s", " | ".join(captured))


def arm_chain(full: Any, desc: Description, tip: str | None) -> ArmChain:
    """The 7-revolute-joint chain of `full` (parsed from `desc`) from the root to `tip`.

    Args:
        full: the URDF's full Pinocchio model (`parse_urdf`).
        desc: the robot description (its text holds the collision geometry).
        tip: frame that follows the path; None: the last body frame fixed to joint 7.

    Raises:
        PlannerError: the tip frame is unknown.
        NotSRSError: the chain to the tip is not 7 revolute joints (a continuous joint is
            named as such).
    """
    path = desc.path
    if tip is None:
        tip_id = _default_tip(full)
        if tip_id is None:
            raise NotSRSError(
                f"not an SRS arm: {path.name} has no chain of 7 revolute joints", joints=[]
            )
    else:
        if not full.existFrame(tip):
            frames = ", ".join(f.name for f in full.frames if f.type == pin.BODY)
            raise PlannerError(f"tip: no frame named {tip!r} in {path.name} (links: {frames})")
        tip_id = full.getFrameId(tip)
    chain = _chain_joints(full, tip_id)
    names = [full.names[j] for j in chain]
    non_rev = [full.names[j] for j in chain if not _is_revolute(full.joints[j])]
    continuous = [full.names[j] for j in chain if _is_continuous(full.joints[j])]
    if continuous:
        raise NotSRSError(
            f"not an SRS arm: joint {', '.join(continuous)} of {path.name} is continuous "
            "(no position limits); the arm-angle IK needs revolute joints with limits",
            joints=continuous,
        )
    if non_rev or len(chain) != 7:
        raise NotSRSError(
            f"not an SRS arm: expected 7 revolute joints from the root to "
            f"{full.frames[tip_id].name}, found {len(chain)}"
            + (f" (not revolute: {', '.join(non_rev)})" if non_rev else ""),
            joints=non_rev,
        )
    # Mesh file names are absolute in desc.xml; missing ones were dropped (and are named).
    package_dirs = [str(p) for p in desc.package_dirs]
    geom_error = desc.missing_mesh_message()
    try:
        with quiet_stderr():
            full_geom = pin.buildGeomFromUrdfString(
                full, desc.xml, pin.COLLISION, package_dirs=package_dirs
            )
    except Exception as exc:  # a mesh that does not load must not block the IK
        lines = [ln for ln in str(exc).splitlines() if ln.strip()] or [type(exc).__name__]
        full_geom, geom_error = pin.GeometryModel(), lines[0]
    if geom_error:
        log.warning("%s: %s", path.name, geom_error)
    lock = [j for j in range(1, full.njoints) if j not in chain]
    if lock:
        model, geom = pin.buildReducedModel(full, full_geom, lock, pin.neutral(full))
    else:
        model, geom = full, full_geom
    data = model.createData()
    tip_name = full.frames[tip_id].name
    tip_id = model.getFrameId(tip_name)
    q0 = np.zeros(model.nq)
    pin.computeJointJacobians(model, data, q0)
    pin.framesForwardKinematics(model, data, q0)
    axes, points, jframes = np.empty((7, 3)), np.empty((7, 3)), np.empty((7, 4, 4))
    for k in range(7):
        J = pin.getJointJacobian(model, data, k + 1, pin.LOCAL_WORLD_ALIGNED)
        w = J[3:, model.joints[k + 1].idx_v]
        axes[k] = w / np.linalg.norm(w)
        points[k] = data.oMi[k + 1].translation
        jframes[k] = data.oMi[k + 1].homogeneous
    return ArmChain(
        model,
        geom,
        geom_error,
        tuple(names),
        tip_name,
        tip_id,
        axes,
        points,
        jframes,
        data.oMf[tip_id].homogeneous,
    )


def _chain_joints(model: Any, frame_id: int) -> list[int]:
    """Joint ids from the root to the frame's parent joint (excluding the universe)."""
    chain = []
    j = model.frames[frame_id].parentJoint
    while j > 0:
        chain.append(j)
        j = model.parents[j]
    return chain[::-1]


def _is_revolute(jm: Any) -> bool:
    name = jm.shortname()
    return name.startswith("JointModelR") and not name.startswith("JointModelRUB") and jm.nq == 1


def _turns(jm: Any) -> bool:
    """Revolute or continuous (a continuous joint in the chain is refused by name later)."""
    return _is_revolute(jm) or _is_continuous(jm)


def _is_continuous(jm: Any) -> bool:
    return bool(jm.shortname().startswith("JointModelRUB"))


def _default_tip(model: Any) -> int | None:
    """The last body frame attached to the 7th revolute joint of a chain, if any."""
    best = None
    for fid, fr in enumerate(model.frames):
        if fr.type != pin.BODY or fr.parentJoint == 0:
            continue
        chain = _chain_joints(model, fid)
        if len(chain) == 7 and all(_turns(model.joints[j]) for j in chain):
            best = fid
    return best
