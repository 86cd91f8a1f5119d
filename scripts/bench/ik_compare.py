"""ssik against this toolkit, per call, in one process (`scripts/bench_ik.py`), and start-up costs.

See `bench.ssik_peer` for how the peer is built and called; every comparison first checks that
both return the same joints and sets, then times them interleaved (each repeat runs every peer
once, in a rotated order).
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from bench.ssik_peer import SsikPeer, wrapped_diff
from planner.core.intervals import IntervalSet
from planner.robot.ik import GC
from planner.robot.model import Robot


class Timing(NamedTuple):
    """Median wall-clock and process CPU time [s] of repeated runs."""

    wall: float
    cpu: float

    def __truediv__(self, n: float) -> Timing:
        return Timing(self.wall / n, self.cpu / n)

    def us(self) -> tuple[float, float]:
        return self.wall * 1e6, self.cpu * 1e6


def interleaved(fns: dict[str, Callable[[], object]], repeats: int) -> dict[str, Timing]:
    """Median wall / CPU time [s] of each fn over `repeats` rounds, the peers taking turns in
    every round (rotated order), so that a change of load hits all of them alike."""
    names = list(fns)
    for n in names:
        fns[n]()  # warm-up
    wall: dict[str, list[float]] = {n: [] for n in names}
    cpu: dict[str, list[float]] = {n: [] for n in names}
    for r in range(repeats):
        for n in names[r % len(names) :] + names[: r % len(names)]:
            c0, t0 = time.process_time(), time.perf_counter()
            fns[n]()
            wall[n].append(time.perf_counter() - t0)
            cpu[n].append(time.process_time() - c0)
    return {n: Timing(float(np.median(wall[n])), float(np.median(cpu[n]))) for n in names}


def run_peers(
    robot: Robot, n_poses: int, n_sets: int, seed: int, repeats: int, batch: int
) -> dict[str, Any]:
    """Ours against ssik (public API and native objects) on the same poses; answers compared."""
    peer = SsikPeer(robot)
    rng = np.random.default_rng(seed + 100)
    qs = rng.uniform(robot.lower, robot.upper, size=(n_poses, 7))
    Ts = [robot.fk(q) for q in qs]
    cfg = [robot.arm_angle(q) for q in qs]
    out: dict[str, Any] = {
        "peer_poses": n_poses,
        "peer_set_poses": n_sets,
        "ssik_solver": peer.solver,
        "ssik_fk_max_diff": peer.check(qs[:50]),
    }
    nat0 = peer.native_charts(Ts[0])
    idx = {gc: peer.native_index(nat0, gc) for gc in GC.all()}
    sms = [robot.self_motion(T) for T in Ts]
    nats = [peer.native_charts(T) for T in Ts]
    labels0 = [tuple(int(v) for v in r) for r in np.asarray(nat0.labels)]

    # --- agreement. ssik's swivel angle t is its own parameterisation; it equals our Ψ on
    # generic poses but not on all (e.g. elbow nearly stretched), so each solver is asked for
    # the generating configuration in its own coordinate (ssik: `locate`), and both must return
    # the generating joints. Grids and sets are compared where the coordinates agree.
    grid = np.linspace(-np.pi, np.pi, batch, endpoint=False)
    ssik_at: list[tuple[int, float]] = []
    same: list[int] = []
    worst_q = 0.0
    for k, (T, (psi, gc)) in enumerate(zip(Ts, cfg, strict=True)):
        if [tuple(int(v) for v in r) for r in np.asarray(nats[k].labels)] != labels0:
            raise RuntimeError("ssik: the native chart order changed between poses")
        i, t, _ = nats[k].locate(np.ascontiguousarray(qs[k]), 1e-6)
        ssik_at.append((int(i), float(t)))
        worst_q = max(
            worst_q,
            wrapped_diff(robot.ik(T, psi, gc), qs[k]),
            wrapped_diff(sms[k].ik(psi, gc), qs[k]),
            wrapped_diff(nats[k].q(int(i), np.array([t]))[0], qs[k]),
            wrapped_diff(peer.arm.self_motion(T).by_label(labels0[int(i)]).q(t), qs[k]),
        )
        if wrapped_diff(np.array([t]), np.array([psi])) < 1e-9 and all(
            wrapped_diff(sms[k].ik(psi, g), nats[k].q(idx[g], np.array([psi]))[0]) < 1e-9
            for g in GC.all()
        ):
            same.append(k)
    out["agree_q_max_rad"] = worst_q
    out["same_parameterisation_poses"] = len(same)
    worst_grid = 0.0
    for k in same[:5]:
        for gc in GC.all():
            worst_grid = max(
                worst_grid, wrapped_diff(sms[k].ik(grid, gc), nats[k].q(idx[gc], grid))
            )
    out["agree_grid_max_rad"] = worst_grid
    charts = [
        peer.arm.self_motion(T).by_label(labels0[i]) for T, (i, _) in zip(Ts, ssik_at, strict=True)
    ]
    one = [np.array([t]) for _, t in ssik_at]

    # --- one-shot and prepared calls, every pose at its own (Ψ, GC)
    pairs = list(zip(Ts, cfg, strict=True))

    def ours_oneshot() -> None:
        for T, (psi, gc) in pairs:
            robot.ik(T, psi, gc)

    own = [(T, labels0[i], i, t) for T, (i, t) in zip(Ts, ssik_at, strict=True)]

    def ssik_pub_oneshot() -> None:
        for T, label, _, t in own:
            peer.arm.self_motion(T).by_label(label).q(t)

    def ssik_nat_oneshot() -> None:
        for k, (T, _, i, _) in enumerate(own):
            peer.native_charts(T).q(i, one[k])

    def ours_prepared() -> None:
        for sm, (psi, gc) in zip(sms, cfg, strict=True):
            sm.ik(psi, gc)

    def ssik_pub_prepared() -> None:
        for ch, (_, t) in zip(charts, ssik_at, strict=True):
            ch.q(t)

    def ssik_nat_prepared() -> None:
        for nat, o, (i, _) in zip(nats, one, ssik_at, strict=True):
            nat.q(i, o)

    t = interleaved(
        {
            "ours_oneshot": ours_oneshot,
            "ssik_public_oneshot": ssik_pub_oneshot,
            "ssik_native_oneshot": ssik_nat_oneshot,
            "ours_prepared": ours_prepared,
            "ssik_public_prepared": ssik_pub_prepared,
            "ssik_native_prepared": ssik_nat_prepared,
        },
        repeats,
    )
    for name, tm in t.items():
        out[f"{name}_us"], out[f"{name}_cpu_us"] = (tm / n_poses).us()

    # --- batch of `batch` Ψ for one pose (5 poses, per Ψ)
    gcs = [cfg[k][1] for k in range(5)]

    def batch_fns() -> dict[str, Callable[[], object]]:
        return {
            "ours_batch": lambda: [sms[k].ik(grid, gcs[k]) for k in range(5)],
            "ours_oneshot_batch": lambda: [robot.ik(Ts[k], grid, gcs[k]) for k in range(5)],
            "ssik_public_batch": lambda: [charts[k].q(grid) for k in range(5)],
            "ssik_native_batch": lambda: [nats[k].q(ssik_at[k][0], grid) for k in range(5)],
        }

    t = interleaved(batch_fns(), max(1, repeats // 2))
    out["batch_size"] = batch
    for name, tm in t.items():
        out[f"{name}_us"], out[f"{name}_cpu_us"] = (tm / (5 * batch)).us()

    # --- in-limit Ψ sets per (pose, branch), all 8 branches of n_sets poses
    sub = list(range(min(n_sets, n_poses)))
    haus, count_differs, empty_differs = 0.0, 0, 0
    for k in [k for k in sub if k in same]:
        for gc in GC.all():
            ours = sms[k].joint_limit_intervals(gc)
            theirs = IntervalSet(nats[k].in_limits(idx[gc], peer.lo, peer.hi).tolist())
            pub = IntervalSet(peer.public_chart(Ts[k], gc).in_limits())
            if ours.is_empty or theirs.is_empty:
                empty_differs += ours.is_empty != theirs.is_empty
            else:
                haus = max(haus, ours.hausdorff(theirs), ours.hausdorff(pub))
            count_differs += len(ours.arcs()) != len(theirs.arcs())
    out["agree_sets_hausdorff_max_rad"] = haus
    out["agree_sets_arc_count_differs"] = count_differs
    out["agree_sets_empty_differs"] = empty_differs
    out["set_pairs"] = len(sub) * 8
    out["set_pairs_compared"] = len([k for k in sub if k in same]) * 8
    tk = [(Ts[k], sms[k], nats[k]) for k in sub]
    G = GC.all()

    def ours_sets_prepared() -> None:
        for _, sm, _ in tk:
            for g in G:
                sm.joint_limit_intervals(g)

    def ours_sets_oneshot() -> None:
        for T, _, _ in tk:
            for g in G:
                robot.joint_limit_intervals(T, g)

    def ssik_public_sets() -> None:
        for T, _, _ in tk:
            for g in G:
                peer.public_chart(T, g).in_limits()

    def ssik_native_sets() -> None:
        for _, _, n in tk:
            for g in G:
                peer.native_in_limits(n, idx[g])

    t = interleaved(
        {
            "ours_sets_prepared": ours_sets_prepared,
            "ours_sets_oneshot": ours_sets_oneshot,
            "ssik_public_sets": ssik_public_sets,
            "ssik_native_sets": ssik_native_sets,
        },
        max(1, repeats // 2),
    )
    for name, tm in t.items():
        out[f"{name}_us"], out[f"{name}_cpu_us"] = (tm / (len(sub) * 8)).us()
    return out


def peer_table(r: dict[str, Any]) -> str:
    """Markdown table: ours against ssik, per call."""

    def cell(key: str) -> str:
        return f"{r[key + '_us']:.3g} µs (CPU {r[key + '_cpu_us']:.3g})"

    rows = []
    for label, ours, pub, nat, factor in (
        ("one-shot IK (pose + Ψ -> q)", "ours_oneshot", "ssik_public_oneshot",
         "ssik_native_oneshot", 1.0),
        ("prepared pose, one Ψ -> q", "ours_prepared", "ssik_public_prepared",
         "ssik_native_prepared", 1.0),
        (f"batch of {r['batch_size']:,} Ψ, per Ψ", "ours_batch", "ssik_public_batch",
         "ssik_native_batch", 1.0),
        ("in-limit Ψ set per (pose, branch), prepared", "ours_sets_prepared",
         "ssik_public_sets", "ssik_native_sets", 0.1),
        ("in-limit Ψ set per (pose, branch), one-shot", "ours_sets_oneshot",
         "ssik_public_sets", "ssik_native_sets", 0.1),
    ):  # fmt: skip
        best = min(r[pub + "_us"], r[nat + "_us"])
        ratio = r[ours + "_us"] / best
        target = "<= ssik" if factor == 1.0 else "<= ssik / 10"
        rows.append(
            f"| {label} | {cell(ours)} | {cell(pub)} | {cell(nat)} | {ratio:.3g} | {target} | "
            f"{'yes' if ratio <= factor else '**no**'} |"
        )
    return "\n".join(
        [
            f"| Per call ({r['peer_poses']} poses; sets: {r['peer_set_poses']} poses x 8 "
            "branches) | ours | ssik public API | ssik native | ours / best ssik | target | met |",
            "|---|---|---|---|---|---|---|",
            *rows,
            f"| also: batch through `robot.ik(T, grid, gc)` (one-shot), per Ψ | "
            f"{cell('ours_oneshot_batch')} | | | | | |",
            "",
            f"Same answers: every solver returns the generating joints of every pose to "
            f"{r['agree_q_max_rad']:.1e} rad (ours at our Ψ, ssik at its own swivel angle, found "
            f"by its `locate`); ssik's swivel angle equals our Ψ on "
            f"{r['same_parameterisation_poses']} of {r['peer_poses']} poses (not near a "
            f"stretched elbow), where the joints on the {r['batch_size']:,}-Ψ grid agree to "
            f"{r['agree_grid_max_rad']:.1e} rad and the in-limit sets to a Hausdorff distance of "
            f"{r['agree_sets_hausdorff_max_rad']:.1e} rad over {r['set_pairs_compared']} of "
            f"{r['set_pairs']} (pose, branch) pairs, arc counts differ on "
            f"{r['agree_sets_arc_count_differs']}, emptiness on "
            f"{r['agree_sets_empty_differs']}. ssik solver {r['ssik_solver']}, its FK equals "
            f"ours to {r['ssik_fk_max_diff']:.1e}. Ours: `robot.ik`, `robot.self_motion(T).ik`, "
            "`sm.joint_limit_intervals(gc)`, `robot.joint_limit_intervals(T, gc)`; ssik public: "
            "`arm.self_motion(T).by_label(l).q(t)` / `.in_limits()`; ssik native: "
            "`_ssik_native.SrsCharts(..., T).q(i, t)` / `.in_limits(i, lo, hi)`. Medians over "
            "interleaved repeats; target judged on wall time against the faster ssik path.",
        ]
    )


_STARTUP_CODE = """
import json, time
t0 = time.perf_counter()
import numba
t1 = time.perf_counter()
from planner.robot.self_motion import compile_kernels
t2 = time.perf_counter()
compile_kernels()
t3 = time.perf_counter()
print(json.dumps({"import_numba_s": t1 - t0, "kernels_s": t3 - t2}))
"""


def startup(repeats: int) -> dict[str, Any]:
    """One-time costs, each in a fresh process: importing numba, then compiling / loading every
    kernel (`compile_kernels`) with a warm on-disk cache (median of `repeats` processes) and with
    an empty one (a new NUMBA_CACHE_DIR: the first run after installing)."""
    import subprocess
    import sys
    import tempfile

    def once(env: dict[str, str]) -> dict[str, float]:
        proc = subprocess.run(
            [sys.executable, "-c", _STARTUP_CODE], capture_output=True, text=True, check=True,
            env=env, timeout=1800,
        )  # fmt: skip
        return json.loads(proc.stdout.strip().splitlines()[-1])  # type: ignore[no-any-return]

    env = dict(os.environ)
    with tempfile.TemporaryDirectory() as cache:
        cold = once({**env, "NUMBA_CACHE_DIR": cache})
        warm = [once({**env, "NUMBA_CACHE_DIR": cache}) for _ in range(repeats)]
    return {
        "startup_import_numba_s": float(np.median([w["import_numba_s"] for w in warm])),
        "startup_kernels_warm_s": float(np.median([w["kernels_s"] for w in warm])),
        "startup_kernels_cold_s": cold["kernels_s"],
        "startup_import_numba_cold_s": cold["import_numba_s"],
    }
