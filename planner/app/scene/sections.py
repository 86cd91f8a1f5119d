"""The scene's ``robot``, ``planner`` and ``limits`` sections parsed into their settings."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from planner.app.scene.types import (
    DEFAULT_ROBOT,
    JERK_RANGE,
    KNOWN_PLANNERS,
    LimitSettings,
    PlannerSettings,
    RobotSpec,
)
from planner.core.schema import (
    as_bool,
    as_integer,
    as_list,
    as_mapping,
    as_number,
    as_string,
    as_vector,
    check_keys,
    count_items,
    fail,
    identity_pose,
    parse_pose,
    resolve_file,
    show_value,
)
from planner.planning.search.types import OBJECTIVE_TYPES

# Bounds on values that would otherwise allocate or compute without limit (hostile input):
# time_limit [s], s_resolution, velocity_scale, acceleration [rad/s^2], control_rate [Hz],
# margin [m].
MAX_TIME_LIMIT_S, MIN_S_RESOLUTION, MIN_VELOCITY_SCALE = 3600.0, 1e-4, 1e-3
ACCELERATION_RANGE, CONTROL_RATE_RANGE, MAX_MARGIN_M = (1e-3, 1e3), (1.0, 1e4), 1.0


def _looks_like_path(value: str) -> bool:
    seps = {"/", "\\", os.sep} | ({os.altsep} if os.altsep else set())
    return value.lower().endswith((".urdf", ".xacro")) or any(sep in value for sep in seps)


def parse_robot(value: Any, base_dir: Path) -> RobotSpec:
    f = "robot"
    if value is None:
        return RobotSpec()
    data = as_mapping(value, f)
    check_keys(
        data,
        f,
        (
            "urdf",
            "tip",
            "base",
            "margin",
            "allowed_collision_pairs",
            "self_collision",
            "package_paths",
        ),
    )
    urdf: str | Path = DEFAULT_ROBOT
    if data.get("urdf") is not None:
        name = as_string(data["urdf"], "robot.urdf")
        urdf = resolve_file(name, "robot.urdf", base_dir) if _looks_like_path(name) else name
    tip = None if data.get("tip") is None else as_string(data["tip"], "robot.tip")
    base = identity_pose() if data.get("base") is None else parse_pose(data["base"], "robot.base")
    margin = (
        0.0
        if data.get("margin") is None
        else as_number(data["margin"], "robot.margin", ge=0.0, le=MAX_MARGIN_M)
    )
    pairs: tuple[tuple[str, str], ...] | None = None
    raw_pairs = data.get("allowed_collision_pairs")
    if raw_pairs is not None:
        fp = "robot.allowed_collision_pairs"
        items = as_list(raw_pairs, fp, "[linkA, linkB] pairs")
        out = []
        for i, pair in enumerate(items):
            fi = f"{fp}[{i}]"
            two = as_list(pair, fi, "2 link names")
            if len(two) != 2:
                fail(fi, f"expected a list of 2 link names, got {count_items(len(two))}")
            a, b = as_string(two[0], f"{fi}[0]"), as_string(two[1], f"{fi}[1]")
            if a == b:
                fail(fi, f"a link cannot be paired with itself, got {a!r} twice")
            out.append((a, b))
        pairs = tuple(out)
    self_collision = (
        True
        if data.get("self_collision") is None
        else as_bool(data["self_collision"], "robot.self_collision")
    )
    dirs: list[Path] = []
    if data.get("package_paths") is not None:
        fp = "robot.package_paths"
        for i, item in enumerate(as_list(data["package_paths"], fp, "folders")):
            d = Path(as_string(item, f"{fp}[{i}]")).expanduser()
            d = (d if d.is_absolute() else base_dir / d).resolve()
            if not d.is_dir():
                fail(f"{fp}[{i}]", f"folder not found: {d}")
            dirs.append(d)
    return RobotSpec(urdf, tip, base, margin, pairs, self_collision, tuple(dirs))


def parse_planner(value: Any) -> PlannerSettings:
    f = "planner"
    if value is None:
        return PlannerSettings()
    data = as_mapping(value, f)
    check_keys(
        data, f, ("time_limit", "algorithm", "seed", "max_dpsi_ds", "s_resolution", "objective")
    )
    kw: dict[str, Any] = {}
    if data.get("time_limit") is not None:
        kw["time_limit"] = as_number(
            data["time_limit"], "planner.time_limit", gt=0.0, le=MAX_TIME_LIMIT_S
        )
    if data.get("algorithm") is not None:
        alg = as_string(data["algorithm"], "planner.algorithm")
        if alg not in KNOWN_PLANNERS:
            fail(
                "planner.algorithm",
                f"unknown planner {alg!r} (expected one of: {', '.join(KNOWN_PLANNERS)})",
            )
        kw["algorithm"] = alg
    if data.get("seed") is not None:
        kw["seed"] = as_integer(data["seed"], "planner.seed", ge=0, le=2**32 - 1)
    if data.get("max_dpsi_ds") is not None:
        kw["max_dpsi_ds"] = as_number(data["max_dpsi_ds"], "planner.max_dpsi_ds", gt=0.0, le=1e4)
    if data.get("s_resolution") is not None:
        kw["s_resolution"] = as_number(
            data["s_resolution"], "planner.s_resolution", ge=MIN_S_RESOLUTION, le=1.0
        )
    if data.get("objective") is not None:
        kw["objective"] = _parse_objective(data["objective"])
    return PlannerSettings(**kw)


def _parse_objective(value: Any) -> tuple[str, float, float]:
    f = "planner.objective"
    data = as_mapping(value, f)
    check_keys(data, f, ("type", "joint_scale", "clearance_scale"))
    kind = "margin" if data.get("type") is None else as_string(data["type"], f"{f}.type")
    if kind not in OBJECTIVE_TYPES:
        fail(f"{f}.type", f"expected one of {', '.join(OBJECTIVE_TYPES)}, got {kind!r}")
    js = data.get("joint_scale")
    cs = data.get("clearance_scale")
    return (
        kind,
        0.1 if js is None else as_number(js, f"{f}.joint_scale", gt=0.0),
        0.02 if cs is None else as_number(cs, f"{f}.clearance_scale", gt=0.0),
    )


def parse_limits(value: Any) -> LimitSettings:
    f = "limits"
    if value is None:
        return LimitSettings()
    data = as_mapping(value, f)
    check_keys(data, f, ("velocity_scale", "acceleration", "control_rate", "joint_margin", "jerk"))
    kw: dict[str, Any] = {}
    if data.get("velocity_scale") is not None:
        kw["velocity_scale"] = as_number(
            data["velocity_scale"], "limits.velocity_scale", ge=MIN_VELOCITY_SCALE, le=1.0
        )
    if data.get("acceleration") is not None:
        acc = as_vector(
            data["acceleration"],
            "limits.acceleration",
            7,
            ge=ACCELERATION_RANGE[0],
            le=ACCELERATION_RANGE[1],
        )
        kw["acceleration"] = tuple(float(x) for x in acc)
    if data.get("control_rate") is not None:
        kw["control_rate"] = as_number(
            data["control_rate"],
            "limits.control_rate",
            ge=CONTROL_RATE_RANGE[0],
            le=CONTROL_RATE_RANGE[1],
        )
    if data.get("joint_margin") is not None:
        kw["joint_margin"] = as_number(data["joint_margin"], "limits.joint_margin", ge=0.0, le=1.0)
    if data.get("jerk") is not None:
        kw["jerk"] = _parse_jerk(data["jerk"])
    return LimitSettings(**kw)


def _parse_jerk(value: Any) -> tuple[float, ...]:
    """``limits.jerk``: one number for all seven joints, or seven numbers [rad/s^3]."""
    f = "limits.jerk"
    lo, hi = JERK_RANGE
    if isinstance(value, (list, tuple)):
        if len(value) != 7:
            fail(f, f"expected a positive number or 7 numbers, got {count_items(len(value))}")
        return tuple(float(x) for x in as_vector(value, f, 7, ge=lo, le=hi))
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        fail(f, f"expected a positive number or 7 numbers, got {show_value(value)}")
    return (as_number(value, f, ge=lo, le=hi),) * 7
