"""Where and how a benchmark ran: machine, versions, command line, load (every benchmark script)."""

from __future__ import annotations

import os
import platform
import shlex
import sys
from pathlib import Path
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


def environment() -> dict[str, Any]:
    """Machine and library versions for the report."""
    from importlib import metadata

    cpu = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    versions = {}
    for pkg in ("numpy", "scipy", "pin", "coal", "ompl", "toppra"):
        try:
            versions[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            versions[pkg] = "?"
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "versions": versions,
    }
