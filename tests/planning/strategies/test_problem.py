"""PathProblem, the typed outcomes, the stage timer and the dispatcher's explicit fallback."""

from __future__ import annotations

import dataclasses
import pickle
import time

import numpy as np
import pytest

from planner.errors import InputError, NoPlanError
from planner.planning.objectives.objective import Objective
from planner.planning.paths.curves import LinePath
from planner.planning.search.types import PsiPath, SearchSettings
from planner.planning.strategies import follow
from planner.planning.strategies.problem import (
    Outcome,
    OutcomeKind,
    PathProblem,
    Refusal,
    StageTimer,
)
from planner.planning.strategies.result import PathFollow
from planner.robot.ik import GC
from planner.robot.model import Robot

A, B = GC(1, 1, 1), GC(-1, -1, -1)


def _problem(robot: Robot, kind: str = "feasible", joint_margin: float = 0.0) -> PathProblem:
    T0 = robot.fk(np.array([0.0, 0.6, 0.0, -1.2, 0.0, 0.8, 0.0]))
    T1 = T0.copy()
    T1[2, 3] += 0.05
    return PathProblem(
        robot, None, LinePath(T0, T1), SearchSettings(), gcs=(A, B),
        objective=Objective(type=kind), joint_margin=joint_margin,
    )  # fmt: skip


def test_outcome_is_the_message_with_a_kind() -> None:
    o = Outcome(OutcomeKind.SEARCH_FAILED, "search failed: x")
    assert o == "search failed: x" and isinstance(o, str) and o.kind is OutcomeKind.SEARCH_FAILED
    later = o.then(Outcome(OutcomeKind.PLANNED, "planned"))
    assert later == "search failed: x; then planned" and later.kind is OutcomeKind.PLANNED
    back = pickle.loads(pickle.dumps(later))
    assert back == later and back.kind is OutcomeKind.PLANNED
    with pytest.raises(AttributeError):
        o.kind = OutcomeKind.PLANNED  # type: ignore[misc]
    assert OutcomeKind.CONTINUATION_STOPPED.by_continuation
    assert not OutcomeKind.LIMITS_SCREEN.by_continuation


def test_stage_timer_adds_up_where_time_is_spent() -> None:
    timer = StageTimer()
    with timer("map"):
        time.sleep(0.01)
    timer.add("map", 1.0)
    timer.add_all({"search": 2.0})
    assert 1.01 <= timer["map"] < 1.5 and timer["search"] == 2.0 and timer["nothing"] == 0.0


def test_problem_applies_the_joint_margin_once(iiwa: Robot) -> None:
    p = _problem(iiwa, joint_margin=0.1)
    assert np.allclose(p.map_robot.lower, iiwa.lower + 0.1)
    assert np.allclose(p.map_robot.upper, iiwa.upper - 0.1)
    assert p.max_dpsi_ds == SearchSettings().max_dpsi_ds and p.gcs == (A, B)
    assert _problem(iiwa).map_robot is iiwa  # no margin: the robot itself
    with pytest.raises(InputError, match="joint_margin"):
        _problem(iiwa, joint_margin=-0.1)
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.joint_margin = 0.0  # type: ignore[misc]


def _follow(problem: PathProblem, tried: dict[GC, Outcome]) -> PathFollow:
    fmap = problem.background_map(A)
    return PathFollow(
        gc=A, psi_path=PsiPath(np.array([0.0, 1.0]), np.zeros(2)), fmap=fmap, maps={},
        tried=tried, s=np.array([0.0, 1.0]), q=np.zeros((2, 7)),
        stage_times={"map": 1.0, "search": 2.0},
    )  # fmt: skip


def test_feasible_falls_back_to_length_with_its_outcomes_first(
    iiwa: Robot, monkeypatch: pytest.MonkeyPatch
) -> None:
    stopped = Outcome(OutcomeKind.CONTINUATION_STOPPED, "continuation stopped at s = 0.5")
    screened = Outcome(OutcomeKind.LIMITS_SCREEN, "not tried: joint limits at s = 0.2")
    calls: list[str] = []

    def feasible(problem: PathProblem) -> Refusal:
        calls.append("feasible")
        return Refusal(NoPlanError("no"), {A: stopped, B: screened}, {"map": 0.5, "search": 1})

    def length(problem: PathProblem) -> PathFollow:
        calls.append("length")
        planned = Outcome(OutcomeKind.PLANNED, "planned")
        blocked = Outcome(OutcomeKind.BLOCKED, "blocked")
        return _follow(problem, {A: planned, B: blocked})

    monkeypatch.setitem(follow.STRATEGIES, "feasible", feasible)
    monkeypatch.setitem(follow.STRATEGIES, "length", length)
    got = follow.plan_path(_problem(iiwa))
    assert calls == ["feasible", "length"]
    assert got.tried[A] == "continuation stopped at s = 0.5; then planned"
    assert got.tried[A].kind is OutcomeKind.PLANNED
    assert got.tried[B] == "blocked"  # a limits screen is not carried over
    assert got.stage_times == {"map": 1.5, "search": 3.0}


def test_a_strategy_without_fallback_raises_its_refusal(
    iiwa: Robot, monkeypatch: pytest.MonkeyPatch
) -> None:
    error = NoPlanError("no plan: blocked", reason="blocked")
    monkeypatch.setitem(follow.STRATEGIES, "length", lambda p: Refusal(error, {}))
    with pytest.raises(NoPlanError) as info:
        follow.plan_path(_problem(iiwa, kind="length"))
    assert info.value is error
