"""Robot model: URDF loading against Table 1, immutability, thread safety, pickling, the memo."""

from __future__ import annotations

import pickle
import sys
import threading
import time
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np
import pytest
from conftest import DRAKE_URDF, random_in_limits

from planner.robot.ik import GC
from planner.robot.model import Robot, load_robot

# Table 1 of the paper: d_i [m], alpha_i [deg]; a_i = 0.
TABLE1 = [(0.360, -90), (0, 90), (0.420, -90), (0, 90), (0.400, -90), (0, 90), (0.126, 0)]
TABLE1_LIMITS_DEG = [170, 120, 170, 120, 170, 120, 175]
N_THREADS = 4


def dh_fk(q: np.ndarray) -> np.ndarray:
    """Standard D-H chain of Table 1: T_i = Rz(theta) Tz(d) Tx(a) Rx(alpha)."""
    T = np.eye(4)
    for (d, alpha_deg), th in zip(TABLE1, q, strict=True):
        a = np.radians(alpha_deg)
        ct, st_, ca, sa = np.cos(th), np.sin(th), np.cos(a), np.sin(a)
        A = np.array(
            [
                [ct, -st_ * ca, st_ * sa, 0],
                [st_, ct * ca, -ct * sa, 0],
                [0, sa, ca, d],
                [0, 0, 0, 1],
            ]
        )
        T = T @ A
    return T


def mounted_robot() -> Robot:
    """The packaged iiwa on a tilted, shifted base (non-identity canonical maps)."""
    base = np.eye(4)
    c, s = np.cos(0.7), np.sin(0.7)
    base[:3, :3] = [[c, 0, s], [0, 1, 0], [-s, 0, c]]
    base[:3, 3] = [0.4, -0.3, 0.9]
    return load_robot(base=base)


@pytest.fixture
def fast_switching() -> Iterator[None]:
    """Switch threads every microsecond, so that races between Python calls show up."""
    old = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    try:
        yield
    finally:
        sys.setswitchinterval(old)


def test_packaged_fk_equals_table1(iiwa: Robot) -> None:
    for q in random_in_limits(iiwa, 500, seed=1):
        np.testing.assert_allclose(iiwa.fk(q), dh_fk(q), atol=1e-12, rtol=0)
    # Also outside the limits: the kinematics is the D-H chain for every joint vector.
    rng = np.random.default_rng(2)
    for q in rng.uniform(-np.pi, np.pi, (200, 7)):
        np.testing.assert_allclose(iiwa.fk(q), dh_fk(q), atol=1e-12, rtol=0)


def test_packaged_limits_are_table1(iiwa: Robot) -> None:
    np.testing.assert_allclose(iiwa.upper, np.radians(TABLE1_LIMITS_DEG), atol=1e-12)
    np.testing.assert_allclose(iiwa.lower, -np.radians(TABLE1_LIMITS_DEG), atol=1e-12)
    np.testing.assert_allclose(
        iiwa.velocity_limits, np.radians([85, 85, 100, 75, 130, 135, 135]), atol=1e-12
    )
    assert iiwa.collision_model.ngeoms >= 8
    assert iiwa.tip_frame == "iiwa_link_ee"


# ---------------------------------------------------------------------------------- immutable
def test_arrays_are_read_only(iiwa: Robot) -> None:
    arrays = {
        "lower": iiwa.lower,
        "upper": iiwa.upper,
        "velocity_limits": iiwa.velocity_limits,
        "base": iiwa.base,
        "srs.sign": iiwa.srs.sign,
        "srs.offset": iiwa.srs.offset,
        "srs.T_root_base": iiwa.srs.T_root_base,
        "srs.T_flange_tip": iiwa.srs.T_flange_tip,
        "srs.link_in_frame": iiwa.srs.link_in_frame,
    }
    for name, a in arrays.items():
        before = a.copy()
        with pytest.raises(ValueError, match="read-only"):
            a[...] = 0.0
        with pytest.raises(ValueError, match="read-only"):
            a += 1.0
        np.testing.assert_array_equal(a, before, err_msg=name)
    with pytest.raises(AttributeError):
        iiwa.lower = np.zeros(7)  # type: ignore[misc]


def test_arrays_given_are_copied_not_frozen() -> None:
    base = np.eye(4)
    base[:3, 3] = [0.1, 0.2, 0.3]
    robot = load_robot(base=base)
    assert base.flags.writeable  # the caller's array is left alone ...
    base[0, 3] = 5.0
    assert robot.base[0, 3] == 0.1  # ... and changing it does not move the robot


# ---------------------------------------------------------------------------------- threads
def _workload(robot: Robot, seed: int, n: int) -> list[Any]:
    """fk, scalar and vector ik, arm angles and limit sets of n seeded joint vectors."""
    rng = np.random.default_rng(seed)
    qs = random_in_limits(robot, n, seed=seed)
    psis = rng.uniform(-np.pi, np.pi, size=(n, 4))
    gcs = GC.all()
    out: list[Any] = []
    for k, q in enumerate(qs):
        T = robot.fk(q)
        gc = gcs[k % 8]
        out.append(T)
        out.append(robot.ik(T, float(psis[k, 0]), gc))
        out.append(robot.ik(T, psis[k], gc))
        out.append(robot.arm_angle(q))
        out.append(robot.joint_limit_intervals(T, gc).intervals)
        out.append(robot.fk(robot.ik(T, float(psis[k, 1]), gc)))
    return out


def _assert_same(a: list[Any], b: list[Any]) -> None:
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        if isinstance(x, np.ndarray):
            np.testing.assert_array_equal(x, y)
        else:
            assert x == y


def _run_threads(fn: Callable[[int], Any], n: int = N_THREADS) -> list[Any]:
    barrier = threading.Barrier(n)

    def start(i: int) -> Any:
        barrier.wait(timeout=30)
        return fn(i)

    with ThreadPoolExecutor(n) as pool:
        return list(pool.map(start, range(n)))


@pytest.mark.usefixtures("fast_switching")
@pytest.mark.parametrize("make", [load_robot, mounted_robot], ids=["iiwa", "mounted"])
def test_concurrent_calls_equal_sequential(make: Callable[[], Robot]) -> None:
    robot = make()  # fresh: every thread creates its Pinocchio data during the race
    n = 50
    expected = [_workload(robot, seed=100 + i, n=n) for i in range(N_THREADS)]
    got = _run_threads(lambda i: _workload(robot, seed=100 + i, n=n))
    for e, g in zip(expected, got, strict=True):
        _assert_same(e, g)


@pytest.mark.usefixtures("fast_switching")
def test_concurrent_fk_of_one_robot() -> None:
    """Many threads, fk only: the shortest window between Pinocchio's update and the read."""
    robot = load_robot()
    qs = [random_in_limits(robot, 1000, seed=200 + i) for i in range(N_THREADS)]
    expected = [[robot.fk(q) for q in qi] for qi in qs]
    got = _run_threads(lambda i: [robot.fk(q) for q in qs[i]])
    for e, g in zip(expected, got, strict=True):
        _assert_same(e, g)


# ---------------------------------------------------------------------------------- pickle
@pytest.mark.parametrize("which", ["iiwa", "drake", "mounted"])
def test_pickle_round_trip(which: str) -> None:
    robot = {"iiwa": load_robot, "drake": lambda: load_robot(DRAKE_URDF), "mounted": mounted_robot}[
        which
    ]()
    robot.memo(("test", "key"), lambda: (1, 2))
    robot.fk(np.zeros(7))  # this thread's data exists and must not travel
    copy = pickle.loads(pickle.dumps(robot))
    assert copy is not robot
    assert copy.urdf_path == robot.urdf_path and copy.tip_frame == robot.tip_frame
    assert copy.joint_names == robot.joint_names and copy.geometry == robot.geometry
    assert copy.collision_error == robot.collision_error
    assert copy.collision_model.ngeoms == robot.collision_model.ngeoms
    for name in ("lower", "upper", "velocity_limits", "base"):
        np.testing.assert_array_equal(getattr(copy, name), getattr(robot, name))
        assert not getattr(copy, name).flags.writeable
    for name in ("sign", "offset", "T_root_base", "T_flange_tip", "link_in_frame"):
        np.testing.assert_array_equal(getattr(copy.srs, name), getattr(robot.srs, name))
        assert not getattr(copy.srs, name).flags.writeable
    _assert_same(_workload(copy, seed=7, n=60), _workload(robot, seed=7, n=60))
    Ts = np.array([robot.fk(q) for q in random_in_limits(robot, 20, seed=8)])
    psi = np.linspace(-3.0, 3.0, 20)
    for gc in GC.all():
        np.testing.assert_array_equal(copy.ik_batch(Ts, psi, gc), robot.ik_batch(Ts, psi, gc))
        assert [(g, q.tolist()) for g, q in copy.ik_all(Ts[0], 0.3)] == [
            (g, q.tolist()) for g, q in robot.ik_all(Ts[0], 0.3)
        ]
    q = random_in_limits(robot, 5, seed=9)
    np.testing.assert_array_equal(copy.link_placements(q), robot.link_placements(q))
    np.testing.assert_array_equal(copy.fk_batch(q), robot.fk_batch(q))
    # the memo does not travel: the copy computes its own
    assert copy.memo(("test", "key"), lambda: (3, 4)) == (3, 4)
    assert robot.memo(("test", "key"), lambda: (5, 6)) == (1, 2)


# ---------------------------------------------------------------------------------- memo
def test_memo_computes_once_per_key_under_concurrent_calls() -> None:
    robot = load_robot()
    lock = threading.Lock()
    calls: dict[str, int] = {}

    def make(key: str) -> Callable[[], tuple[str, int]]:
        def build() -> tuple[str, int]:
            with lock:
                calls[key] = calls.get(key, 0) + 1
                n = calls[key]
            time.sleep(0.05)  # a slow build: every other thread arrives while it runs
            return (key, n)

        return build

    n_threads = 8
    got = _run_threads(lambda i: robot.memo(("k", i % 2), make(f"k{i % 2}")), n=n_threads)
    assert calls == {"k0": 1, "k1": 1}
    assert all(g is got[0] for g in got[0::2]) and all(g is got[1] for g in got[1::2])
    assert got[0] == ("k0", 1) and got[1] == ("k1", 1)
    # later calls return the stored value without calling make
    assert robot.memo(("k", 0), make("k0")) is got[0]
    assert calls == {"k0": 1, "k1": 1}


def test_memo_failure_is_not_stored_and_keys_do_not_block_each_other() -> None:
    robot = load_robot()

    def boom() -> int:
        raise RuntimeError("build failed")

    with pytest.raises(RuntimeError, match="build failed"):
        robot.memo("flaky", boom)
    assert robot.memo("flaky", lambda: 7) == 7  # retried, then stored
    assert robot.memo("flaky", boom) == 7
    # a slow build of one key does not hold up another key
    started, release = threading.Event(), threading.Event()

    def slow() -> str:
        started.set()
        assert release.wait(timeout=30)
        return "slow"

    with ThreadPoolExecutor(1) as pool:
        fut = pool.submit(robot.memo, "slow", slow)
        assert started.wait(timeout=30)
        assert robot.memo("fast", lambda: "fast") == "fast"  # would deadlock if serialised
        release.set()
        assert fut.result(timeout=30) == "slow"
