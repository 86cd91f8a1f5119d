"""Independent checks of a planned task: Pinocchio FK, coal brute force, finite differences.

None of these use the planner's own checks: the tool pose comes from Pinocchio on the URDF
model, clearances from coal on every robot geometry against every obstacle and every
non-adjacent robot geometry pair, derivatives from finite differences of the samples.
"""

from __future__ import annotations

from typing import Any

import coal
import numpy as np
import pinocchio as pin

#: Tolerances of the brief: tool on the path, at a goal, limits (relative), clearances.
PATH_TOL_M, PATH_TOL_RAD, GOAL_TOL_M, LIMIT_RTOL, CLEAR_TOL = 1e-4, 1e-3, 1e-4, 1e-6, 1e-6


def tool_poses(robot: Any, q: np.ndarray) -> np.ndarray:
    """(N, 4, 4) world poses of the tip frame by Pinocchio's FK (placed at the robot base)."""
    model = robot.model
    data = model.createData()
    fid = model.getFrameId(robot.tip_frame)
    out = np.empty((len(q), 4, 4))
    for k, qk in enumerate(q):
        pin.framesForwardKinematics(model, data, qk)
        out[k] = robot.base @ data.oMf[fid].homogeneous
    return out


def brute_force_clearances(scene: Any, robot: Any, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(obstacle, self) minimum distances [m] per configuration, by direct coal queries; the
    obstacle distances over the robot shapes that move.

    Self pairs: every pair of robot geometries on joints more than one apart (adjacent links
    touch by design; the packaged SRDF disables exactly those).
    """
    model, gmodel = robot.model, robot.collision_model
    data, gdata = model.createData(), gmodel.createData()
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    obstacles = [(ob.geometry(), ob.coal_transform()) for ob in scene.obstacles]
    gos = list(gmodel.geometryObjects)
    pairs = [
        (i, j)
        for i in range(len(gos))
        for j in range(i + 1, len(gos))
        if abs(int(gos[i].parentJoint) - int(gos[j].parentJoint)) > 1
    ]
    base = pin.SE3(robot.base[:3, :3], robot.base[:3, 3])
    each = np.full((len(q), len(gos), len(obstacles)), np.inf)  # per shape and obstacle
    slf = np.full(len(q), np.inf)
    for k, qk in enumerate(q):
        pin.updateGeometryPlacements(model, data, gmodel, gdata, qk)
        tfs = []
        for M in gdata.oMg:
            W = base * M
            tfs.append(coal.Transform3s(W.rotation, W.translation))
        for g, (go, tf) in enumerate(zip(gos, tfs, strict=True)):
            for o, (shape, otf) in enumerate(obstacles):
                res.clear()
                each[k, g, o] = coal.distance(go.geometry, tf, shape, otf, req, res)
        for i, j in pairs:
            res.clear()
            d = coal.distance(gos[i].geometry, tfs[i], gos[j].geometry, tfs[j], req, res)
            slf[k] = min(slf[k], d)
    # a shape whose distance to every obstacle never changes (the base link on a floor) may
    # rest on an obstacle, never lie in one, and is no clearance of the motion
    still = np.all(np.ptp(each, axis=0) < 2e-6, axis=1) if len(q) > 1 else np.zeros(len(gos), bool)
    assert np.all(each[:, still] >= -1e-6), "a never-moving robot shape inside an obstacle"
    return each[:, ~still].min(axis=(1, 2), initial=np.inf), slf


def rotation_angle(R: np.ndarray) -> np.ndarray:
    """Geodesic angle [rad] of rotation matrices (..., 3, 3) from the trace."""
    c = (np.trace(R, axis1=-2, axis2=-1) - 1.0) / 2.0
    return np.arccos(np.clip(c, -1.0, 1.0))


def check_plan(scene: Any, result: Any) -> dict[str, float]:
    """Assert everything the brief requires of a planned task; return a few measured numbers.

    - starts exactly at task.start.q (when given), at rest, and ends at rest;
    - every path segment's path samples: the tool on the path (Pinocchio FK) within 1e-4 m /
      1e-3 rad, s increasing from 0 to 1;
    - every goal segment ends with the tool at its goal within 1e-4 m; every joints segment
      ends exactly at its configuration; every segment boundary at rest;
    - positions within limits, velocities and accelerations (the samples and finite
      differences of the samples) within limits; dq is the derivative of q (trapezoid rule);
    - clearance >= margin to obstacles and >= 0 between non-adjacent links (coal, every step).
    """
    from planner.planning.task.spec import GoalSegment, JointsSegment, PathSegment

    robot, traj, task = result.robot, result.trajectory, scene.task
    t, q, dq, ddq = traj.t, traj.q, traj.dq, traj.ddq
    seg = np.asarray(result.segment)
    assert seg.shape == t.shape and np.all(np.diff(seg) >= 0)
    assert np.all(np.diff(t) > 0)
    if task.start is not None:
        np.testing.assert_array_equal(q[0], task.start)
    assert np.max(np.abs(dq[0])) <= 1e-9 and np.max(np.abs(dq[-1])) <= 1e-9
    # limits: samples
    vel = robot.velocity_limits * scene.limits.velocity_scale
    acc = np.asarray(scene.limits.acceleration)
    assert np.all(q >= robot.lower - 1e-9) and np.all(q <= robot.upper + 1e-9)
    assert np.all(np.abs(dq) <= vel * (1 + LIMIT_RTOL))
    assert np.all(np.abs(ddq) <= acc * (1 + LIMIT_RTOL))
    # finite differences: mean velocity / acceleration over each step within the limits, and
    # dq consistent with q (trapezoid rule, error bounded by the acceleration limit)
    h = np.diff(t)[:, None]
    dq_fd = np.diff(q, axis=0) / h
    ddq_fd = np.diff(dq, axis=0) / h
    assert np.all(np.abs(dq_fd) <= vel * (1 + LIMIT_RTOL))
    assert np.all(np.abs(ddq_fd) <= acc * (1 + LIMIT_RTOL))
    trap = 0.5 * (dq[1:] + dq[:-1])
    assert np.all(np.abs(dq_fd - trap) <= acc * h + 1e-9)
    # segments
    segs = task.segment_list()
    assert len(result.segment_names) == len(segs)
    path_err = [0.0, 0.0]
    for k, spec in enumerate(segs):
        idx = np.flatnonzero(seg == k)
        if idx.size == 0:
            continue
        end = int(idx[-1])
        assert np.max(np.abs(dq[end])) <= 1e-9, f"segment {k} does not end at rest"
        if isinstance(spec, JointsSegment):
            np.testing.assert_array_equal(q[end], spec.joints)
        elif isinstance(spec, GoalSegment):
            F = tool_poses(robot, q[end : end + 1])[0]
            assert np.linalg.norm(F[:3, 3] - spec.goal[:3, 3]) <= GOAL_TOL_M
        elif isinstance(spec, PathSegment):
            path = spec.path.build()
            on = [i for i in idx if result.task.pieces[result.task.piece[i]].kind == "path"]
            on = np.array(on)
            assert on.size > 1 and on[-1] == end
            # the path part starts where the previous sample ended (at rest) and runs 0 -> 1
            first = on[0] - 1 if on[0] > 0 else on[0]
            s = np.concatenate([[0.0], traj.s[on]]) if first != on[0] else traj.s[on]
            qq = q[np.concatenate([[first], on])] if first != on[0] else q[on]
            assert s[0] == 0.0 and s[-1] == 1.0 and np.all(np.diff(s) > 0)
            F = tool_poses(robot, qq)
            P = path.pose(s)
            pe = np.linalg.norm(F[:, :3, 3] - P[:, :3, 3], axis=1)
            re = rotation_angle(np.swapaxes(P[:, :3, :3], -1, -2) @ F[:, :3, :3])
            assert np.max(pe) <= PATH_TOL_M and np.max(re) <= PATH_TOL_RAD
            path_err = [max(path_err[0], float(np.max(pe))), max(path_err[1], float(np.max(re)))]
    out = {"path_error_m": path_err[0], "path_error_rad": path_err[1]}
    obs, slf = brute_force_clearances(scene, robot, q)
    assert np.min(obs) >= scene.robot.margin - CLEAR_TOL
    assert np.min(slf) >= -CLEAR_TOL
    assert abs(result.min_clearance_m - float(np.min(obs))) <= 1e-6
    out["min_clearance_m"] = float(np.min(obs))
    out["min_self_m"] = float(np.min(slf))
    return out
