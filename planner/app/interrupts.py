"""Ctrl-C and termination of the command: one line on stderr, registered cleanups, exit 128 + N.

:func:`install` (called first thing by the console entry points, before numpy or any native
library is imported) replaces the handlers of SIGINT, SIGTERM and SIGHUP (those not ignored by
the parent, as `nohup` does) by one that runs the registered cleanups (removing temporary output
files), writes ``planner: interrupted`` (``terminated``, ``hung up``) to file descriptor 2 and
ends the process with ``os._exit(128 + signal number)``: 130 for Ctrl-C, 143 for SIGTERM.

Why ``os._exit`` and not ``KeyboardInterrupt``: Python runs a signal handler in the main thread
between two bytecodes, which may be inside a callback that OMPL, coal or Pinocchio called from
C++, or half way through importing one of them. An exception raised there unwinds through C++
frames or leaves a native module half initialised, and the interpreter's own shutdown then runs
C++ destructors on it (the tracebacks and segmentation faults this module exists to prevent).
Ending the process at once runs no destructor; the cleanups remove what must not stay on disk.
A signal that arrives while the main thread is inside one long C++ call is handled when that
call returns (Python cannot run Python code before that).

A process forked from the command (a worker pool) inherits the handler; there it ends the
worker quietly with the same code, so that one Ctrl-C gives one line, from the command.

Library use is unaffected: nothing is installed unless a command calls :func:`install`, and
the cleanups are also run by the writers themselves when an exception (``KeyboardInterrupt``
included) passes through them.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
from collections.abc import Callable
from types import FrameType

__all__ = ["add_cleanup", "install", "remove_cleanup"]

_MESSAGES: dict[int, str] = {int(signal.SIGINT): "interrupted", int(signal.SIGTERM): "terminated"}
if hasattr(signal, "SIGHUP"):
    _MESSAGES[int(signal.SIGHUP)] = "hung up"

# No lock: the handler runs in the main thread, possibly while that thread is inside one of
# these functions (a lock would deadlock); list.append and list.remove are atomic in CPython.
_CLEANUPS: list[Callable[[], None]] = []
_OWNER = [os.getpid()]  # the process that installed the handler (forked children inherit it)


def add_cleanup(fn: Callable[[], None]) -> None:
    """Run ``fn`` (no arguments, must not block) if the process is ended by a handled signal."""
    _CLEANUPS.append(fn)


def remove_cleanup(fn: Callable[[], None]) -> None:
    """Forget a cleanup registered with :func:`add_cleanup` (no error if it is not registered)."""
    with contextlib.suppress(ValueError):
        _CLEANUPS.remove(fn)


def _handler(signum: int, frame: FrameType | None) -> None:
    if os.getpid() != _OWNER[0]:  # a forked worker: end quietly, the command reports it once
        os._exit(128 + signum)
    for s in _MESSAGES:  # a second Ctrl-C must not interrupt the cleanups
        with contextlib.suppress(OSError, ValueError):
            signal.signal(s, signal.SIG_IGN)
    for fn in reversed(list(_CLEANUPS)):
        with contextlib.suppress(BaseException):  # best effort: the process ends next
            fn()
    text = f"planner: {_MESSAGES.get(signum, f'signal {signum}')}\n".encode()
    held = sys.modules.get("planner.app.native_stderr")  # fd 2 may be held back by it
    fd = held.real_stderr_fd() if held is not None else 2
    try:
        if os.isatty(fd):  # clear a progress bar (and the terminal's ^C) on the current line
            text = b"\r\x1b[K" + text
        os.write(fd, text)
    except OSError:
        pass
    os._exit(128 + signum)


def install() -> None:
    """Handle SIGINT, SIGTERM and SIGHUP as the module docstring says (main thread only).

    A signal the parent process set to be ignored stays ignored.
    """
    if threading.current_thread() is not threading.main_thread():
        return
    _OWNER[0] = os.getpid()
    for s in _MESSAGES:
        if signal.getsignal(s) == signal.SIG_IGN:
            continue
        signal.signal(s, _handler)
