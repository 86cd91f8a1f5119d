"""A URDF (or xacro) read into the fields of `planner.robot.model.Robot` (`load_robot`): the
arm chain, its SRS map onto the paper's canonical chain, and whether that chain is exact."""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from planner.errors import PlannerError
from planner.robot import ik as _ik
from planner.robot.description import read_description
from planner.robot.polish import URDFChain
from planner.robot.srs import SRS_TOLERANCE, SRSDeviation, SRSMap, derive_srs_map
from planner.robot.urdf import arm_chain, parse_urdf

log = logging.getLogger(__name__)

__all__ = ["EXACT_FK_TOL", "packaged_urdf", "robot_fields"]


def packaged_urdf(name: str = "iiwa14") -> Path:
    """Path of a robot model shipped with the package (``urdf/<name>.urdf``)."""
    from planner.core.data import data_path

    return data_path("urdf", f"{name}.urdf")


def robot_fields(
    urdf: str | Path | None = None,
    *,
    tip: str | None = None,
    base: ArrayLike | None = None,
    srs_tolerance: SRSDeviation | tuple[float, float] = SRS_TOLERANCE,
    package_paths: Sequence[str | Path] = (),
    xacro_args: Mapping[str, str] | None = None,
) -> dict[str, Any]:
    """The keyword arguments of `Robot` for the arm of a URDF (`planner.robot.model.load_robot`:
    the arguments and what is raised are described there)."""
    if urdf is None:
        path = packaged_urdf()
    elif isinstance(urdf, str) and "/" not in urdf and not urdf.endswith((".urdf", ".xacro")):
        path = packaged_urdf(urdf)
    else:
        path = Path(urdf)
    if not path.is_file():
        raise PlannerError(f"urdf: file not found: {path}")
    desc = read_description(path, package_paths=package_paths, xacro_args=xacro_args)
    full = parse_urdf(desc)
    base_T = np.eye(4) if base is None else _ik.check_pose(base)
    arm = arm_chain(full, desc, tip)
    names = list(arm.joint_names)
    srs = derive_srs_map(arm.axes, arm.points, arm.joint_frames, arm.tip_pose, names, srs_tolerance)
    log.debug("SRS map of %s: %s", path.name, srs)
    model = arm.model
    chain: URDFChain | None = URDFChain.from_model(model, arm.tip_id, arm.axes)
    if chain is not None and _is_exact(chain, srs, model):
        chain = None
    else:
        log.info(
            "%s is SRS within %.2g mm and %.2g rad: the IK polishes the ideal chain's solutions",
            path.name,
            srs.deviation.mm,
            srs.deviation.rad,
        )
    return dict(
        model=model,
        collision_model=arm.collision_model,
        urdf_path=path,
        tip_frame=arm.tip_frame,
        joint_names=arm.joint_names,
        lower=np.array(model.lowerPositionLimit, dtype=float),
        upper=np.array(model.upperPositionLimit, dtype=float),
        velocity_limits=np.array(model.velocityLimit, dtype=float),
        base=base_T,
        srs=srs,
        collision_error=arm.collision_error,
        _tip_id=arm.tip_id,
        chain=chain,
    )


#: Largest difference [m] between the ideal chain's and the URDF's FK for an exact SRS arm.
EXACT_FK_TOL = 1e-12


def _is_exact(chain: URDFChain, srs: SRSMap, model: Any) -> bool:
    """Whether the ideal SRS chain reproduces the URDF's FK (at seeded random configurations)."""
    lo = np.maximum(np.asarray(model.lowerPositionLimit), -np.pi)
    hi = np.minimum(np.asarray(model.upperPositionLimit), np.pi)
    q = np.random.default_rng(7).uniform(lo, hi, size=(16, 7))
    ideal = srs.T_root_base @ _ik.canonical_fk(srs.to_canonical(q), srs.geometry) @ srs.T_flange_tip
    return bool(np.abs(ideal - chain.fk(q)).max() <= EXACT_FK_TOL)
