"""The trajectory as a ROS 2 ``trajectory_msgs/msg/JointTrajectory``: rosbag2 (MCAP) and YAML."""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "BAG_NAME",
    "BAG_VERSION",
    "MSGTYPE",
    "TOPIC",
    "YAML_NAME",
    "duration_parts",
    "read_bag",
    "trajectory_yaml",
    "write_bag",
]

_LOG = logging.getLogger(__name__)

#: Folder name of the bag in the output folder, and of the YAML message.
BAG_NAME, YAML_NAME = "trajectory_bag", "trajectory.yaml"
#: The topic and the message type.
TOPIC, MSGTYPE = "/joint_trajectory", "trajectory_msgs/msg/JointTrajectory"
#: rosbag2 metadata version written (8: the format of ROS 2 Jazzy; rosbags writes 8 or 9).
BAG_VERSION: Literal[8] = 8


def duration_parts(t: float) -> tuple[int, int]:
    """(sec, nanosec) of a time [s] >= 0, rounded to the nanosecond (builtin_interfaces)."""
    ns = round(float(t) * 1e9)
    return ns // 1_000_000_000, ns % 1_000_000_000


def _typestore() -> Any:
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


def _message(ts: Any, names: Sequence[str], traj: Any) -> Any:
    """The JointTrajectory of every control step (header stamp 0: "start now")."""
    types = ts.types
    point_t = types["trajectory_msgs/msg/JointTrajectoryPoint"]
    duration_t = types["builtin_interfaces/msg/Duration"]
    zero = types["builtin_interfaces/msg/Time"](sec=0, nanosec=0)
    header = types["std_msgs/msg/Header"](stamp=zero, frame_id="")
    q, dq, ddq = (np.ascontiguousarray(a, dtype=np.float64) for a in (traj.q, traj.dq, traj.ddq))
    empty = np.zeros(0, dtype=np.float64)
    points = []
    for k, t in enumerate(np.asarray(traj.t, dtype=float)):
        sec, nsec = duration_parts(t)
        points.append(point_t(positions=q[k].copy(), velocities=dq[k].copy(),
                              accelerations=ddq[k].copy(), effort=empty,
                              time_from_start=duration_t(sec=sec, nanosec=nsec)))  # fmt: skip
    return types[MSGTYPE](header=header, joint_names=list(names), points=points)


def write_bag(folder: Path, names: Sequence[str], traj: Any, stamp_ns: int | None = None) -> Path:
    """Write the rosbag2 folder (MCAP storage) with one JointTrajectory on `TOPIC`.

    Args:
        folder: the bag folder to create (must not exist).
        names: the seven joint names (the URDF's).
        traj: the trajectory (t [s], q [rad], dq [rad/s], ddq [rad/s²] at every control step).
        stamp_ns: the message's log time [ns since the epoch] (default: now).

    Returns:
        The folder.
    """
    from rosbags.rosbag2 import StoragePlugin, Writer

    ts = _typestore()
    data = ts.serialize_cdr(_message(ts, names, traj), MSGTYPE)
    stamp = time.time_ns() if stamp_ns is None else int(stamp_ns)
    with Writer(Path(folder), version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP) as writer:
        conn = writer.add_connection(TOPIC, MSGTYPE, typestore=ts)
        writer.write(conn, stamp, data)
    _LOG.debug("wrote %s: %d points, %d bytes", folder, len(traj.t), len(data))
    return Path(folder)


def read_bag(folder: Path) -> list[tuple[str, int, Any]]:
    """The messages of a bag as (topic, log time [ns], deserialised message), with rosbags."""
    from rosbags.rosbag2 import Reader

    ts = _typestore()
    out = []
    with Reader(Path(folder)) as reader:
        for conn, stamp, raw in reader.messages():
            out.append((conn.topic, int(stamp), ts.deserialize_cdr(raw, conn.msgtype)))
    return out


def _floats(values: NDArray[np.float64], indent: str) -> str:
    return "".join(f"{indent}- {float(v)!r}\n" for v in values)


def trajectory_yaml(names: Sequence[str], traj: Any) -> str:
    """The same JointTrajectory in ROS 2's YAML message form (as ``ros2 topic echo`` prints it,
    and as ``ros2 topic pub`` reads it); floats written exactly (shortest round-trip form)."""
    parts = ["header:\n  stamp:\n    sec: 0\n    nanosec: 0\n  frame_id: ''\njoint_names:\n"]
    parts += [f"- {name}\n" for name in names]
    parts.append("points:\n")
    q, dq, ddq = (np.asarray(a, dtype=float) for a in (traj.q, traj.dq, traj.ddq))
    for k, t in enumerate(np.asarray(traj.t, dtype=float)):
        sec, nsec = duration_parts(t)
        parts.append("- positions:\n" + _floats(q[k], "  "))
        parts.append("  velocities:\n" + _floats(dq[k], "  "))
        parts.append("  accelerations:\n" + _floats(ddq[k], "  "))
        parts.append(f"  effort: []\n  time_from_start:\n    sec: {sec}\n    nanosec: {nsec}\n")
    return "".join(parts)
