"""What following one path returns: `PathFollow` and its summary.json entries."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from planner.planning.maps.connectivity import Connectivity
from planner.planning.maps.feasibility import FeasibilityMap
from planner.planning.objectives.objective import Objective
from planner.planning.strategies.problem import Outcome
from planner.robot.ik import GC

__all__ = ["PathFollow", "furthest_json", "objective_json"]


@dataclass(frozen=True, eq=False)
class PathFollow:
    """How the path is followed: the configuration, Ψ(s) and the joint path q(s).

    Attributes:
        gc: the configuration that worked.
        psi_path: Ψ(s) found by the search (planner.planning.search.types.PsiPath).
        fmap: the feasibility map of that configuration; for a plan from the grid candidate
            (no map needed) its joint-limit map (collision None), the plot's background.
        maps: maps built for every configuration tried (empty for the grid candidate).
        tried: {gc: outcome} for each configuration considered (`problem.Outcome`: the message,
            a str, and its kind).
        s: (N,) path parameters of the joint path, 0 to 1.
        q: (N, 7) joint path [rad] from the exact IK along Ψ(s).
        stage_times: seconds per stage: "map" (the joint-limit screens, maps and sweeps,
            and the joint-limit background map), "search" (the programmes, searches and
            checks), "bottleneck" (the margin programmes alone, part of "search"; margin and
            length objectives), "limits_map" (the background map alone, part of "map"; plans
            without maps).
        components: {gc: Connectivity} for every configuration analysed.
        objective: the objective the plan was chosen by.
        objective_value: the margin of the returned Ψ(s) (worst over the joint-path samples;
            reported for the length objective too; nan for a plan of the feasible objective by
            continuation, which spends no distance query on it).
        objective_optimum: the exact grid optimum of the margin over all configurations (the
            bottleneck search; nan for the length objective).
        margin_grid: (s (K,), Ψ (N,), margin (K, N)) of the chosen configuration, for the map
            plot (None for the length objective).
    """

    gc: GC
    psi_path: Any
    fmap: FeasibilityMap
    maps: dict[GC, FeasibilityMap]
    tried: dict[GC, Outcome]
    s: NDArray[np.float64]
    q: NDArray[np.float64]
    stage_times: dict[str, float]
    components: dict[GC, Connectivity] = field(default_factory=dict)
    objective: Objective = field(default_factory=Objective)
    objective_value: float = float("nan")
    objective_optimum: float = float("nan")
    margin_grid: tuple[Any, Any, Any] | None = None

    def furthest_json(self) -> dict[str, Any]:
        """{"a,e,w": connectivity entry} for summary.json."""
        return furthest_json(self.components)


def furthest_json(components: dict[GC, Connectivity]) -> dict[str, Any]:
    """{"a,e,w": {"joined", "furthest_s", ...}} of every configuration analysed."""
    return {",".join(str(v) for v in g): c.to_json() for g, c in components.items()}


def objective_json(follow: PathFollow) -> dict[str, Any]:
    """The "objective" entry of summary.json: type, the plan's value and the grid optimum."""

    def num(x: float) -> float | None:
        return round(float(x), 6) if np.isfinite(x) else None

    return {
        "type": follow.objective.type,
        "value": num(follow.objective_value),
        "optimum": num(follow.objective_optimum),
    }
