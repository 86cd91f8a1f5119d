"""Shared fixtures: robots loaded once per test session."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

from planner.robot.model import Robot, load_robot

# Property tests draw the same examples on every run (seeded randomness, reproducible CI).
settings.register_profile("repro", derandomize=True, print_blob=True)
settings.load_profile("repro")

REPO = Path(__file__).resolve().parents[1]
DATA = Path(__file__).resolve().parent / "data"
DRAKE_URDF = DATA / "drake_iiwa14.urdf"  # copy of shared/reference (BSD-3, Drake)

# tests/bench imports the benchmark package `bench` from scripts/ (it is not in the wheel).
if str(REPO / "scripts") not in sys.path:
    sys.path.insert(0, str(REPO / "scripts"))


def example_robot_data_urdf(rel: str) -> Path:
    """A URDF shipped by example-robot-data (its 6.x wheel has no Python loader)."""
    import cmeel  # type: ignore[import-not-found]

    root = Path(cmeel.__file__).resolve().parent.parent / "cmeel.prefix"
    path = root / "share" / "example-robot-data" / "robots" / rel
    if not path.is_file():
        raise FileNotFoundError(path)
    return path


@pytest.fixture(scope="session")
def iiwa() -> Robot:
    return load_robot()


@pytest.fixture(scope="session")
def drake() -> Robot:
    if not DRAKE_URDF.is_file():
        raise FileNotFoundError(DRAKE_URDF)
    return load_robot(DRAKE_URDF)


@pytest.fixture(scope="session")
def panda_urdf() -> Path:
    return example_robot_data_urdf("panda_description/urdf/panda.urdf")


def random_in_limits(robot: Robot, n: int, seed: int, margin: float = 0.0) -> np.ndarray:
    """n joint vectors uniform within the limits shrunk by margin [rad]."""
    rng = np.random.default_rng(seed)
    return rng.uniform(robot.lower + margin, robot.upper - margin, size=(n, 7))


@pytest.fixture(scope="session")
def built_wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The project's wheel, built once per session as `pip install .` builds it (the kernel
    cache compiled in; no PYTHONPATH, no NUMBA_ settings of the caller), for the install tests."""
    import fcntl
    import os
    import subprocess

    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env = {k: v for k, v in env.items() if not k.startswith("NUMBA_")}
    # one wheel for every pytest-xdist worker: built by the first, under a lock, in the
    # session's shared temporary folder (the parent of each worker's own)
    shared = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        shared = shared.parent
    wheels = shared / "wheels"
    with (shared / "wheels.lock").open("w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        found = sorted(wheels.glob("planner-*.whl"))
        if not found:
            wheels.mkdir(exist_ok=True)
            cmd = [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(wheels),
                   str(REPO)]  # fmt: skip
            built = subprocess.run(cmd, capture_output=True, text=True, env=env)
            if built.returncode != 0:
                pytest.fail(f"pip wheel failed: {built.stderr[-2000:]}")
            found = sorted(wheels.glob("planner-*.whl"))
    (wheel,) = found
    return wheel
