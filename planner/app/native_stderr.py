"""Hold back what native libraries write to file descriptor 2 while the command runs.

C++ libraries print on the process's stderr themselves, bypassing Python: urdfdom prints
``Error: XML_ERROR_PARSING_TEXT ... at line 103 in model.cpp`` before Pinocchio raises,
Eigen inside coal prints ``too many iterations in Jacobi transform`` on degenerate input. A
refusal must be one line, so the console entry (not library use) points descriptor 2 at an
anonymous temporary file for the command's duration and gives Python's ``sys.stderr`` a
duplicate of the real stderr. Afterwards the held bytes are dropped if the command refused its
input (its one line explains why; ``--debug`` does not hold anything back) and copied to the
real stderr otherwise. :mod:`planner.app.interrupts` writes its line to the real stderr.
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
from collections.abc import Iterator
from typing import IO

__all__ = ["hold_native_stderr", "real_stderr_fd"]

_REAL_FD: int | None = None


def real_stderr_fd() -> int:
    """The descriptor of the real stderr (2 unless :func:`hold_native_stderr` is active)."""
    return 2 if _REAL_FD is None else _REAL_FD


@contextlib.contextmanager
def hold_native_stderr() -> Iterator[list[bool]]:
    """Context: descriptor 2 goes to a temporary file; ``sys.stderr`` to the real stderr.

    Yields a one-element list; set its element to True to have the held bytes copied to the
    real stderr at the end (a successful command), else they are dropped.
    """
    global _REAL_FD
    keep = [False]
    try:
        sys.stderr.flush()
        real = os.dup(2)
    except (OSError, AttributeError, ValueError):  # no usable descriptor 2: nothing to hold
        real = -1
    if real < 0:
        yield keep
        return
    held: IO[bytes] = tempfile.TemporaryFile()  # noqa: SIM115  (closed in the finally below)
    old_stderr = sys.stderr
    os.dup2(held.fileno(), 2)
    sys.stderr = open(  # noqa: SIM115  (closed by the interpreter; the descriptor by us)
        real, "w", buffering=1, encoding="utf-8", errors="backslashreplace", closefd=False
    )
    _REAL_FD = real
    try:
        yield keep
    finally:
        with contextlib.suppress(Exception):
            sys.stderr.flush()
        os.dup2(real, 2)
        _REAL_FD = None
        sys.stderr = old_stderr
        with contextlib.suppress(OSError):
            if keep[0]:
                held.seek(0)
                data = held.read()
                if data:
                    os.write(2, data)
        held.close()
        os.close(real)
