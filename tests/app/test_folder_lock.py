"""A lock file left by a killed run is removed only when no live process holds its lock."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

from planner.app.outputs.folder import (
    LOCK_NAME,
    prepare_folder,
    release_folder,
    remove_stale_lock,
)

REPO = Path(__file__).resolve().parents[2]
_HOLD = textwrap.dedent(
    """
    import sys
    from planner.app.outputs.folder import prepare_folder
    prepare_folder(sys.argv[1])
    print("locked", flush=True)
    sys.stdin.read()
    """
)


def _holder(folder: Path) -> subprocess.Popen[str]:
    env = dict(
        os.environ, PYTHONPATH=os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")])
    )
    proc = subprocess.Popen([sys.executable, "-c", _HOLD, str(folder)], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True, env=env)  # fmt: skip
    assert proc.stdout is not None and proc.stdout.readline().strip() == "locked"
    return proc


def test_a_live_holders_lock_stays_a_killed_ones_goes(tmp_path: Path) -> None:
    folder = tmp_path / "scene"
    proc = _holder(folder)
    try:
        assert not remove_stale_lock(folder)  # held by a live process
        assert (folder / LOCK_NAME).is_file()
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(30)
    assert (folder / LOCK_NAME).is_file()  # what a killed run leaves
    assert remove_stale_lock(folder)
    assert not (folder / LOCK_NAME).exists()
    assert not remove_stale_lock(folder)  # nothing left to remove


def test_this_processs_own_lock_is_not_touched(tmp_path: Path) -> None:
    folder = prepare_folder(tmp_path / "mine")
    try:
        assert not remove_stale_lock(folder)
        assert (folder / LOCK_NAME).is_file()
    finally:
        release_folder(folder)
    assert not (folder / LOCK_NAME).exists()
