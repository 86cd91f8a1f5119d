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
folder; the next run in the folder (:func:`~planner.app.outputs.folder.prepare_folder`)
restores it, or removes it once renamed ``.planner-done-``.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterable
from pathlib import Path
from types import TracebackType

from planner.app.interrupts import add_cleanup, remove_cleanup
from planner.app.outputs.folder import (
    DONE_PREFIX,
    LOCK_NAME,
    OLD_PREFIX,
    TMP_PREFIX,
    fsync_folder,
    locked_folder,
    os_reason,
    prepare_folder,
    release_folder,
    remove_path,
)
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


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


#: Permissions of the written files: those of a plain ``open(..., "w")`` (mkstemp makes 0o600).
_MODE = 0o666 & ~_umask()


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
                f"--out: cannot write in {self.folder}: {os_reason(exc)}", str(self.folder)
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
                f"--out: cannot write in {self.folder}: {os_reason(exc)}", str(self.folder)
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
            raise OutputError(f"--out: cannot write {where}: {os_reason(exc)}", where) from None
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
        fsync_folder(self.folder)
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
                    remove_path(done)
        for p in [*self._temps.values(), *self._placed, *self._parents]:
            with contextlib.suppress(OSError):
                remove_path(p)
        if self._backup is not None:
            for old in sorted(self._backup.iterdir()) if self._backup.is_dir() else []:
                with contextlib.suppress(OSError):
                    remove_path(self.folder / old.name)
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
            raise OutputError(f"--out: cannot write {where}: {os_reason(exc)}", where) from None
