"""Output files that appear complete or not at all: temporary names, renamed at commit.

A run's files are written under hidden temporary names in the output folder itself
(``.planner-tmp-<name>-<random><suffix>``, the suffix kept so that writers choosing a format by
extension, like matplotlib, still do), then :meth:`AtomicFiles.commit` renames each onto its
final name (``os.replace``: atomic on POSIX and Windows within one folder), in the order the
files were requested, so the caller requests the file that marks a complete run
(``summary.json``) last. Until then, an exception passing through the ``with`` block (Ctrl-C
included) or a signal handled by :mod:`planner.app.interrupts` removes every temporary file and
every file of this set already renamed into place: a failed or interrupted run leaves none of
its files.

:func:`prepare_folder` is the start of a run: it creates the folder, checks that a file can be
created in it (:class:`~planner.errors.OutputError`, exit code 2, otherwise) and removes the
previous run's files by name, and temporary files a killed run left behind.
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
from planner.errors import OutputError

__all__ = ["TMP_PREFIX", "AtomicFiles", "prepare_folder"]

#: Name prefix of temporary files (hidden on POSIX; removed by :func:`prepare_folder`).
TMP_PREFIX = ".planner-tmp-"


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


#: Permissions of the written files: those of a plain ``open(..., "w")`` (mkstemp makes 0o600).
_MODE = 0o666 & ~_umask()


def _why(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


def prepare_folder(folder: Path | str, names: Iterable[str]) -> Path:
    """Create ``folder``, check it is writable and remove the files ``names`` of a previous run.

    Args:
        folder: the output folder (created with its parents if missing).
        names: file names inside it that a run writes (removed if present).

    Returns:
        The folder as an absolute path.

    Raises:
        OutputError: the folder cannot be created or written, or one of ``names`` exists and
            is not a file (a folder of that name) or cannot be removed.
    """
    path = Path(folder).expanduser().absolute()
    if path.exists() and not path.is_dir():
        raise OutputError(f"--out: {path} exists and is not a folder", str(path))
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"--out: cannot create folder {path}: {_why(exc)}", str(path)) from None
    try:
        fd, probe = tempfile.mkstemp(dir=path, prefix=TMP_PREFIX + "probe-")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise OutputError(f"--out: cannot write in {path}: {_why(exc)}", str(path)) from None
    for name in names:
        target = path / name
        if target.is_dir() and not target.is_symlink():
            raise OutputError(f"--out: {target} is a folder, expected a file name", str(target))
        try:
            target.unlink(missing_ok=True)
        except OSError as exc:
            msg = f"--out: cannot remove the old {target}: {_why(exc)}"
            raise OutputError(msg, str(target)) from None
    for stale in path.glob(TMP_PREFIX + "*"):
        with contextlib.suppress(OSError):  # not ours to remove: harmless
            _remove(stale)
    return path


class AtomicFiles:
    """A set of files in one folder, written under temporary names and renamed at commit.

    Use as a context manager; see the module docstring::

        with AtomicFiles(out) as files:
            write_csv(files.path("trajectory.csv"))
            files.path("summary.json").write_text(text)
            final = files.commit()      # {name: final path}

    Args:
        folder: an existing, writable folder.
    """

    def __init__(self, folder: Path | str):
        self.folder = Path(folder)
        self._temps: dict[str, Path] = {}
        self._placed: list[Path] = []
        self._parents: list[Path] = []  # temporary folders holding a folder of the set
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

    def commit(self) -> dict[str, Path]:
        """Flush each file to disk and rename it onto its final name, in request order.

        Returns:
            {name: final path}.

        Raises:
            OutputError: a file cannot be flushed or renamed (all files of the set are removed).
        """
        final = {name: self.folder / name for name in self._temps}
        try:
            for tmp in self._temps.values():
                for f in sorted(tmp.rglob("*")) if tmp.is_dir() else [tmp]:
                    if f.is_file():
                        with open(f, "rb+") as fh:
                            os.fsync(fh.fileno())
            for name, tmp in self._temps.items():
                self._placed.append(final[name])  # before the rename: a signal between the two
                os.replace(tmp, final[name])  # must still find it to remove
        except OSError as exc:
            self.discard()
            raise OutputError(f"--out: cannot write {exc.filename}: {_why(exc)}") from None
        self._temps.clear()
        self._placed.clear()
        for parent in self._parents:
            with contextlib.suppress(OSError):
                parent.rmdir()
        self._parents.clear()
        self._done = True
        remove_cleanup(self.discard)
        _fsync_folder(self.folder)
        return final

    def discard(self) -> None:
        """Remove every temporary file and every file of the set already renamed into place."""
        for p in [*self._temps.values(), *self._placed, *self._parents]:
            with contextlib.suppress(OSError):
                _remove(p)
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
