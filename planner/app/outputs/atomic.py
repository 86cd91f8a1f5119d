"""Output sets that replace the old set whole or not at all: temporary names, a folder lock.

A run's files are written under hidden temporary names in the output folder itself
(``.planner-tmp-<name>-<random><suffix>``, the suffix kept so that writers choosing a format by
extension, like matplotlib, still do). :meth:`AtomicFiles.commit` then swaps the sets by
renames (``os.replace``: atomic on POSIX and Windows within one folder): the old set's files
(``replaces``, and any file of the new set's names) move into a hidden backup folder
(``.planner-old-<random>``), the new files move onto their final names in request order (the
caller requests the file that marks a complete run, ``summary.json``, last), the backup folder
is renamed ``.planner-done-<random>`` (the one rename that makes the new set the folder's) and
removed. Until that rename, an exception passing through the ``with`` block (Ctrl-C included)
or a signal handled by :mod:`planner.app.interrupts` removes every file of the new set and
moves the old set back: the folder holds the complete old set or the complete new one.
A process killed outright (SIGKILL, power loss) in the middle of a commit leaves the backup
folder; the next run in the folder (:func:`prepare_folder`) restores it, or removes it once
renamed ``.planner-done-``.

:func:`prepare_folder` is the start of a run: it creates the folder, checks that a file can be
created in it (:class:`~planner.errors.OutputError`, exit code 2, otherwise), takes the folder's
lock (``.planner.lock``, an exclusive ``flock``: a second run into the same folder is refused
with one line instead of racing the first; the kernel releases it when a process dies), undoes
a killed commit and removes temporary files a killed run left behind. It never removes the old
outputs: the commit replaces them. :func:`release_folder` drops the lock (re-entrant: one
release per prepare).
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path
from types import TracebackType

from planner.app.interrupts import add_cleanup, remove_cleanup
from planner.errors import OutputError

__all__ = [
    "DONE_PREFIX",
    "LOCK_NAME",
    "OLD_PREFIX",
    "TMP_PREFIX",
    "AtomicFiles",
    "locked_folder",
    "prepare_folder",
    "release_folder",
]

#: Name prefix of temporary files (hidden on POSIX; removed by :func:`prepare_folder`).
TMP_PREFIX = ".planner-tmp-"
#: Name prefix of the folder holding the old set during a commit.
OLD_PREFIX = ".planner-old-"
#: Name prefix of that folder once the new set is in place (removed next).
DONE_PREFIX = ".planner-done-"
#: The lock file of an output folder (present while a run writes there).
LOCK_NAME = ".planner.lock"


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


#: Permissions of the written files: those of a plain ``open(..., "w")`` (mkstemp makes 0o600).
_MODE = 0o666 & ~_umask()


def _why(exc: OSError) -> str:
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
            raise OutputError(f"--out: cannot write in {path}: {_why(exc)}", str(path)) from None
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
        raise OutputError(f"--out: cannot create folder {path}: {_why(exc)}", str(path)) from None
    try:
        fd, probe = tempfile.mkstemp(dir=path, prefix=TMP_PREFIX + "probe-")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise OutputError(f"--out: cannot write in {path}: {_why(exc)}", str(path)) from None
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
                _remove(stale)
    except BaseException:
        release_folder(path)
        raise
    return path


def _recover(path: Path, names: list[str]) -> None:
    """Undo a commit that a killed process left half done (see the module docstring)."""
    for done in path.glob(DONE_PREFIX + "*"):
        with contextlib.suppress(OSError):
            _remove(done)
    for backup in path.glob(OLD_PREFIX + "*"):
        if not backup.is_dir():
            continue
        try:
            for name in names:  # the new set's files already in place go
                if not (backup / name).exists():
                    _remove(path / name)
            for old in backup.iterdir():
                _remove(path / old.name)
                os.replace(old, path / old.name)
            backup.rmdir()
        except OSError as exc:
            msg = f"--out: cannot restore the old outputs from {backup}: {_why(exc)}"
            raise OutputError(msg, str(backup)) from None


class AtomicFiles:
    """A set of files in one folder, written under temporary names, swapped in at commit.

    Use as a context manager; see the module docstring::

        with AtomicFiles(out, replaces=("trajectory.csv", "summary.json")) as files:
            write_csv(files.path("trajectory.csv"))
            files.path("summary.json").write_text(text)
            final = files.commit()      # {name: final path}

    Args:
        folder: an existing, writable folder (locked by :func:`prepare_folder`).
        replaces: names of the old set's files (or folders) that the commit removes with the
            old set (files of the new set's names are always replaced).
    """

    def __init__(self, folder: Path | str, replaces: Iterable[str] = ()):
        self.folder = Path(folder)
        self.replaces = tuple(n.rstrip("/") for n in replaces)
        self._temps: dict[str, Path] = {}
        self._placed: list[Path] = []
        self._parents: list[Path] = []  # temporary folders holding a folder of the set
        self._backup: Path | None = None  # the old set during the commit
        self._done = False
        add_cleanup(self.discard)

    def path(self, name: str) -> Path:
        """The temporary path to write the file ``name`` to (created empty, owned by the set).

        Raises:
            OutputError: the temporary file cannot be created.
        """
        if self._done:
            raise ValueError("AtomicFiles: already committed or discarded")
        if name in self._temps:
            return self._temps[name]
        stem, suffix = os.path.splitext(name)
        try:
            fd, tmp = tempfile.mkstemp(
                dir=self.folder, prefix=f"{TMP_PREFIX}{stem}-", suffix=suffix
            )
            if hasattr(os, "fchmod"):
                os.fchmod(fd, _MODE)
        except OSError as exc:
            raise OutputError(
                f"--out: cannot write in {self.folder}: {_why(exc)}", str(self.folder)
            ) from None
        os.close(fd)
        self._temps[name] = Path(tmp)
        return Path(tmp)

    def directory(self, name: str) -> Path:
        """A free path named ``name`` inside a temporary folder, for the folder ``name``: the
        caller creates and fills it (writers such as rosbags name their files after it); it is
        renamed into place like the files at commit.

        Raises:
            OutputError: the temporary name cannot be reserved.
        """
        if self._done:
            raise ValueError("AtomicFiles: already committed or discarded")
        try:
            parent = Path(tempfile.mkdtemp(dir=self.folder, prefix=f"{TMP_PREFIX}{name}-"))
        except OSError as exc:
            raise OutputError(
                f"--out: cannot write in {self.folder}: {_why(exc)}", str(self.folder)
            ) from None
        self._parents.append(parent)
        self._temps[name] = parent / name
        return parent / name

    def _old_names(self) -> list[str]:
        """The old set's names present in the folder, the new set's marker (last) first."""
        order = [*reversed(self._temps), *self.replaces]
        names = list(dict.fromkeys(order))
        return [n for n in names if os.path.lexists(self.folder / n)]

    def commit(self) -> dict[str, Path]:
        """Flush each file to disk and swap the old set for the new one (module docstring).

        Returns:
            {name: final path}.

        Raises:
            OutputError: a file cannot be flushed or renamed (the new set is removed, the old
                one put back).
        """
        final = {name: self.folder / name for name in self._temps}
        try:
            for tmp in self._temps.values():
                for f in sorted(tmp.rglob("*")) if tmp.is_dir() else [tmp]:
                    if f.is_file():
                        with open(f, "rb+") as fh:
                            os.fsync(fh.fileno())
            old = self._old_names()
            if old:
                self._backup = Path(tempfile.mkdtemp(dir=self.folder, prefix=OLD_PREFIX))
                for name in old:
                    os.replace(self.folder / name, self._backup / name)
            for name, tmp in self._temps.items():
                self._placed.append(final[name])  # before the rename: a signal between the two
                os.replace(tmp, final[name])  # must still find it to remove
            done = None
            if self._backup is not None:
                done = self._backup.with_name(DONE_PREFIX + self._backup.name[len(OLD_PREFIX) :])
                os.replace(self._backup, done)  # the new set is the folder's from here on
        except OSError as exc:
            self.discard()
            where = str(exc.filename or self.folder)
            raise OutputError(f"--out: cannot write {where}: {_why(exc)}", where) from None
        # Committed. In this order: a signal from here on must find nothing to remove (see
        # discard: a missing backup folder means committed, until it is forgotten last).
        self._placed.clear()
        self._temps.clear()
        self._backup = None
        if done is not None:
            with contextlib.suppress(OSError):
                shutil.rmtree(done)
        for parent in self._parents:
            with contextlib.suppress(OSError):
                parent.rmdir()
        self._parents.clear()
        self._done = True
        remove_cleanup(self.discard)
        _fsync_folder(self.folder)
        return final

    def discard(self) -> None:
        """Remove every file of the new set (in place already or not); put the old set back.

        Once the backup folder is renamed (the commit's last step) the new set stays: a signal
        between that rename and the end of :meth:`commit` removes nothing of it.
        """
        if self._backup is not None and not self._backup.is_dir():
            self._placed.clear()  # committed: the backup is the done folder now
            self._backup = None
            for done in self.folder.glob(DONE_PREFIX + "*"):
                with contextlib.suppress(OSError):
                    _remove(done)
        for p in [*self._temps.values(), *self._placed, *self._parents]:
            with contextlib.suppress(OSError):
                _remove(p)
        if self._backup is not None:
            for old in sorted(self._backup.iterdir()) if self._backup.is_dir() else []:
                with contextlib.suppress(OSError):
                    _remove(self.folder / old.name)
                    os.replace(old, self.folder / old.name)
            with contextlib.suppress(OSError):
                self._backup.rmdir()  # left (with what could not move) for the next run
            self._backup = None
        self._parents.clear()
        self._temps.clear()
        self._placed.clear()
        self._done = True
        remove_cleanup(self.discard)

    def __enter__(self) -> AtomicFiles:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if not self._done:
            self.discard()  # left without commit: by an exception, or a forgotten commit
        if isinstance(exc, OSError) and not isinstance(exc, BlockingIOError):
            # a writer's error (a full disk): one line naming the file, the set gone
            where = str(exc.filename or self.folder)
            raise OutputError(f"--out: cannot write {where}: {_why(exc)}", where) from None


def _remove(p: Path) -> None:
    """Remove a file, or a folder with its files (nothing if missing)."""
    if p.is_dir() and not p.is_symlink():
        shutil.rmtree(p)
    else:
        p.unlink(missing_ok=True)


def _fsync_folder(folder: Path) -> None:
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
