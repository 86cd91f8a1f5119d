"""An output folder's lifecycle: create, check writable, lock (one run at a time), recover.

:func:`prepare_folder` is the start of a run: it creates the folder, checks that a file can be
created in it (:class:`~planner.errors.OutputError`, exit code 2, otherwise), takes the folder's
lock (``.planner.lock``, an exclusive ``flock``: a second run into the same folder is refused
with one line instead of racing the first; the kernel releases it when a process dies), undoes
a commit of :class:`~planner.app.outputs.atomic.AtomicFiles` that a killed process left half
done and removes temporary files a killed run left behind. It never removes the old outputs:
the commit replaces them. :func:`release_folder` drops the lock (re-entrant: one release per
prepare).
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path

from planner.errors import OutputError

__all__ = [
    "DONE_PREFIX",
    "LOCK_NAME",
    "OLD_PREFIX",
    "TMP_PREFIX",
    "fsync_folder",
    "locked_folder",
    "os_reason",
    "prepare_folder",
    "release_folder",
    "remove_path",
    "remove_stale_lock",
]

#: Name prefix of temporary files (hidden on POSIX; removed by :func:`prepare_folder`).
TMP_PREFIX = ".planner-tmp-"
#: Name prefix of the folder holding the old set during a commit.
OLD_PREFIX = ".planner-old-"
#: Name prefix of that folder once the new set is in place (removed next).
DONE_PREFIX = ".planner-done-"
#: The lock file of an output folder (present while a run writes there).
LOCK_NAME = ".planner.lock"


def os_reason(exc: OSError) -> str:
    """The OS's reason for `exc` (``No space left on device``), or its type's name."""
    return exc.strerror or type(exc).__name__


# ------------------------------------------------------------------------------ the lock
# folder -> [file descriptor, holds]: one flock per folder and process, counted (re-entrant).
_LOCKS: dict[str, list[int]] = {}


def _lock(path: Path) -> None:
    """Take the folder's lock (or count one more hold of it) or refuse: another run has it."""
    key = str(path)
    held = _LOCKS.get(key)
    if held is not None:
        held[1] += 1
        return
    try:
        import fcntl
    except ImportError:  # not POSIX: no lock (the commit's renames still keep old or new)
        _LOCKS[key] = [-1, 1]
        return
    lock = path / LOCK_NAME
    for _ in range(10):  # the holder may remove the file between our open and our flock
        try:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise OutputError(
                f"--out: cannot write in {path}: {os_reason(exc)}", str(path)
            ) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            pid = os.pread(fd, 32, 0).decode("ascii", "replace").strip()
            os.close(fd)
            who = f" (pid {pid})" if pid.isdigit() else ""
            raise OutputError(
                f"--out: {path} is being written by another planner run{who}; wait for it "
                "or choose another folder",
                str(path),
            ) from None
        try:
            same = os.fstat(fd).st_ino == os.stat(lock).st_ino
        except OSError:
            same = False
        if same:
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
            _LOCKS[key] = [fd, 1]
            return
        os.close(fd)  # locked a file its holder had just removed: take the new one
    raise OutputError(f"--out: cannot lock {path}", str(path))


def release_folder(folder: Path | str) -> None:
    """Drop one hold of the folder's lock taken by :func:`prepare_folder` (last: unlocked)."""
    key = str(Path(folder).expanduser().absolute())
    held = _LOCKS.get(key)
    if held is None:
        return
    held[1] -= 1
    if held[1] > 0:
        return
    del _LOCKS[key]
    if held[0] >= 0:
        with contextlib.suppress(OSError):
            os.unlink(Path(key) / LOCK_NAME)  # still locked by us: nobody else has it
        os.close(held[0])


def remove_stale_lock(folder: Path | str) -> bool:
    """Remove the lock file a killed run left in `folder` (a batch worker stopped by the
    batch's Ctrl-C): only if no process holds its lock. Returns whether a file was removed."""
    path = Path(folder).expanduser().absolute()
    if str(path) in _LOCKS:
        return False  # ours: released by release_folder
    try:
        import fcntl
    except ImportError:
        return False
    lock = path / LOCK_NAME
    try:
        fd = os.open(lock, os.O_RDWR)
    except OSError:
        return False  # none (or not ours to open)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            return False  # held by a live run
        try:
            if os.fstat(fd).st_ino != os.stat(lock).st_ino:
                return False  # replaced since we opened it
            os.unlink(lock)
        except OSError:
            return False
        return True
    finally:
        os.close(fd)


@contextlib.contextmanager
def locked_folder(folder: Path | str, names: Iterable[str] = ()) -> Iterator[Path]:
    """:func:`prepare_folder` for the ``with`` block, then :func:`release_folder`."""
    path = prepare_folder(folder, names)
    try:
        yield path
    finally:
        release_folder(path)


# --------------------------------------------------------------------------- the folder
def prepare_folder(folder: Path | str, names: Iterable[str] = ()) -> Path:
    """Create ``folder``, check it is writable, lock it, and undo what a killed run left.

    Args:
        folder: the output folder (created with its parents if missing).
        names: names of the files (or the folders) a run writes there: each must be a file
            (or be missing), a folder only where the caller says so by a trailing ``/``; a
            killed commit's new files of these names are removed before the old set returns.

    Returns:
        The folder as an absolute path, locked by this process (:func:`release_folder`).

    Raises:
        OutputError: the folder cannot be created, written or locked (another run holds it),
            or one of ``names`` exists and is a folder.
    """
    path = Path(folder).expanduser().absolute()
    try:
        if path.exists() and not path.is_dir():
            raise OutputError(f"--out: {path} exists and is not a folder", str(path))
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(
            f"--out: cannot create folder {path}: {os_reason(exc)}", str(path)
        ) from None
    try:
        fd, probe = tempfile.mkstemp(dir=path, prefix=TMP_PREFIX + "probe-")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise OutputError(f"--out: cannot write in {path}: {os_reason(exc)}", str(path)) from None
    _lock(path)
    try:
        wanted = [n.rstrip("/") for n in names]
        for name, given in zip(wanted, names, strict=True):
            target = path / name
            if not given.endswith("/") and target.is_dir() and not target.is_symlink():
                raise OutputError(f"--out: {target} is a folder, expected a file name", str(target))
        _recover(path, wanted)
        for stale in path.glob(TMP_PREFIX + "*"):
            with contextlib.suppress(OSError):  # not ours to remove: harmless
                remove_path(stale)
    except BaseException:
        release_folder(path)
        raise
    return path


def _recover(path: Path, names: list[str]) -> None:
    """Undo a commit that a killed process left half done (see the module docstring)."""
    for done in path.glob(DONE_PREFIX + "*"):
        with contextlib.suppress(OSError):
            remove_path(done)
    for backup in path.glob(OLD_PREFIX + "*"):
        if not backup.is_dir():
            continue
        try:
            for name in names:  # the new set's files already in place go
                if not (backup / name).exists():
                    remove_path(path / name)
            for old in backup.iterdir():
                remove_path(path / old.name)
                os.replace(old, path / old.name)
            backup.rmdir()
        except OSError as exc:
            msg = f"--out: cannot restore the old outputs from {backup}: {os_reason(exc)}"
            raise OutputError(msg, str(backup)) from None


def remove_path(p: Path) -> None:
    """Remove a file, or a folder with its files (nothing if missing)."""
    if p.is_dir() and not p.is_symlink():
        shutil.rmtree(p)
    else:
        p.unlink(missing_ok=True)


def fsync_folder(folder: Path) -> None:
    """Make the renames durable (POSIX; a no-op where folders cannot be opened)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        with contextlib.suppress(OSError):
            os.fsync(fd)
    finally:
        os.close(fd)
