"""The pyroboplan peer's side in the project: its worker's imports, its registration, and the
project's judgement of its Cartesian answers (a fake worker: the venv is 1.3 GB and is made
only by a benchmark run with ``--peers ...,pyroboplan``)."""

from __future__ import annotations

import ast
import functools
from dataclasses import replace
from typing import Any

import numpy as np
import pytest
from bench import pyroboplan_peer as pp
from bench.counting import CountingCollision
from bench.mplib_runners import screw_start
from bench.runners import RUNNERS, TaskContext, task_context
from bench.suite import PATH_METHODS, PEER_METHODS, REACH_METHODS, load_suite
from bench_scenes import REPO

SUITE = REPO / "configs" / "benchmarks" / "default.yaml"

#: What the worker may import: the standard library, numpy, pinocchio, coal and pyroboplan.
ALLOWED = {"__future__", "json", "os", "sys", "time", "typing", "platform", "importlib"}
ALLOWED |= {"collections", "json_lines_server"}  # the sibling server loop: stdlib only
ALLOWED |= {"contextlib", "io"}
ALLOWED |= {"numpy", "pinocchio", "coal", "pyroboplan"}


def test_worker_imports_no_project_code() -> None:
    names = set()
    for path in (pp.WORKER, pp.WORKER.with_name("json_lines_server.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.module:
                names.add(node.module.split(".")[0])
    assert names and names <= ALLOWED, names - ALLOWED


def test_methods_are_registered_as_a_peer() -> None:
    assert PEER_METHODS["pyroboplan"] == ("pyroboplan-cartesian", "pyroboplan-rrtconnect")
    assert "pyroboplan-cartesian" in PATH_METHODS and "pyroboplan-rrtconnect" in REACH_METHODS
    assert {"pyroboplan-cartesian", "pyroboplan-rrtconnect"} <= set(RUNNERS)
    suite = load_suite(SUITE)
    assert "pyroboplan-cartesian" in suite.path_methods
    assert "pyroboplan-rrtconnect" in suite.reach_methods


@functools.cache
def _ctx(name: str) -> TaskContext:
    suite = load_suite(SUITE)
    ctx = task_context(next(t for t in suite.tasks if t.name == name))
    return replace(ctx, collision=CountingCollision(ctx.collision))


class _FakePeer:
    def __init__(self, answer: dict[str, Any]) -> None:
        self.answer = answer
        self.requests: list[dict[str, Any]] = []

    def request(self, op: str, **fields: Any) -> dict[str, Any]:
        self.requests.append(dict(fields, op=op))
        return self.answer


def _good_answer(ctx: TaskContext) -> tuple[dict[str, Any], np.ndarray]:
    """The exact IK at every pose the runner sends, at the start's arm angle: on the path."""
    q_start, _ = screw_start(ctx)
    assert q_start is not None
    psi, gc = ctx.robot.arm_angle(q_start)
    poses = ctx.path.pose(pp.cartesian_poses_s(ctx.path))
    q = np.array([ctx.robot.ik(T, psi, gc) for T in poses])
    q[0] = q_start
    segment = np.arange(-1, len(q) - 1)
    answer = dict(ok=True, success=True, status="Success", time_s=0.01, path=q.tolist(),
                  segment=segment.tolist())  # fmt: skip
    return answer, q


@pytest.mark.parametrize("fault", [None, "off", "start", "failed", "backwards"])
def test_cartesian_answers_are_judged(monkeypatch: pytest.MonkeyPatch, fault: str | None) -> None:
    ctx = _ctx("fig27_line")
    answer, q = _good_answer(ctx)
    if fault == "off":  # one sample 1 cm beside the path
        T = ctx.robot.fk(q[5])
        T[:3, 3] += [0.01, 0.0, 0.0]
        psi, gc = ctx.robot.arm_angle(q[5])
        q[5] = ctx.robot.ik(T, psi, gc)
        answer["path"] = q.tolist()
    elif fault == "start":
        answer["path"] = (q + 0.01).tolist()
    elif fault == "failed":
        answer.update(success=False, status="differential IK failed along the path", path=[])
    elif fault == "backwards":
        answer["path"] = [q[0].tolist(), *q[3:1:-1].tolist(), *q[3:].tolist()]
        answer["segment"] = list(range(-1, len(answer["path"]) - 1))
    fake = _FakePeer(answer)
    monkeypatch.setattr(pp, "_with_scene", lambda ctx: fake)
    out = pp.run_cartesian(ctx, load_suite(SUITE), 0)
    assert fake.requests[0]["op"] == "plan_cartesian"
    if fault is None:
        assert out.success, out.reason
        assert out.traj is not None and out.traj.duration > 0
        return
    assert not out.success
    expected = {
        "off": "off the path",
        "start": "does not start at the start configuration",
        "failed": "pyroboplan: differential IK failed",
        "backwards": "off the path",  # a sample is judged on its own segment only
    }[fault]
    assert expected in out.reason, out.reason
