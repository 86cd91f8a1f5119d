"""The mplib side of the benchmark: a JSON-lines server run by the mplib venv's Python.

mplib (SAPIEN / ManiSkill's planner: OMPL RRTConnect, FCL, Pinocchio, toppra, all C++ but the
screw loop and the timing) pins numpy < 2, so it cannot share the project's environment. The
benchmark (``bench.mplib_peer``) starts this file with the venv's interpreter and exchanges one
JSON object per line: a request on stdin, its answer on the protocol stream (the original
stdout; everything mplib prints goes to stderr). This file imports only the standard library,
numpy, mplib and its sibling ``json_lines_server`` (the server loop): never ``planner`` or
``bench``.

Requests (``op``) and answers:

``hello``
    imports mplib -> ``{ok, mplib, numpy, python}`` (the versions).
``scene``: ``key, urdf, srdf, move_group, base (4x4), shapes, vel, acc``
    builds an ``mplib.Planner`` for the robot among ``shapes`` (already inflated by the
    project: ``box`` size, ``sphere`` / ``cylinder`` / ``capsule`` radius and length, ``convex``
    vertices and faces; each with a 4x4 ``pose``) -> ``{ok}``.
``plan_pose``: ``key, q_start, goal (4x4 world), seed, time_limit, rrt_range``
    ``Planner.plan_pose`` (mplib's IK from the start and random restarts, RRTConnect, its
    simplification and its toppra) -> ``{ok, success, status, time_s, path, ik_solves,
    collision_checks}``.
``plan_screw``: ``key, q_start, goals (list of 4x4 world), seed, qpos_step``
    ``Planner.plan_screw`` to each goal in turn, each from where the previous one ended ->
    ``{ok, success, status, time_s, path, reached, segments, ik_solves, collision_checks}``
    (``reached``: goals reached; ``segments``: waypoints each call added to ``path``;
    ``blocked_by``: the link / object pairs in collision at the step that failed, if any;
    ``q_fail``: that step's configuration).
``collisions``: ``key, q``
    -> ``{ok, pairs}``: the robot links and objects mplib finds in collision at q.
``quit``
    -> ``{ok, bye}``, then the server exits.

``path`` is the geometric joint path mplib produced (the waypoints it handed its own toppra),
``time_s`` the wall-clock time of the mplib calls alone; ``ik_solves`` and
``collision_checks`` count mplib's numerical-IK attempts and the collision checks it makes from
Python (OMPL's own state checks run in C++ and are not counted). ``seed`` goes to
``mplib.set_global_seed`` (OMPL, FCL, ``std::srand``; OMPL refuses 0, so seed + 1). A request
that fails is answered ``{ok: false, error}``; the server goes on.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from json_lines_server import run  # this folder: the script's own (see its docstring)

_PLANNERS: dict[str, Any] = {}


def _pose(mplib: Any, T: Any) -> Any:
    return mplib.Pose(np.asarray(T, dtype=np.float64))


def _geometry(fcl: Any, shape: dict[str, Any]) -> Any:
    t = shape["type"]
    if t == "box":
        return fcl.Box(np.asarray(shape["size"], dtype=np.float64))
    if t == "sphere":
        return fcl.Sphere(float(shape["radius"]))
    if t == "cylinder":
        return fcl.Cylinder(float(shape["radius"]), float(shape["length"]))
    if t == "capsule":
        return fcl.Capsule(float(shape["radius"]), float(shape["length"]))
    if t == "convex":
        return fcl.Convex(
            np.asarray(shape["vertices"], dtype=np.float64),
            np.asarray(shape["faces"], dtype=np.int32),
        )
    if t == "mesh":
        model = fcl.BVHModel()
        model.begin_model()
        model.add_sub_model(
            vertices=np.asarray(shape["vertices"], dtype=np.float64),
            faces=np.asarray(shape["faces"], dtype=np.int32),
        )
        model.end_model()
        return model
    raise ValueError(f"shape type {t!r} (expected box, sphere, cylinder, capsule, convex or mesh)")


class _Counted:
    """Forwards to an mplib object and counts the calls of some of its methods."""

    def __init__(self, target: Any, counted: dict[str, str]) -> None:
        self._target = target
        self._counted = counted  # method name -> counter name
        self.counts = dict.fromkeys(counted.values(), 0)

    def __getattr__(self, name: str) -> Any:
        attr = getattr(self._target, name)
        if name not in self._counted:
            return attr
        key = self._counted[name]

        def call(*args: Any, **kwargs: Any) -> Any:
            self.counts[key] += 1
            return attr(*args, **kwargs)

        return call


def _planner_class(mplib: Any) -> Any:
    class Recording(mplib.Planner):  # type: ignore[misc, name-defined]
        """mplib's Planner, keeping the path it hands its own toppra and counting its work.

        Counted: the numerical-IK attempts (``compute_IK_CLIK``) and the collision checks made
        from Python (IK solutions, screw steps); OMPL's state checks run inside C++ and are
        not visible here.
        """

        last_path: Any = None

        def __init__(self, *args: Any, **kwargs: Any) -> None:
            super().__init__(*args, **kwargs)
            # the OMPL planner keeps the real world; Python-level calls go through counters
            self.planning_world = _Counted(
                self.planning_world,
                {"check_collision": "checks", "is_state_colliding": "checks"},
            )
            self.pinocchio_model = _Counted(self.pinocchio_model, {"compute_IK_CLIK": "ik"})

        def work(self) -> tuple[int, int]:
            return self.pinocchio_model.counts["ik"], self.planning_world.counts["checks"]

        def TOPP(self, path: Any, step: float = 0.1, verbose: bool = False) -> Any:
            self.last_path = np.array(path, dtype=float)
            return super().TOPP(path, step, verbose)

    return Recording


def _scene(req: dict[str, Any]) -> dict[str, Any]:
    import mplib
    from mplib.collision_detection import fcl

    objects = []
    for i, shape in enumerate(req["shapes"]):
        geom = _geometry(fcl, shape)
        obj = fcl.CollisionObject(geom, mplib.Pose())
        objects.append(
            fcl.FCLObject(
                f"{shape.get('name', 'obstacle')}_{i}",
                _pose(mplib, shape["pose"]),
                [obj],
                [mplib.Pose()],
            )
        )
    planner = _planner_class(mplib)(
        urdf=req["urdf"],
        srdf=req.get("srdf"),
        move_group=req["move_group"],
        joint_vel_limits=np.asarray(req["vel"], dtype=float),
        joint_acc_limits=np.asarray(req["acc"], dtype=float),
        objects=objects,
    )
    planner.set_base_pose(_pose(mplib, req["base"]))
    _PLANNERS[req["key"]] = planner
    return {"ok": True, "links": list(planner.user_link_names)}


def _plan_pose(req: dict[str, Any]) -> dict[str, Any]:
    import mplib

    planner = _PLANNERS[req["key"]]
    mplib.set_global_seed(int(req["seed"]) + 1)
    planner.last_path = None
    goal = _pose(mplib, req["goal"])
    q0 = np.asarray(req["q_start"], dtype=float)
    ik0, checks0 = planner.work()
    t0 = time.perf_counter()
    res = planner.plan_pose(
        goal,
        q0,
        planning_time=float(req["time_limit"]),
        rrt_range=float(req["rrt_range"]),
    )
    dt = time.perf_counter() - t0
    ik1, checks1 = planner.work()
    ok = res["status"] == "Success" and planner.last_path is not None
    return {
        "ok": True,
        "success": ok,
        "status": str(res["status"]),
        "time_s": dt,
        "path": planner.last_path.tolist() if ok else [],
        "ik_solves": ik1 - ik0,
        "collision_checks": checks1 - checks0,
    }


def _plan_screw(req: dict[str, Any]) -> dict[str, Any]:
    import mplib

    planner = _PLANNERS[req["key"]]
    mplib.set_global_seed(int(req["seed"]) + 1)
    q = np.asarray(req["q_start"], dtype=float)
    path = [q.copy()]
    reached = 0
    status = "Success"
    dt = 0.0
    segments = []
    blocked: list[str] = []
    q_fail: list[float] = []
    ik0, checks0 = planner.work()
    for T in req["goals"]:
        planner.last_path = None
        t0 = time.perf_counter()
        res = planner.plan_screw(_pose(mplib, T), q, qpos_step=float(req["qpos_step"]))
        dt += time.perf_counter() - t0
        if res["status"] != "Success" or planner.last_path is None:
            status = str(res["status"])
            # the world still holds the failing step's configuration: what does it hit?
            hits = planner.planning_world._target.check_collision()
            blocked = sorted({f"{c.link_name1} / {c.object_name2 or c.link_name2}" for c in hits})
            q_fail = np.asarray(planner.robot.get_qpos(), dtype=float)[:7].tolist()
            break
        seg = planner.last_path
        path.extend(seg[1:])
        segments.append(len(seg) - 1)
        q = seg[-1].copy()
        reached += 1
    ok = reached == len(req["goals"])
    ik1, checks1 = planner.work()
    return {
        "ok": True,
        "success": ok,
        "status": status,
        "time_s": dt,
        "path": np.asarray(path).tolist(),
        "reached": reached,
        "segments": segments,
        "blocked_by": blocked,
        "q_fail": q_fail,
        "ik_solves": ik1 - ik0,
        "collision_checks": checks1 - checks0,
    }


def _collisions(req: dict[str, Any]) -> dict[str, Any]:
    planner = _PLANNERS[req["key"]]
    q = np.asarray(req["q"], dtype=float)
    found = planner.check_for_self_collision(q) + planner.check_for_env_collision(q)
    return {
        "ok": True,
        "pairs": [[c.link_name1, c.object_name2 or c.link_name2] for c in found],
    }


def _hello(req: dict[str, Any]) -> dict[str, Any]:
    import platform
    from importlib import metadata

    import mplib  # noqa: F401  (the import is the check: it fails early, here, if mplib is broken)

    return {
        "ok": True,
        "mplib": metadata.version("mplib"),
        "numpy": np.__version__,
        "python": platform.python_version(),
    }


_OPS = {
    "hello": _hello,
    "scene": _scene,
    "plan_pose": _plan_pose,
    "plan_screw": _plan_screw,
    "collisions": _collisions,
}


def main() -> None:
    # The protocol keeps the original stdout; the peer's prints go to stderr.
    run(_OPS)


if __name__ == "__main__":
    main()
