"""ssik (PyPI ``ssik``, C++ self-motion charts) as the IK peer of `scripts/bench_ik.py`.

The peer arm is built from the robot's own Pinocchio model (joint placements, axes in their own
frames, the tip frame, the URDF limits) with ``Manipulator.from_transforms``, so that its FK is
the robot's FK and both solve the same poses; `SsikPeer.check` verifies it. ssik's branch labels
are mapped onto our GC by solving one generic pose both ways.

Two ways of calling ssik are measured, both in the same process as ours:

* ``public``: the documented API, ``arm.self_motion(T)`` -> ``by_label(label)`` -> ``q(t)`` /
  ``in_limits()`` (Python wrappers around the C++ extension);
* ``native``: the C++ objects those wrappers call, ``_ssik_native.SrsCharts(..., T)`` ->
  ``q(i, t)`` / ``in_limits(i, lo, hi)``, without the Python layer: ssik's fastest path.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from planner.robot.ik import GC
from planner.robot.model import Robot
from planner.robot.polish import URDFChain


def _chain(robot: Robot) -> URDFChain:
    import pinocchio as pin

    if robot.chain is not None:
        return robot.chain
    model = robot.model
    data = model.createData()
    pin.forwardKinematics(model, data, np.zeros(model.nq))
    axes_root = []
    for j in range(1, 8):
        motion = model.joints[j].shortname()
        axis = {"JointModelRX": 0, "JointModelRY": 1, "JointModelRZ": 2}.get(motion)
        if axis is None:
            raise RuntimeError(f"ssik peer: joint {j} is {motion}, expected RX / RY / RZ")
        axes_root.append(data.oMi[j].rotation[:, axis])
    return URDFChain.from_model(model, robot._tip_id, np.array(axes_root))


class SsikPeer:
    """ssik's SRS solver on the same chain as `robot` (tip poses in the URDF root frame)."""

    def __init__(self, robot: Robot) -> None:
        import ssik
        from ssik._native import _srs_native_args
        from ssik.chart import _SRS_ARG_KEYS, _native_ext

        import planner.robot.kernels_ik  # noqa: F401  (ours warm too: compile outside timing)

        if not np.array_equal(robot.base, np.eye(4)):
            raise RuntimeError("ssik peer: the robot must sit at the world origin")
        ch = _chain(robot)
        frames = np.concatenate([ch.placements, ch.tip[None]], axis=0)
        limits = np.stack([robot.lower, robot.upper], axis=1)
        self.robot = robot
        self.arm = ssik.Manipulator.from_transforms(frames, ch.axes, limits=limits)
        self.arm.prepare()
        self.version = ssik.__version__ if hasattr(ssik, "__version__") else "?"
        self.solver = self.arm.solver_name
        self.ext = _native_ext()
        if self.ext is None:
            raise RuntimeError("ssik peer: the C++ extension is not available")
        args = _srs_native_args(self.arm.kinbody)
        if args is None:
            raise RuntimeError("ssik peer: ssik does not classify the chain as SRS")
        self.native_args = [args[k] for k in _SRS_ARG_KEYS]
        self.lo = np.ascontiguousarray(robot.lower, dtype=float)
        self.hi = np.ascontiguousarray(robot.upper, dtype=float)
        self.labels = self._map_labels()

    def check(self, qs: np.ndarray) -> float:
        """Largest |FK_ssik(q) - FK_ours(q)| over joint vectors qs (N, 7)."""
        return max(float(np.abs(self.arm.fk(q) - self.robot.fk(q)).max()) for q in qs)

    def _map_labels(self) -> dict[GC, tuple[int, ...]]:
        """Our GC -> ssik's chart label, matched by the joints at one generic pose and Ψ."""
        q = np.array([0.4, 0.7, -0.5, -1.1, 0.6, 0.9, -0.3])
        T = self.robot.fk(q)
        sm_ours = self.robot.self_motion(T)
        sm_ssik = self.arm.self_motion(T)
        psi = 0.37
        out: dict[GC, tuple[int, ...]] = {}
        for gc in GC.all():
            want = sm_ours.ik(psi, gc)
            for chart in sm_ssik.charts:
                if wrapped_diff(chart.q(psi), want) < 1e-9:
                    out[gc] = tuple(chart.label)
        if len(set(out.values())) != 8:
            raise RuntimeError(f"ssik peer: branch labels do not map one to one: {out}")
        return out

    def native_index(self, nat: Any, gc: GC) -> int:
        """Index of our GC's chart in a native SrsCharts object."""
        labels = [tuple(int(v) for v in row) for row in np.asarray(nat.labels)]
        return labels.index(self.labels[gc])

    # ---- the calls that are timed ---------------------------------------------------------
    def native_charts(self, T: np.ndarray) -> Any:
        return self.ext.SrsCharts(*self.native_args, np.ascontiguousarray(T))

    def public_chart(self, T: np.ndarray, gc: GC) -> Any:
        return self.arm.self_motion(T).by_label(self.labels[gc])

    def native_in_limits(self, nat: Any, i: int) -> Any:
        return nat.in_limits(i, self.lo, self.hi)


def wrapped_diff(a: np.ndarray, b: np.ndarray) -> float:
    """Largest |a - b| [rad] modulo 2 pi (NaN counts as infinite)."""
    d = np.abs(np.asarray(a, dtype=float) - np.asarray(b, dtype=float))
    d = np.minimum(d, 2.0 * np.pi - d)
    return float(np.inf) if np.isnan(d).any() else float(d.max(initial=0.0))
