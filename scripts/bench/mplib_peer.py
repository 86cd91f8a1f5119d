"""The mplib worker process seen from the benchmark: start it, send JSON requests, read answers.

One worker (``scripts/bench/mplib_worker.py`` run by the mplib venv's interpreter) per benchmark
process, started on the first mplib job and kept for the others; each task's scene is sent to
it once. The interpreter is the one `bench.mplib_venv.ensure_venv` returned in the main
process, handed down in ``$PLANNER_BENCH_MPLIB_PYTHON`` (spawned job processes inherit it). The
worker's stderr (mplib's own prints) goes to a temporary log whose tail an error quotes.
"""

from __future__ import annotations

import atexit
import json
import os
import subprocess
import tempfile
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import IO, Any

from bench.suite import PEER_METHODS, Suite, suite_error
from planner.errors import PlannerError

__all__ = ["PYTHON_ENV", "WORKER", "MplibPeer", "PeerError", "peer", "prepare_peers"]

#: The worker script (run by the venv's interpreter; it imports no project code).
WORKER = Path(__file__).resolve().with_name("mplib_worker.py")

#: Environment variable with the venv interpreter, set by the benchmark's main process.
PYTHON_ENV = "PLANNER_BENCH_MPLIB_PYTHON"


class PeerError(PlannerError):
    """The mplib worker failed to answer or answered an error (names the request)."""


class MplibPeer:
    """A running mplib worker (or another peer's JSON-lines worker: ``worker``, ``label``).

    Args:
        python: the mplib venv's interpreter.
        worker: the worker script.
        label: the peer's name in messages.
    """

    def __init__(self, python: Path | str, worker: Path = WORKER, label: str = "mplib") -> None:
        self.python = Path(python)
        self.label = label
        # the worker's stderr: kept open for the worker's life, closed by close()
        self._log: IO[bytes] = tempfile.NamedTemporaryFile(  # noqa: SIM115
            prefix=f"{label}-worker-", suffix=".log"
        )
        self.proc = subprocess.Popen(
            [str(self.python), "-u", str(worker)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=self._log,
            text=True,
            env=_clean_env(),
        )
        self.scenes: set[str] = set()
        self.versions = self.request("hello")

    def request(self, op: str, **fields: Any) -> dict[str, Any]:
        """Send one request and return its answer.

        Raises:
            PeerError: the worker is gone, sent no valid JSON, or answered ``ok: false``.
        """
        stdin, stdout = self.proc.stdin, self.proc.stdout
        if stdin is None or stdout is None or self.proc.poll() is not None:
            raise PeerError(f"{self.label} worker: not running ({self._tail()})")
        try:
            stdin.write(json.dumps(dict(fields, op=op)) + "\n")
            stdin.flush()
            line = stdout.readline()
        except (BrokenPipeError, OSError) as exc:
            raise PeerError(f"{self.label} worker: {op}: {exc} ({self._tail()})") from None
        if not line:
            raise PeerError(
                f"{self.label} worker: {op}: no answer, the worker ended ({self._tail()})"
            )
        try:
            answer = json.loads(line)
        except json.JSONDecodeError:
            raise PeerError(
                f"{self.label} worker: {op}: not a JSON answer: {line[:200]!r}"
            ) from None
        if not isinstance(answer, dict) or not answer.get("ok"):
            err = answer.get("error") if isinstance(answer, dict) else answer
            raise PeerError(f"{self.label} worker: {op}: {err}")
        return answer

    def close(self) -> None:
        """Ask the worker to quit and wait for it (killed after 5 s)."""
        if self.proc.poll() is None:
            try:
                self.request("quit")
                self.proc.wait(timeout=5)
            except (PeerError, subprocess.TimeoutExpired):
                self.proc.kill()
                self.proc.wait()
        for stream in (self.proc.stdin, self.proc.stdout):
            if stream is not None:
                stream.close()
        self._log.close()

    def _tail(self) -> str:
        try:
            self._log.flush()
            text = Path(self._log.name).read_text(errors="replace")
        except OSError:
            return "no log"
        lines = [ln for ln in text.splitlines() if ln.strip()]
        return "; ".join(lines[-3:])[-300:] if lines else "no output"


def _clean_env() -> dict[str, str]:
    """This process's environment without the project's Python paths (the venv is separate)."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env.setdefault("OMP_NUM_THREADS", "1")
    return env


_PEER: list[MplibPeer] = []


def peer() -> MplibPeer:
    """This process's mplib worker, started on first use.

    Raises:
        PeerError: ``$PLANNER_BENCH_MPLIB_PYTHON`` is not set (the main process did not prepare
            the venv) or the worker does not start.
    """
    if _PEER and _PEER[0].proc.poll() is None:
        return _PEER[0]
    python = os.environ.get(PYTHON_ENV)
    if not python:
        raise PeerError(f"mplib worker: ${PYTHON_ENV} is not set (the mplib venv was not prepared)")
    _PEER[:] = [MplibPeer(python)]
    return _PEER[0]


def close_peer() -> None:
    """Stop this process's worker, if one runs."""
    while _PEER:
        _PEER.pop().close()


atexit.register(close_peer)


def prepare_peers(
    suite: Suite,
    jobs: list[tuple[str, str, int]],
    peers: str,
    venv: Path | None,
    notice: Callable[[str], None],
    keep: bool = True,
) -> tuple[Suite, list[tuple[str, str, int]]]:
    """Apply ``--peers``: drop the jobs of peers not asked for, or get their venv ready.

    Args:
        suite, jobs: as `bench.suite.select` returned them.
        peers: ``none`` or a comma-separated list of peer names (``mplib``, ``pyroboplan``).
        venv: the mplib venv directory (None: `bench.mplib_venv.default_venv`); pyroboplan's
            is `bench.pyroboplan_peer.VENV_NAME` beside it.
        notice: prints a one-line message (a skipped peer, a venv being created).
        keep: keep the worker started here as this process's (the jobs run in this process);
            False: stop it after the check (the jobs run in other processes).

    Returns:
        The suite and jobs without the skipped peers' methods.

    Raises:
        SceneError: an unknown peer name.
        PeerSetupError: the venv could not be made, or mplib does not import in it.
    """
    from bench.mplib_venv import PeerSetupError, ensure_venv

    names = [] if peers.strip() == "none" else [p.strip() for p in peers.split(",") if p.strip()]
    unknown = [p for p in names if p not in PEER_METHODS]
    if unknown:
        raise suite_error(
            "--peers", f"unknown peer {unknown[0]!r} (expected none or {', '.join(PEER_METHODS)})"
        )
    for name, methods in PEER_METHODS.items():
        mine = [j for j in jobs if j[1] in methods]
        if not mine:
            continue
        if name not in names:
            notice(
                f"{name} peer skipped (--peers {peers}): its {len(mine)} runs "
                f"({', '.join(methods)}) are not in the results"
            )
            jobs = [j for j in jobs if j[1] not in methods]
            suite = replace(
                suite,
                path_methods=tuple(m for m in suite.path_methods if m not in methods),
                reach_methods=tuple(m for m in suite.reach_methods if m not in methods),
            )
            continue
        if name == "pyroboplan":
            from bench import pyroboplan_peer as pp

            python = pp.ensure_venv(None if venv is None else venv.with_name(pp.VENV_NAME), notice)
            env, start, stop = pp.PYTHON_ENV, pp.peer, pp.close_peer
        else:
            python = ensure_venv(venv, notice)
            env, start, stop = PYTHON_ENV, peer, close_peer
        os.environ[env] = str(python)
        try:
            start()  # starts the worker, which imports the peer: a broken venv fails here
        except PeerError as exc:
            raise PeerSetupError(
                f"{name} venv {python.parent.parent}: the worker does not start ({exc}); delete "
                "the venv to have it made again, or run with --peers none"
            ) from None
        if not keep:
            stop()
    return suite, jobs
