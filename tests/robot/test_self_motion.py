"""SelfMotion: a pose's self-motion prepared once; same answers as Robot.ik / limit sets.

Oracles: Pinocchio FK of the URDF (every solution closes the pose), dense sampling of Ψ for the
limit sets (every sampled in-limit Ψ lies in the set, every sample well inside the set is in
limits), and the Robot's own one-shot calls.
"""

from __future__ import annotations

import math
import pickle
import subprocess
import sys
import threading

import numpy as np
import pytest
from conftest import random_in_limits

from planner.errors import InputError, UnreachableError
from planner.robot.ik import GC
from planner.robot.model import Robot
from planner.robot.self_motion import SelfMotion


def test_ik_matches_robot_ik_and_closes_the_pose(iiwa: Robot, drake: Robot) -> None:
    grid = np.linspace(-math.pi, math.pi, 37)
    for robot in (iiwa, drake):
        for q in random_in_limits(robot, 10, seed=30):
            T = robot.fk(q)
            sm = robot.self_motion(T)
            psi0, gc0 = robot.arm_angle(q)
            np.testing.assert_allclose(sm.ik(psi0, gc0), q, atol=1e-9)  # its own joints back
            for gc in GC.all():
                Q = sm.ik(grid, gc)
                assert Q.shape == (37, 7)
                np.testing.assert_array_equal(Q, robot.ik(T, grid, gc))
                for k in (0, 11, 36):
                    qk = sm.ik(float(grid[k]), gc)
                    assert qk.shape == (7,)
                    np.testing.assert_array_equal(qk, robot.ik(T, float(grid[k]), gc))
                    assert np.abs(robot.fk(qk) - T).max() <= 1e-9


def test_psi_and_gc_spellings(iiwa: Robot) -> None:
    sm = iiwa.self_motion(iiwa.fk(np.array([0.2, 0.5, -0.3, -1.0, 0.4, 0.7, 0.1])))
    want = sm.ik(0.3, GC(1, -1, 1))
    for psi in (0.3, np.float64(0.3), np.array(0.3)):
        for gc in ((1, -1, 1), [1, -1, 1], np.array([1, -1, 1]), GC(1, -1, 1)):
            np.testing.assert_array_equal(sm.ik(psi, gc), want)
    np.testing.assert_array_equal(sm.ik(np.array([0.3]), (1, -1, 1))[0], want)
    assert sm.ik(np.array([]), (1, 1, 1)).shape == (0, 7)
    np.testing.assert_array_equal(sm.ik(1, (1, 1, 1)), sm.ik(1.0, (1, 1, 1)))


def test_numpy_scalars_take_the_float_path(iiwa: Robot) -> None:
    """A NumPy scalar (what a loop over an array yields) gives the float's joints bit for bit
    (it takes the float's compiled path: scripts/bench_ik.py times it); NaN is still refused."""
    T = iiwa.fk(np.array([0.2, 0.5, -0.3, -1.0, 0.4, 0.7, 0.1]))
    sm = iiwa.self_motion(T)
    import planner.robot.self_motion as smod

    for psi in (np.float64(0.3), np.float32(0.3), np.int64(1), np.int32(-2), np.array(0.3)):
        want = sm.ik(float(psi), (1, -1, 1))
        np.testing.assert_array_equal(sm.ik(psi, (1, -1, 1)), want)
        np.testing.assert_array_equal(smod.one_shot_ik(iiwa, T, psi, (1, -1, 1)), want)
        for (g, q), (g_f, q_f) in zip(iiwa.ik_all(T, psi), iiwa.ik_all(T, float(psi)), strict=True):
            assert g == g_f
            np.testing.assert_array_equal(q, q_f)
    for bad in (np.float64("nan"), np.array(np.nan)):
        with pytest.raises(InputError, match="psi"):
            sm.ik(bad, (1, 1, 1))
    S = iiwa.joint_limit_intervals(T, (1, -1, 1))
    for psi in np.linspace(-4.0, 4.0, 33):  # np.float64 values, wrapped like floats
        assert S.contains(psi) is S.contains(float(psi))


def test_bad_psi_is_an_input_error(iiwa: Robot) -> None:
    sm = iiwa.self_motion(iiwa.fk(np.full(7, 0.3)))
    for psi in (math.nan, math.inf, np.array([0.0, math.nan]), np.zeros((2, 2))):
        with pytest.raises(InputError, match="psi"):
            sm.ik(psi, (1, 1, 1))


@pytest.mark.parametrize("gc", [(1, 1), (1, 0, 1), (2, 1, 1), "abc"])
def test_bad_gc_raises_input_error(iiwa: Robot, gc: object) -> None:
    sm = iiwa.self_motion(iiwa.fk(np.full(7, 0.3)))
    with pytest.raises(InputError, match="gc"):
        sm.ik(0.0, gc)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="gc"):
        sm.joint_limit_intervals(gc)  # type: ignore[arg-type]


def test_unreachable_and_bad_poses(iiwa: Robot) -> None:
    T = np.eye(4)
    T[:3, 3] = [2.0, 0.0, 0.3]
    with pytest.raises(UnreachableError, match="beyond") as info:
        iiwa.self_motion(T)
    # the distance is the wrist centre's distance outside the shell
    W = T[:3, 3] - iiwa.geometry.d_wt * T[:3, 2]
    d_sw = np.linalg.norm(W - [0.0, 0.0, iiwa.geometry.d_bs])
    assert info.value.distance_m == pytest.approx(d_sw - iiwa.geometry.d_se - iiwa.geometry.d_ew)
    with pytest.raises(UnreachableError, match="beyond"):
        iiwa.ik(T, 0.0, (1, 1, 1))
    with pytest.raises(UnreachableError):
        iiwa.joint_limit_intervals(T, (1, 1, 1))
    bad = np.eye(4)
    bad[0, 0] = 2.0
    for pose in (bad, np.full((4, 4), np.nan), np.eye(3)):
        with pytest.raises(InputError, match="pose"):
            iiwa.self_motion(pose)


def test_joint_limit_intervals_match_robot_and_dense_sampling(iiwa: Robot, drake: Robot) -> None:
    grid = np.linspace(-math.pi, math.pi, 7201)
    for robot in (iiwa, drake):
        for q in random_in_limits(robot, 6, seed=31):
            T = robot.fk(q)
            sm = robot.self_motion(T)
            for gc in GC.all():
                s = sm.joint_limit_intervals(gc)
                assert s == robot.joint_limit_intervals(T, gc)
                per = sm.joint_limit_intervals(gc, per_joint=True)
                assert per == robot.joint_limit_intervals(T, gc, per_joint=True)
                assert sorted(per) == list(range(1, 8))
                ok = robot.within_limits(sm.ik(grid, gc), tol=1e-9)
                inside = s.contains(grid)
                assert not np.any(ok & ~s.contains(grid, tol=1e-9))  # no in-limit Ψ left out
                deep = s.shrink(1e-6).contains(grid)
                assert np.all(ok[deep])  # every Ψ well inside the set is in limits
                assert inside.sum() >= deep.sum()


def test_immutable(iiwa: Robot) -> None:
    sm = iiwa.self_motion(iiwa.fk(np.full(7, 0.2)))
    with pytest.raises(AttributeError):
        sm.T = np.eye(4)  # type: ignore[misc]
    with pytest.raises(AttributeError):
        sm.reach_excess = 0.0  # type: ignore[misc]
    with pytest.raises(AttributeError):
        del sm.robot
    with pytest.raises(ValueError):
        sm.T[0, 3] = 1.0
    # the caller's array is copied: changing it later changes nothing
    T = iiwa.fk(np.full(7, 0.2))
    sm2 = iiwa.self_motion(T)
    q = sm2.ik(0.4, (1, 1, 1))
    T[:3, 3] += 0.1
    np.testing.assert_array_equal(sm2.ik(0.4, (1, 1, 1)), q)


def test_pickle_round_trip(iiwa: Robot) -> None:
    sm = iiwa.self_motion(iiwa.fk(np.array([0.1, -0.6, 0.4, 1.2, -0.3, 0.9, 0.5])))
    sm2 = pickle.loads(pickle.dumps(sm))
    assert isinstance(sm2, SelfMotion)
    np.testing.assert_array_equal(sm2.T, sm.T)
    grid = np.linspace(-3, 3, 13)
    for gc in GC.all():
        np.testing.assert_array_equal(sm2.ik(grid, gc), sm.ik(grid, gc))
        assert sm2.joint_limit_intervals(gc) == sm.joint_limit_intervals(gc)


def test_thread_safe(iiwa: Robot) -> None:
    sms = [iiwa.self_motion(iiwa.fk(q)) for q in random_in_limits(iiwa, 8, seed=32)]
    grid = np.linspace(-math.pi, math.pi, 301)
    want = [[sm.ik(grid, gc) for gc in GC.all()] for sm in sms]
    sets = [[sm.joint_limit_intervals(gc) for gc in GC.all()] for sm in sms]
    errors: list[str] = []

    def work(offset: int) -> None:
        for rep in range(20):
            i = (offset + rep) % len(sms)
            for k, gc in enumerate(GC.all()):
                if not np.array_equal(sms[i].ik(grid, gc), want[i][k]):
                    errors.append(f"ik {i} {gc}")
                if not np.array_equal(sms[i].ik(float(grid[rep]), gc), want[i][k][rep]):
                    errors.append(f"scalar ik {i} {gc}")
                if sms[i].joint_limit_intervals(gc) != sets[i][k]:
                    errors.append(f"sets {i} {gc}")

    threads = [threading.Thread(target=work, args=(t,)) for t in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []


def test_q4_and_repr(iiwa: Robot) -> None:
    q = np.array([0.1, 0.5, 0.2, -1.3, 0.3, 0.6, 0.0])
    sm = iiwa.self_motion(iiwa.fk(q))
    qc4 = iiwa.srs.to_canonical(q)[3]
    assert sm.q4(int(np.sign(qc4))) == pytest.approx(qc4, abs=1e-12)
    assert sm.q4(-int(np.sign(qc4))) == pytest.approx(-qc4, abs=1e-12)
    with pytest.raises(InputError):
        sm.q4(0)
    assert "SelfMotion" in repr(sm)


def test_numba_is_imported_only_on_the_first_ik() -> None:
    code = (
        "import sys, numpy as np, planner\n"
        "assert 'numba' not in sys.modules, 'import planner'\n"
        "r = planner.load_robot()\n"
        "from planner.robot import self_motion\n"
        "assert 'planner.robot.kernels_ik' not in sys.modules, 'load_robot'\n"
        "r.ik(r.fk(np.zeros(7)), 0.0, (1, 1, 1))\n"
        "assert 'planner.robot.kernels_ik' in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=600)


def test_compile_kernels_uses_the_product_signatures(iiwa: Robot) -> None:
    """compile_kernels compiles exactly the specialisations the product calls (one each)."""
    from planner.robot import kernels_ik, kernels_limits
    from planner.robot.self_motion import compile_kernels

    assert compile_kernels() >= 0.0
    T = iiwa.fk(np.full(7, 0.2))
    sm = iiwa.self_motion(T)
    sm.ik(0.1, (1, 1, 1))
    sm.ik(np.array([0.1, 0.2]), (1, -1, 1))
    sm.joint_limit_intervals((-1, 1, -1))
    iiwa.ik(T, 0.3, (1, 1, -1))
    iiwa.ik_batch(np.stack([T, T]), np.zeros((2, 3)), (1, 1, 1))
    iiwa.ik_batch(T, np.zeros(3), (1, 1, 1))
    kernels = [
        kernels_ik.prepare_pose,
        kernels_ik.joints_one,
        kernels_ik.joints_many,
        kernels_ik.ik_pose,
        kernels_ik.prepare_flanges,
        kernels_ik.joints_indexed,
        kernels_limits.joint_limit_sets,
    ]
    for k in kernels:
        assert len(k.signatures) == 1, (k, k.signatures)
