"""Static checks as tests, so README's one test command runs them too: ruff, ruff format, mypy.

The tools are those of the interpreter running the tests (the `test` extra installs them);
their configuration is in pyproject.toml.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
TREES = ("planner", "tests", "scripts")


def _tool(name: str) -> str:
    """The tool installed beside this interpreter (a venv's bin/), else the one on PATH."""
    here = Path(sys.executable).parent / name
    found = str(here) if here.is_file() else shutil.which(name)
    if found is None:
        pytest.fail(f"{name} is not installed: pip install '.[test]'")
    return found


def _run(*cmd: str) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    return subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, env=env, timeout=600)


def test_ruff_lint() -> None:
    proc = _run(_tool("ruff"), "check", *TREES)
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-2000:]


def test_ruff_format() -> None:
    proc = _run(_tool("ruff"), "format", "--check", *TREES)
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-2000:]


@pytest.mark.slow
def test_mypy() -> None:
    proc = _run(_tool("mypy"), "planner")
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-2000:]
