"""The placement workers: the scene sent once per worker, one base planned per item."""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

import numpy as np

from planner.app.placement.rank import with_base
from planner.errors import InternalError, NoPlanError, PlannerError

if TYPE_CHECKING:
    from planner.app.scene import Scene

_SCENE: list[Any] = []


def dump_scene(scene: Scene) -> bytes:
    """The scene pickled for the workers (a path is sent as its type and parameters: a
    `PathSpec` holds a read-only mapping, which pickle refuses)."""
    import copyreg
    import io
    import pickle

    from planner.planning.paths.spec import PathSpec

    def reduce_path(spec: PathSpec) -> tuple[Any, ...]:
        return PathSpec, (spec.type, dict(spec.params))

    buf = io.BytesIO()
    pickler = pickle.Pickler(buf, protocol=pickle.HIGHEST_PROTOCOL)
    pickler.dispatch_table = {**copyreg.dispatch_table, PathSpec: reduce_path}
    pickler.dump(scene)
    return buf.getvalue()


def init_placement_worker(scene: bytes) -> None:
    """Worker initialiser: the heavy imports once (`batch_jobs.init_worker`), the scene kept.

    Args:
        scene: the scene as `dump_scene` gives it.
    """
    import pickle

    from planner.app.batch.jobs import init_worker

    init_worker()
    _SCENE[:] = [pickle.loads(scene)]


def evaluate_base(item: tuple[int, tuple[float, ...]]) -> dict[str, Any]:
    """Plan the worker's scene from one base; its exact margin optimum, or why there is none.

    Args:
        item: (index, the 16 entries of the (4, 4) base pose in the world frame, row-major).

    Returns:
        ``{"index", "value" (float or None), "reason" (str), "time_s"}``.
    """
    from planner.app.pipeline import plan_scene

    index, flat = item
    if not _SCENE:
        raise PlannerError("evaluate_base: the worker was not initialised with a scene")
    scene = with_base(_SCENE[0], np.asarray(flat, dtype=float).reshape(4, 4))
    t0 = time.perf_counter()
    value: float | None = None
    reason = ""
    try:
        result = plan_scene(scene, plots=False, view=False, bag=False)
        opt = result.objective.get("optimum")
        if opt is None:
            reason = "the margin optimum is not finite"
        else:
            value = float(opt)
    except NoPlanError as exc:
        reason = _first(exc)
    except InternalError:  # a bug (a failed final check): the candidate is "failed", not "no plan"
        raise
    except PlannerError as exc:  # the base inside an obstacle, a start in collision, ...
        reason = _first(exc)
    return {"index": index, "value": value, "reason": reason,
            "time_s": time.perf_counter() - t0}  # fmt: skip


def _first(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__
