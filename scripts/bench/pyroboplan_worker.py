"""The pyroboplan side of the benchmark: a JSON-lines server run by the pyroboplan venv's Python.

pyroboplan (a Python motion-planning library on Pinocchio and coal: numerical differential IK,
RRT / RRT-Connect, a Cartesian planner) pins its own Pinocchio, toppra and matplotlib, so it
gets a venv of its own as mplib does. The benchmark (``bench.pyroboplan_peer``) starts this file
with the venv's interpreter and exchanges one JSON object per line: a request on stdin, its
answer on the protocol stream (the original stdout; everything pyroboplan prints goes to
stderr). This file imports only the standard library, numpy, pinocchio, coal, pyroboplan and its
sibling ``json_lines_server`` (the server loop): never ``planner`` or ``bench``.

Requests (``op``) and answers:

``hello``
    imports pyroboplan -> ``{ok, pyroboplan, pinocchio, numpy, python}`` (the versions).
``scene``: ``key, urdf, srdf, tip, base (4x4), shapes``
    builds the Pinocchio model and its collision model: the URDF's collision geometry, the
    self-collision pairs the SRDF leaves enabled, and ``shapes`` (the obstacles already grown
    by the margin by the project: ``box`` size, ``sphere`` / ``cylinder`` / ``capsule`` radius
    and length, ``convex`` / ``mesh`` vertices and faces; each with a 4x4 world ``pose``)
    paired with every robot geometry -> ``{ok, geometries, pairs}``.
``plan_reach``: ``key, q_start, goal (4x4 world), seed, time_limit, max_step, max_connection,
ik_retries, ik_tol ([m, rad])``
    ``DifferentialIk.solve`` for the goal pose from the start (collision-checked, random
    restarts), then ``RRTPlanner.plan`` with RRT-Connect (bidirectional, fast return): no
    shortcutting (pyroboplan's ``shortcut_path`` joins waypoints without checking the segment)
    -> ``{ok, success, status, time_s, ik_time_s, path}``.
``plan_cartesian``: ``key, q_start, poses (list of 4x4 world), seed, dt, max_linear_velocity,
max_angular_velocity, ik_tol``
    ``CartesianPlanner`` through the poses (linear position / slerp rotation between them,
    constant velocity) and ``generate(q_start, dt)``: one differential-IK solve per sample
    from the previous sample, collision-checked, no restarts -> ``{ok, success, status,
    time_s, path, segment}`` (``segment[k]``: the index of the pose segment sample k lies on,
    -1 for the start).
``quit``
    -> ``{ok, bye}``, then the server exits.

``time_s`` is the wall-clock time of the pyroboplan calls alone. A request that fails is
answered ``{ok: false, error}``; the server goes on.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from json_lines_server import run  # this folder: the script's own (see its docstring)

_SCENES: dict[str, dict[str, Any]] = {}


def _geometry(coal: Any, shape: dict[str, Any]) -> Any:
    t = shape["type"]
    if t == "box":
        return coal.Box(*[float(v) for v in shape["size"]])
    if t == "sphere":
        return coal.Sphere(float(shape["radius"]))
    if t == "cylinder":
        return coal.Cylinder(float(shape["radius"]), float(shape["length"]))
    if t == "capsule":
        return coal.Capsule(float(shape["radius"]), float(shape["length"]))
    if t in ("convex", "mesh"):
        model = coal.BVHModelOBBRSS()
        model.beginModel(len(shape["faces"]), len(shape["vertices"]))
        model.addVertices(np.asarray(shape["vertices"], dtype=np.float64))
        model.addTriangles(np.asarray(shape["faces"], dtype=np.int64))
        model.endModel()
        if t == "convex":
            model.buildConvexRepresentation(False)
            return model.convex
        return model
    raise ValueError(f"shape type {t!r} (expected box, sphere, cylinder, capsule, convex or mesh)")


def _scene(req: dict[str, Any]) -> dict[str, Any]:
    import coal
    import pinocchio as pin

    model, collision, _ = pin.buildModelsFromUrdf(req["urdf"])
    robot_ids = list(range(len(collision.geometryObjects)))
    collision.addAllCollisionPairs()
    if req.get("srdf"):
        pin.removeCollisionPairs(model, collision, req["srdf"])
    base_inv = np.linalg.inv(np.asarray(req["base"], dtype=float))  # world -> robot root
    for i, shape in enumerate(req["shapes"]):
        placement = pin.SE3(base_inv @ np.asarray(shape["pose"], dtype=float))
        geom = pin.GeometryObject(
            f"obstacle_{i}_{shape.get('name', '')}", 0, 0, placement, _geometry(coal, shape)
        )
        gid = collision.addGeometryObject(geom)
        for rid in robot_ids:
            if collision.geometryObjects[rid].parentJoint != 0:  # the fixed base rests on them
                collision.addCollisionPair(pin.CollisionPair(rid, gid))
    _SCENES[req["key"]] = {"model": model, "collision": collision, "tip": req["tip"],
                           "base_inv": base_inv}  # fmt: skip
    return {
        "ok": True,
        "geometries": len(collision.geometryObjects),
        "pairs": len(collision.collisionPairs),
    }


def _local(scene: dict[str, Any], T: Any) -> Any:
    import pinocchio as pin

    M = scene["base_inv"] @ np.asarray(T, dtype=float)
    return pin.SE3(M[:3, :3].copy(), M[:3, 3].copy())


def _plan_reach(req: dict[str, Any]) -> dict[str, Any]:
    from pyroboplan.ik.differential_ik import DifferentialIk, DifferentialIkOptions
    from pyroboplan.planning.rrt import RRTPlanner, RRTPlannerOptions

    sc = _SCENES[req["key"]]
    model, collision = sc["model"], sc["collision"]
    seed = int(req["seed"])
    q0 = np.asarray(req["q_start"], dtype=float)
    t0 = time.perf_counter()
    ik = DifferentialIk(
        model,
        collision_model=collision,
        options=DifferentialIkOptions(
            max_retries=int(req["ik_retries"]),
            rng_seed=seed,
            max_translation_error=float(req["ik_tol"][0]),
            max_rotation_error=float(req["ik_tol"][1]),
        ),
    )
    q_goal = ik.solve(sc["tip"], _local(sc, req["goal"]), init_state=q0.copy())
    t_ik = time.perf_counter() - t0
    if q_goal is None:
        return {"ok": True, "success": False, "status": "IK found no collision-free solution",
                "time_s": t_ik, "ik_time_s": t_ik, "path": []}  # fmt: skip
    options = RRTPlannerOptions(
        max_step_size=float(req["max_step"]),
        max_connection_dist=float(req["max_connection"]),
        rrt_connect=True,
        bidirectional_rrt=True,
        max_planning_time=float(req["time_limit"]),
        rng_seed=seed,
        fast_return=True,
    )
    path = RRTPlanner(model, collision, options=options).plan(q0, np.asarray(q_goal))
    dt = time.perf_counter() - t0
    ok = bool(path)
    return {
        "ok": True,
        "success": ok,
        "status": "Success" if ok else "RRT-Connect found no path in the time limit",
        "time_s": dt,
        "ik_time_s": t_ik,
        "path": np.asarray(path).tolist() if ok else [],
    }


def _plan_cartesian(req: dict[str, Any]) -> dict[str, Any]:
    from pyroboplan.ik.differential_ik import DifferentialIk, DifferentialIkOptions
    from pyroboplan.planning.cartesian_planner import CartesianPlanner, CartesianPlannerOptions

    sc = _SCENES[req["key"]]
    model, collision = sc["model"], sc["collision"]
    q0 = np.asarray(req["q_start"], dtype=float)
    t0 = time.perf_counter()
    ik = DifferentialIk(
        model,
        collision_model=collision,
        options=DifferentialIkOptions(
            max_retries=0,
            rng_seed=int(req["seed"]),
            max_translation_error=float(req["ik_tol"][0]),
            max_rotation_error=float(req["ik_tol"][1]),
        ),
    )
    options = CartesianPlannerOptions(
        use_trapezoidal_scaling=False,
        max_linear_velocity=float(req["max_linear_velocity"]),
        max_angular_velocity=float(req["max_angular_velocity"]),
    )
    tforms = [_local(sc, T) for T in req["poses"]]
    planner = CartesianPlanner(model, sc["tip"], tforms, ik, options=options)
    ok, t_vec, q = planner.generate(q0.copy(), float(req["dt"]))
    dt = time.perf_counter() - t0
    why = "" if ok else _why_ik_failed(ik, sc["tip"], planner, q)
    ends = np.array([seg[1] for seg in planner.segments])
    segment = np.minimum(np.searchsorted(ends, t_vec, side="left"), len(ends) - 1)
    segment[0] = -1
    return {
        "ok": True,
        "success": bool(ok),
        "status": "Success" if ok else f"differential IK failed along the path{why}",
        "time_s": dt,
        "path": np.asarray(q).T.tolist() if ok else [],
        "segment": segment.tolist() if ok else [],
    }


def _why_ik_failed(ik: Any, tip: str, planner: Any, q: Any) -> str:
    """ " at sample k of n (what the solver said)": the failing solve again, verbosely."""
    import contextlib
    import io

    q = np.asarray(q)
    done = [k for k in range(1, q.shape[1]) if not np.any(q[:, k])]
    k = done[0] if done else q.shape[1] - 1
    said = io.StringIO()
    with contextlib.redirect_stdout(said):
        ik.solve(tip, planner.generated_tforms[-1], init_state=q[:, k - 1].copy(), verbose=True)
    lines = sorted({ln.strip() for ln in said.getvalue().splitlines() if ln.strip()})
    return f" at sample {k} of {q.shape[1]}" + (f" ({'; '.join(lines)[:200]})" if lines else "")


def _hello(req: dict[str, Any]) -> dict[str, Any]:
    import platform
    from importlib import metadata

    import pinocchio
    import pyroboplan.planning.rrt  # noqa: F401  (the import is the check: it fails early)

    return {
        "ok": True,
        "pyroboplan": metadata.version("pyroboplan"),
        "pinocchio": pinocchio.__version__,
        "numpy": np.__version__,
        "python": platform.python_version(),
    }


_OPS = {
    "hello": _hello,
    "scene": _scene,
    "plan_reach": _plan_reach,
    "plan_cartesian": _plan_cartesian,
}


def main() -> None:
    # The protocol keeps the original stdout; the peer's prints go to stderr.
    run(_OPS)


if __name__ == "__main__":
    main()
