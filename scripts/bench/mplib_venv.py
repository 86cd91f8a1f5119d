"""The mplib peer's own virtual environment: where it lives, and creating it on first use.

mplib pins numpy < 2 and the project runs on numpy 2, so mplib gets a venv of its own:
``$PLANNER_BENCH_MPLIB_VENV`` if set, else ``$XDG_CACHE_HOME/planner-bench/mplib-venv``
(``~/.cache/planner-bench/mplib-venv``). Creating it is ``python -m venv`` with this
interpreter, then ``pip install mplib==MPLIB_VERSION`` from PyPI (2-3 minutes and 410 MB on the
2-core machine); the pip log is kept beside it (``mplib-venv-install.log``). A marker file
written after a successful install makes later runs reuse it; a half-made venv (no marker) is
made again. A lock file serialises concurrent creators (two runs, or a test and a run).
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

from planner.errors import PlannerError

__all__ = [
    "MPLIB_VERSION",
    "PeerSetupError",
    "default_venv",
    "ensure_peer_venv",
    "ensure_venv",
    "venv_python",
]

#: The mplib release the benchmark installs (pinned: its results are part of the README).
MPLIB_VERSION = "0.2.1"

#: Environment variable naming the venv directory.
VENV_ENV = "PLANNER_BENCH_MPLIB_VENV"

_MARKER = "planner-bench-ready"


class PeerSetupError(PlannerError):
    """The mplib venv could not be created or does not work (names the venv and the log)."""


def default_venv(env: str = VENV_ENV, name: str = "mplib-venv") -> Path:
    """The venv directory: ``$PLANNER_BENCH_MPLIB_VENV`` (``env``), else ``name`` under the
    user's cache folder."""
    if os.environ.get(env):
        return Path(os.environ[env]).expanduser()
    cache = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return cache / "planner-bench" / name


def venv_python(venv: Path) -> Path:
    """The venv's interpreter."""
    return Path(venv) / ("Scripts/python.exe" if os.name == "nt" else "bin/python")


def _ready(venv: Path, requirement: str = f"mplib=={MPLIB_VERSION}") -> bool:
    marker = Path(venv) / _MARKER
    return (
        venv_python(venv).is_file()
        and marker.is_file()
        and marker.read_text().strip() == requirement
    )


def ensure_venv(venv: Path | None = None, notice: Callable[[str], None] | None = None) -> Path:
    """Return the mplib venv's interpreter, creating the venv first if it is not ready.

    Args:
        venv: the venv directory (default: `default_venv`).
        notice: called with a one-line message before a (slow) creation starts.

    Raises:
        PeerSetupError: venv creation or the pip install failed (the message names the log).
    """
    venv = Path(venv) if venv is not None else default_venv()
    return ensure_peer_venv(venv, f"mplib=={MPLIB_VERSION}", "2-3 min and 410 MB", notice)


def ensure_peer_venv(
    venv: Path, requirement: str, cost: str, notice: Callable[[str], None] | None = None
) -> Path:
    """Return a peer's venv interpreter, creating the venv (``pip install requirement``) first
    if it is not ready; ``cost`` (time and size) is named in the notice."""
    import fcntl

    venv = Path(venv)
    if _ready(venv, requirement):
        return venv_python(venv)
    venv.parent.mkdir(parents=True, exist_ok=True)
    with open(venv.parent / f"{venv.name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # another process may be creating it right now
        if _ready(venv, requirement):
            return venv_python(venv)
        label = requirement.split("=")[0]
        if notice is not None:
            notice(
                f"{label} peer: creating its venv at {venv} (pip install {requirement}, "
                f"{cost}, once)"
            )
        log_path = venv.parent / f"{venv.name}-install.log"
        steps = (
            [sys.executable, "-m", "venv", "--clear", str(venv)],
            [str(venv_python(venv)), "-m", "pip", "install", requirement],
        )
        for i, cmd in enumerate(steps):
            with open(log_path, "a" if i else "w") as log:
                proc = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT, check=False)
            if proc.returncode != 0:
                tail = _last_line(log_path)
                raise PeerSetupError(
                    f"{label} venv {venv}: `{' '.join(cmd[-3:])}` failed ({tail}); see "
                    f"{log_path}, or run with --peers none"
                )
        (venv / _MARKER).write_text(f"{requirement}\n")
    return venv_python(venv)


def _last_line(path: Path) -> str:
    try:
        lines = [ln.strip() for ln in path.read_text(errors="replace").splitlines() if ln.strip()]
    except OSError:
        return "no log"
    return lines[-1][:200] if lines else "no output"


if (
    __name__ == "__main__"
):  # CI: make the venv before the tests (python scripts/bench/mplib_venv.py)
    print(ensure_venv(notice=print))
