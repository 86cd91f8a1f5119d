"""One function over many items on a local process pool (Pebble) or a Ray cluster, no item lost.

The runner is the toolkit's only parallel executor: `planner batch` and the benchmarks use it.
It schedules nothing itself: the local executor is Pebble's process pool (spawned workers; a
worker that dies fails only the item it was running, and Pebble starts a new one; a pool
that breaks because a worker died while starting, before any item ran in it, is replaced and
its items run again, up to MAX_POOL_RESTARTS times), the
distributed one is Ray (tasks with ``max_retries=0``, so a crashed item is reported, not
silently re-run). Each worker runs ``initializer(*initargs)`` once before its first item.
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import re
import uuid
from collections.abc import Callable, Sequence
from concurrent.futures import as_completed
from dataclasses import dataclass
from typing import Any

from planner.app.interrupts import add_cleanup, remove_cleanup
from planner.errors import PlannerError

log = logging.getLogger(__name__)

__all__ = [
    "MAX_POOL_RESTARTS",
    "RAY_CONNECT_TIMEOUT_S",
    "ItemOutcome",
    "check_ray_address",
    "default_workers",
    "reach_ray_address",
    "run_items",
]

#: `--ray` addresses: ``auto``, a Ray Client ``ray://HOST:PORT``, or a head's ``HOST:PORT``.
_RAY_ADDRESS = re.compile(r"^(auto|ray://[^\s:/]+:\d{1,5}|[^\s:/]+:\d{1,5})$")

#: Threads per worker for the numerical libraries (one core each).
_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


@dataclass(frozen=True)
class ItemOutcome:
    """What became of one item.

    Attributes:
        index: position of the item in the input.
        value: what the function returned (None when `error` is set).
        error: why there is no value: the worker died (its exit code or Ray's word), or the
            function raised (type and first line); None on success.
    """

    index: int
    value: Any = None
    error: str | None = None


def default_workers() -> int:
    """Worker count when none is given: the CPUs this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def check_ray_address(address: str) -> str:
    """Return `address` if it is a `--ray` address, else raise.

    Raises:
        PlannerError: not ``auto``, ``ray://HOST:PORT`` or ``HOST:PORT`` with a port in
            1-65535 (exit code 2).
    """
    if not _RAY_ADDRESS.match(address):
        raise PlannerError(f"--ray: expected auto, ray://HOST:PORT or HOST:PORT, got {address!r}")
    if address != "auto":
        port = int(address.rsplit(":", 1)[1])
        if not 1 <= port <= 65535:
            raise PlannerError(f"--ray {address}: the port must be in 1-65535, got {port}")
    return address


#: Longest wait [s] for a `--ray` HOST:PORT to resolve and accept a TCP connection.
RAY_CONNECT_TIMEOUT_S = 5.0


def reach_ray_address(address: str, timeout: float = RAY_CONNECT_TIMEOUT_S) -> None:
    """Refuse a `--ray` HOST:PORT that does not resolve or accept a connection within
    ``timeout`` seconds (Ray itself retries an unreachable head for minutes, deaf to
    Ctrl-C). ``auto`` is left to Ray, which fails at once without a local cluster.

    Raises:
        PlannerError: the host is unknown or the port refuses, or neither within ``timeout``
            (exit code 2).
    """
    import socket
    import threading

    if address == "auto":
        return
    host, port = address.removeprefix("ray://").rsplit(":", 1)
    outcome: list[BaseException | None] = []

    def probe() -> None:  # in a thread: getaddrinfo has no timeout of its own
        try:
            with socket.create_connection((host, int(port)), timeout=timeout):
                pass
            outcome.append(None)
        except (OSError, UnicodeError) as exc:
            outcome.append(exc)

    worker = threading.Thread(target=probe, name="ray-probe", daemon=True)
    worker.start()
    worker.join(timeout + 0.5)
    if not outcome:
        raise PlannerError(f"--ray {address}: cannot connect (no answer within {timeout:g} s)")
    exc = outcome[0]
    if exc is not None:
        why = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc) or "error"
        if isinstance(exc, socket.gaierror):
            why = f"unknown host {host!r}"
        elif isinstance(exc, TimeoutError):
            why = f"no answer within {timeout:g} s"
        raise PlannerError(f"--ray {address}: cannot connect ({why})")


def run_items(
    fn: Callable[[Any], Any],
    items: Sequence[Any],
    *,
    workers: int | None = None,
    ray_address: str | None = None,
    initializer: Callable[..., None] | None = None,
    initargs: tuple[Any, ...] = (),
    on_done: Callable[[ItemOutcome], None] | None = None,
    pythonpath: Sequence[str] = (),
) -> list[ItemOutcome]:
    """Run ``fn(item)`` for every item, in parallel; one outcome per item, in input order.

    Args:
        fn: a module-level function (workers import it by name).
        items: picklable inputs.
        workers: local worker processes (default: the CPU count); ignored with `ray_address`
            (Ray uses the cluster's CPUs, one per item).
        ray_address: run on this Ray cluster instead (see `check_ray_address`).
        initializer: run once in each worker before its first item, with `initargs`.
        on_done: called in this process as each item finishes (any order).
        pythonpath: folders the Ray workers need on their path to import `fn` (e.g. scripts/);
            local workers inherit this process's path.

    Raises:
        PlannerError: `workers` < 1, a bad Ray address, Ray not installed or not reachable.
    """
    if workers is not None and workers < 1:
        raise PlannerError(f"--workers: expected at least 1, got {workers}")
    if not items:
        return []
    if ray_address is not None:
        outcomes = _run_ray(
            fn, items, check_ray_address(ray_address), initializer, initargs, on_done, pythonpath
        )
    else:
        outcomes = _run_local(
            fn, items, workers or default_workers(), initializer, initargs, on_done
        )
    return sorted(outcomes, key=lambda o: o.index)


def _error_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return f"{type(exc).__name__}: {text.splitlines()[0]}" if text else type(exc).__name__


# ------------------------------------------------------------------------- local processes
#: Fresh pools started when a pool breaks (a worker killed while it starts, before any
#: item ran in it: Pebble then fails every item "BrokenProcessPool"); its items run again.
MAX_POOL_RESTARTS = 3


def _run_local(
    fn: Callable[[Any], Any],
    items: Sequence[Any],
    workers: int,
    initializer: Callable[..., None] | None,
    initargs: tuple[Any, ...],
    on_done: Callable[[ItemOutcome], None] | None,
) -> list[ItemOutcome]:
    for var in _THREAD_VARS:
        os.environ.setdefault(var, "1")
    outcomes: list[ItemOutcome] = []
    todo = list(range(len(items)))
    for attempt in range(MAX_POOL_RESTARTS + 1):
        last = attempt == MAX_POOL_RESTARTS
        done, todo = _run_pool(fn, items, todo, workers, initializer, initargs, on_done, last)
        outcomes.extend(done)
        if not todo:
            break
        log.warning("the worker pool broke (a worker died starting): %d items run again", len(todo))
    return outcomes


def _run_pool(
    fn: Callable[[Any], Any],
    items: Sequence[Any],
    todo: list[int],
    workers: int,
    initializer: Callable[..., None] | None,
    initargs: tuple[Any, ...],
    on_done: Callable[[ItemOutcome], None] | None,
    last: bool,
) -> tuple[list[ItemOutcome], list[int]]:
    """Run the items ``todo`` on one pool; their outcomes and the items to run again (the pool
    broke; none if `last`)."""
    from concurrent.futures.process import BrokenProcessPool

    from pebble import ProcessExpired, ProcessPool

    ctx = multiprocessing.get_context("spawn")
    outcomes: list[ItemOutcome] = []
    again: list[int] = []
    pool = ProcessPool(
        max_workers=min(workers, len(todo)),
        context=ctx,
        initializer=initializer,
        initargs=initargs,
    )
    add_cleanup(_kill_workers)  # a signal ends this process at once: the workers with it
    try:
        futures: dict[Any, int] = {pool.schedule(fn, args=(items[i],)): i for i in todo}
        for fut in as_completed(futures):
            i = futures[fut]
            try:
                out = ItemOutcome(i, value=fut.result())
            except ProcessExpired as exc:  # the worker died running this item: its outcome
                out = ItemOutcome(i, error=f"worker process died (exit code {exc.exitcode})")
            except BrokenProcessPool as exc:  # not this item's doing: run it again
                if not last:
                    again.append(i)
                    continue
                out = ItemOutcome(i, error=f"worker processes keep dying ({_error_line(exc)})")
            except Exception as exc:
                out = ItemOutcome(i, error=_error_line(exc))
            outcomes.append(out)
            if on_done is not None:
                on_done(out)
    finally:
        remove_cleanup(_kill_workers)
        pool.stop()  # workers still running (only after an interrupt) are ended
        pool.join()
    return outcomes, sorted(again)


def _kill_workers() -> None:
    """Signal cleanup (`planner.app.interrupts`): end this process's worker processes now,
    rather than leave them to notice, seconds later, that their parent is gone."""
    import signal

    for child in multiprocessing.active_children():
        if child.pid is not None:
            with contextlib.suppress(OSError):
                os.kill(child.pid, signal.SIGKILL)


# ------------------------------------------------------------------------------------- Ray
_INITIALISED: set[str] = set()


def _ray_call(
    token: str, fn: Callable[[Any], Any], item: Any, init: Any, initargs: tuple[Any, ...]
) -> Any:
    """Body of a Ray task: the worker's initializer once per run, then ``fn(item)``."""
    if token not in _INITIALISED:
        if init is not None:
            init(*initargs)
        _INITIALISED.add(token)
    return fn(item)


def import_ray() -> Any:
    try:
        import ray
    except ImportError:
        raise PlannerError(
            "--ray: Ray is not installed; install the cluster extra: pip install 'planner[cluster]'"
        ) from None
    return ray


def _run_ray(
    fn: Callable[[Any], Any],
    items: Sequence[Any],
    address: str,
    initializer: Callable[..., None] | None,
    initargs: tuple[Any, ...],
    on_done: Callable[[ItemOutcome], None] | None,
    pythonpath: Sequence[str],
) -> list[ItemOutcome]:
    ray = import_ray()
    reach_ray_address(address)
    env = {var: "1" for var in _THREAD_VARS}
    if pythonpath:
        env["PYTHONPATH"] = os.pathsep.join(
            [*pythonpath, *filter(None, [os.environ.get("PYTHONPATH", "")])]
        )
    elif os.environ.get("PYTHONPATH"):
        env["PYTHONPATH"] = os.environ["PYTHONPATH"]
    try:
        ray.init(
            address=address,
            runtime_env={"env_vars": env},
            logging_level=logging.WARNING,
            log_to_driver=False,
        )
    except ImportError as exc:  # ray:// needs Ray Client (grpcio)
        raise PlannerError(f"--ray {address}: {exc}; pip install 'planner[cluster]'") from None
    except Exception as exc:  # ConnectionError, or Ray's own errors for a bad head
        raise PlannerError(f"--ray {address}: cannot connect ({_error_line(exc)})") from None
    outcomes: list[ItemOutcome] = []
    try:
        task = ray.remote(num_cpus=1, max_retries=0)(_ray_call)
        token = uuid.uuid4().hex
        args_ref = ray.put(initargs)
        refs = {
            task.remote(token, fn, item, initializer, args_ref): i for i, item in enumerate(items)
        }
        pending = list(refs)
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            for ref in ready:
                out = _ray_outcome(ray, ref, refs[ref])
                outcomes.append(out)
                if on_done is not None:
                    on_done(out)
    finally:
        ray.shutdown()
    return outcomes


def _ray_outcome(ray: Any, ref: Any, index: int) -> ItemOutcome:
    try:
        return ItemOutcome(index, value=ray.get(ref))
    except ray.exceptions.RayTaskError as exc:  # fn raised: report its own exception
        cause = getattr(exc, "cause", None)
        return ItemOutcome(index, error=_error_line(cause if cause is not None else exc))
    except ray.exceptions.RayError as exc:  # the worker or its node died
        return ItemOutcome(index, error=f"worker process died ({_error_line(exc)})")
