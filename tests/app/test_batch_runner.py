"""The batch runner on local processes: order, a raising item, a dying worker, the initializer."""

from __future__ import annotations

import contextlib
import os
import signal
from collections.abc import Iterator

import pytest

from planner.app.batch.runner import ItemOutcome, check_ray_address, run_items
from planner.errors import PlannerError

_STATE: dict[str, int] = {}


def _init(value: int) -> None:
    _STATE["init"] = _STATE.get("init", 0) + value


def _job(x: int) -> tuple[int, int, int]:
    """x squared, the worker's pid and how often its initializer ran; 3 raises, 5 dies."""
    if x == 3:
        raise ValueError("three is bad\nsecond line")
    if x == 5:
        os._exit(7)
    return x * x, os.getpid(), _STATE["init"]


def test_outcomes_in_order_with_errors_and_crashes() -> None:
    seen: list[int] = []
    out = run_items(
        _job,
        list(range(8)),
        workers=2,
        initializer=_init,
        initargs=(1,),
        on_done=lambda o: seen.append(o.index),
    )
    assert [o.index for o in out] == list(range(8)) and sorted(seen) == list(range(8))
    assert out[3] == ItemOutcome(3, error="ValueError: three is bad")
    assert out[5] == ItemOutcome(5, error="worker process died (exit code 7)")
    good = [o for o in out if o.error is None]
    assert [o.value[0] for o in good] == [x * x for x in (0, 1, 2, 4, 6, 7)]
    assert all(o.value[2] == 1 for o in good)  # the initializer ran once in each worker
    assert os.getpid() not in {o.value[1] for o in good}  # in worker processes


def test_bad_arguments() -> None:
    with pytest.raises(PlannerError, match="--workers: expected at least 1, got 0"):
        run_items(_job, [1], workers=0)
    assert run_items(_job, []) == []
    for ok in ("auto", "ray://10.1.2.3:10001", "head.local:6379", "127.0.0.1:6379"):
        assert check_ray_address(ok) == ok
    for bad in ("", "ray://host", "host", "http://h:1", "h:port"):
        with pytest.raises(PlannerError, match="--ray: expected auto"):
            check_ray_address(bad)


def _die_once(marker: str) -> None:
    """Initializer: the first worker to start is killed (SIGKILL) while starting."""
    import signal

    try:
        fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except FileExistsError:
        return
    os.close(fd)
    os.kill(os.getpid(), signal.SIGKILL)


@contextlib.contextmanager
def _deadline(seconds: int) -> Iterator[None]:
    """Raise TimeoutError in this (the main) thread if the block runs longer than `seconds`."""

    def expired(signum: int, frame: object) -> None:
        raise TimeoutError(f"still running after {seconds} s")

    old = signal.signal(signal.SIGALRM, expired)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def _square(x: int) -> int:
    return x * x


def test_a_worker_killed_while_starting_loses_no_item(tmp_path: object) -> None:
    """Issue 30, item 6: Pebble fails every item "BrokenProcessPool" when a worker dies in
    its initializer; the runner starts a fresh pool and runs them all."""
    marker = os.path.join(str(tmp_path), "died")
    with _deadline(120):  # a hang in the pool's restart fails the test instead of CI
        out = run_items(_square, list(range(8)), workers=2, initializer=_die_once,
                        initargs=(marker,))  # fmt: skip
    assert os.path.exists(marker)  # a worker did die while starting
    assert out == [ItemOutcome(i, value=i * i) for i in range(8)]
