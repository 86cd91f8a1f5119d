"""Test the declared lower bounds: every runtime dependency at exactly its lowest version.

Reads ``[project] dependencies`` of pyproject.toml, makes a fresh venv with the given Python
(default ``python3.10``, the lowest ``requires-python``), installs ``name==lowest`` for each
(packages whose bound is absent are left to pip), the project itself without dependencies,
the test tools, and runs the tests that are not marked slow on the core, robot, sets and
planning layers and the app's plan, scene, hostile-input, bag and view tests.

    python scripts/lower_bounds.py [--python python3.10] [--venv /tmp/planner-lower]

Prints the versions installed and pytest's summary; exits with pytest's code. A few minutes
to install, about 8 more to test on 2 cores.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
from pathlib import Path

import tomllib

REPO = Path(__file__).resolve().parents[1]
TESTS = [
    "tests/core", "tests/robot", "tests/sets", "tests/planning", "tests/app/test_plan.py",
    "tests/app/test_scene.py", "tests/app/test_hostile.py", "tests/app/test_ros_bag.py",
    "tests/app/test_jerk_scenes.py", "tests/app/test_view.py", "tests/app/test_pointcloud_files.py",
    "tests/app/test_pointcloud_plan.py", "tests/app/test_hostile_paths.py",
]  # fmt: skip
TOOLS = ["pytest", "pytest-xdist", "hypothesis", "example-robot-data", "xacrodoc"]


def lowest(requirements: list[str]) -> list[str]:
    """``name==version`` for every ``name>=version`` requirement; others as written."""
    out = []
    for req in requirements:
        m = re.fullmatch(r"\s*([A-Za-z0-9_.\-]+)\s*>=\s*([0-9][0-9A-Za-z.]*)\s*", req)
        out.append(f"{m.group(1)}=={m.group(2)}" if m else req)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--python", default="python3.10", help="interpreter of the venv")
    ap.add_argument("--venv", default="/tmp/planner-lower", help="venv folder (made anew)")
    args = ap.parse_args()
    deps = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["dependencies"]
    pins = lowest(deps)
    venv = Path(args.venv)
    subprocess.run(["rm", "-rf", str(venv)], check=True)
    subprocess.run([args.python, "-m", "venv", str(venv)], check=True)
    pip = [str(venv / "bin" / "python"), "-m", "pip", "install", "-q"]
    subprocess.run([*pip, "--upgrade", "pip"], check=True)
    subprocess.run([*pip, *pins], check=True)
    subprocess.run([*pip, "--no-deps", str(REPO)], check=True)
    subprocess.run([*pip, *TOOLS], check=True)
    subprocess.run([str(venv / "bin" / "python"), "-m", "pip", "freeze"], check=False)
    cmd = [str(venv / "bin" / "python"), "-m", "pytest", "-q", "-m", "not slow", *TESTS]
    return subprocess.run(cmd, cwd=REPO, check=False).returncode


if __name__ == "__main__":
    sys.exit(main())
