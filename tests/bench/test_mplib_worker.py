"""The mplib peer for real: its venv, the JSON exchange with the worker, the benchmark's rows.

The venv is made once (``bench.mplib_venv.ensure_venv``: ``pip install mplib`` into
``~/.cache/planner-bench/mplib-venv``, about 2 minutes on a fresh machine; .ci/run makes it
before the tests) and reused by later runs. mplib's answers are judged by the project's own
checks (`bench.mplib_runners`, `bench.metrics.measure`), the oracle of these tests.
"""

from __future__ import annotations

import ast
import csv
import functools
import importlib.util
import sys
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest
from bench.counting import CountingCollision
from bench.metrics import measure
from bench.mplib_peer import WORKER, MplibPeer, PeerError
from bench.mplib_runners import (
    SCREW,
    reach_outcome,
    scene_request,
    screw_goals,
    screw_outcome,
    screw_start,
)
from bench.mplib_venv import ensure_venv
from bench.runners import TaskContext, task_context
from bench.suite import load_suite
from bench_scenes import REPO

SUITE = REPO / "configs" / "benchmarks" / "default.yaml"

#: What the worker may import: the standard library, numpy and mplib, never the project.
ALLOWED = {"__future__", "json", "os", "sys", "time", "typing", "platform", "importlib"}
ALLOWED |= {"collections", "json_lines_server"}  # the sibling server loop: stdlib only
ALLOWED |= {"numpy", "mplib"}


def test_worker_imports_no_project_code() -> None:
    names = set()
    for path in (WORKER, WORKER.with_name("json_lines_server.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.module:
                names.add(node.module.split(".")[0])
    assert names and names <= ALLOWED, names - ALLOWED


@pytest.fixture(scope="module")
def python() -> Path:
    return ensure_venv()  # made once, kept in the user's cache


@pytest.fixture(scope="module")
def worker(python: Path) -> Iterator[MplibPeer]:
    p = MplibPeer(python)
    yield p
    p.close()


@functools.cache
def _ctx(name: str) -> TaskContext:
    ctx = task_context(next(t for t in load_suite(SUITE).tasks if t.name == name))
    return replace(ctx, collision=CountingCollision(ctx.collision))


def _scene(worker: MplibPeer, name: str) -> TaskContext:
    ctx = _ctx(name)
    if name not in worker.scenes:
        worker.request("scene", **scene_request(ctx))
        worker.scenes.add(name)
    return ctx


def test_hello_versions_and_errors_keep_the_worker(worker: MplibPeer) -> None:
    v = worker.versions
    assert v["mplib"] == "0.2.1" and int(v["numpy"].split(".")[0]) < 2  # its own numpy
    with pytest.raises(PeerError, match="unknown op 'nope'"):
        worker.request("nope")
    with pytest.raises(PeerError, match="plan_pose: KeyError"):
        worker.request("plan_pose", key="no such scene")
    assert worker.request("hello")["mplib"] == "0.2.1"  # still serving


def test_plan_pose_exchange_is_checked_and_reproducible(worker: MplibPeer) -> None:
    ctx = _scene(worker, "tabletop_reach")
    req = dict(
        key="tabletop_reach",
        q_start=ctx.q_start.tolist(),
        goal=ctx.goal.tolist(),
        seed=3,
        time_limit=2.0,
        rrt_range=0.5,
    )
    a = worker.request("plan_pose", **req)
    assert a["success"] and a["status"] == "Success", a["status"]
    assert a["ik_solves"] == 20 and a["collision_checks"] >= 2 and a["time_s"] > 0
    out = reach_outcome(ctx, a)
    assert out.success, out.reason
    measure(ctx, out)  # limits, true-margin clearance, the goal pose
    assert out.success, out.reason
    b = worker.request("plan_pose", **req)
    assert np.array_equal(np.asarray(a["path"]), np.asarray(b["path"]))  # seeded


def test_plan_screw_exchange_is_checked(worker: MplibPeer) -> None:
    ctx = _scene(worker, "fig27_line")
    q0, why = screw_start(ctx)
    assert q0 is not None, why
    goals = screw_goals(ctx.path)
    a = worker.request(
        "plan_screw",
        key="fig27_line",
        q_start=q0.tolist(),
        goals=[T.tolist() for T in ctx.path.pose(goals[1:])],
        seed=0,
        qpos_step=SCREW.qpos_step,
    )
    assert a["success"] and a["reached"] == len(goals) - 1
    assert sum(a["segments"]) == len(a["path"]) - 1
    out = screw_outcome(ctx, a, q0, goals)
    assert out.success, out.reason
    measure(ctx, out)
    assert out.success, out.reason
    # the same answer, judged against a tolerance it does not meet, is rejected
    strict = replace(SCREW, tol_m=1e-5)
    assert "off the path" in screw_outcome(ctx, a, q0, goals, strict).reason


def test_mplib_plans_among_the_grown_obstacles(worker: MplibPeer) -> None:
    """A configuration clear of the obstacles (coal) but inside the margin collides in mplib."""
    ctx = _scene(worker, "tabletop_reach")
    margin = ctx.collision.margin
    rng = np.random.default_rng(1)
    q = rng.uniform(ctx.robot.lower, ctx.robot.upper, size=(2000, 7))
    c = ctx.collision.clearance_q(q)
    near = np.flatnonzero(
        (c.obstacle_distance > 0.2 * margin) & (c.obstacle_distance < 0.8 * margin)
    )
    assert near.size >= 3
    for k in near[:3]:
        pairs = worker.request("collisions", key="tabletop_reach", q=q[k].tolist())["pairs"]
        names = {o.name for o in ctx.scene.obstacles}
        assert any(any(n in str(obj) for n in names) for _, obj in pairs), pairs


def _load_bench_compare() -> ModuleType:
    spec = importlib.util.spec_from_file_location(
        "bench_compare_mplib", REPO / "scripts" / "bench_compare.py"
    )
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules["bench_compare_mplib"] = mod
    spec.loader.exec_module(mod)
    return mod


def test_quick_runs_mplib_on_one_reach_and_one_line_task(
    python: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bc = _load_bench_compare()
    argv = ["--quick", "--methods", "mplib,mplib-screw", "--no-plots", "--no-progress"]
    assert bc.main([*argv, "--mplib-venv", str(python.parent.parent), "--out", str(tmp_path)]) == 0
    rows = list(csv.DictReader((tmp_path / "results.csv").open()))
    got = sorted((r["task"], r["method"], r["kind"]) for r in rows)
    assert got == [("fig27_line", "mplib-screw", "path"), ("tabletop_reach", "mplib", "reach")]
    for r in rows:
        assert r["success"] == "true", r["reason"]
        assert float(r["min_clearance_mm"]) >= 0.0 and float(r["duration_s"]) > 0
    md = (tmp_path / "results.md").read_text()
    assert "| tabletop_reach | mplib | 1/1 |" in md and "| fig27_line | mplib-screw | 1/1 |" in md
    assert "bench_compare:" not in capsys.readouterr().err


def test_peers_none_skips_mplib_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bc = _load_bench_compare()
    argv = ["--quick", "--tasks", "fig27_line", "--methods", "greedy,mplib-screw", "--no-plots"]
    assert bc.main([*argv, "--peers", "none", "--no-progress", "--out", str(tmp_path)]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "mplib peer skipped (--peers none): its 1 runs (mplib-screw, mplib) are not in the results"
    ]
    rows = list(csv.DictReader((tmp_path / "results.csv").open()))
    assert [r["method"] for r in rows] == ["greedy"]
    assert bc.main([*argv, "--peers", "bogus", "--out", str(tmp_path)]) == 2
    assert "--peers: unknown peer 'bogus'" in capsys.readouterr().err
