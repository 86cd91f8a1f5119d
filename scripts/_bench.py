"""Shared by the benchmark scripts: where and how a benchmark ran."""

from __future__ import annotations

import os
import platform
import shlex
import sys
from typing import Any

import numpy as np
import pinocchio as pin


def machine_info() -> dict[str, Any]:
    """Platform, CPUs, versions, the command line and the load at the start."""
    return {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "processor": platform.processor() or "unknown",
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "pinocchio": pin.__version__,
        "command": " ".join(shlex.quote(a) for a in [sys.executable, *sys.argv]),
        "load_average_1min": os.getloadavg()[0] if hasattr(os, "getloadavg") else None,
    }


def print_machine(info: dict[str, Any]) -> None:
    """Print the header every benchmark starts with."""
    print(
        f"Machine: {info['platform']} ({info['machine']}, {info['cpu_count']} CPUs); "
        f"Python {info['python']}, numpy {info['numpy']}, pinocchio {info['pinocchio']}"
    )
    print(f"Command: {info['command']}")
    print(f"Load average (1 min) at start: {info['load_average_1min']}\n")
