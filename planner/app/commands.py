"""The `planner` subcommands: what ik, intervals, plan, view and batch do with their arguments."""

from __future__ import annotations

import argparse
import json
import logging
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # numpy and the robot layer are imported by the commands that use them
    import numpy as np

    from planner.robot.ik import GC

log = logging.getLogger(__name__)

EXIT_OK, EXIT_BUG, EXIT_INPUT, EXIT_NO_SOLUTION = 0, 1, 2, 3

#: Largest |angle| [rad] accepted on the command line (beyond it, no digit of the angle is left
#: after reduction to one turn in double precision worth trusting).
_MAX_ANGLE_RAD = 1e3


def one_line(text: str) -> str:
    """The text on one line, whitespace runs as one space, anything unprintable escaped
    (terminal escape sequences, lone surrogates: the text may quote the user's input)."""
    flat = " ".join(text.split())
    if flat.isprintable():
        return flat
    return "".join(c if c.isprintable() else c.encode("unicode_escape").decode() for c in flat)


class UsageError(Exception):
    """The command line is wrong (exit 2, one line)."""


def _pose_from_args(args: argparse.Namespace) -> np.ndarray:
    import numpy as np

    from planner.core.schema import MAX_COORDINATE_M

    flag = "--matrix" if args.matrix is not None else "--pose"
    values = args.matrix if args.matrix is not None else args.pose
    if not all(math.isfinite(v) for v in values):
        raise UsageError(f"{flag}: expected finite numbers, got {' '.join(map(str, values))}")
    xyz = values[3:12:4] if args.matrix is not None else values[:3]
    if any(abs(v) > MAX_COORDINATE_M for v in xyz):
        raise UsageError(
            f"{flag}: the position must be within +-{MAX_COORDINATE_M:g} m, got {list(xyz)}"
        )
    if args.matrix is not None:
        T = np.array(args.matrix, dtype=float).reshape(4, 4)
        if not np.allclose(T[3], [0, 0, 0, 1], atol=1e-9):
            raise UsageError("--matrix: the last row must be 0 0 0 1")
        return T
    from planner.core.poses import pose_from_xyz_rpy

    x, y, z, *rpy = args.pose
    if args.degrees:
        rpy = [math.radians(v) for v in rpy]
    if any(abs(v) > _MAX_ANGLE_RAD for v in rpy):
        raise UsageError(f"--pose: angles must be within +-{_MAX_ANGLE_RAD:g} rad, got {rpy}")
    return pose_from_xyz_rpy([x, y, z], rpy)


def _gc_from_args(values: Sequence[int] | None) -> GC:
    from planner.robot.ik import GC

    if values is None:
        raise UsageError("--gc ARM ELBOW WRIST is required (or --all)")
    if any(v not in (-1, 1) for v in values):
        raise UsageError(f"--gc: expected three values of +1 or -1, got {list(values)}")
    return GC(*values)


def _robot_from_args(args: argparse.Namespace) -> Any:
    from planner.robot.model import load_robot

    xacro_args: dict[str, str] = {}
    for item in getattr(args, "xacro_arg", []):
        name, sep, value = item.partition(":=")
        if not sep or not name.strip():
            raise UsageError(f"--xacro-arg: expected NAME:=VALUE, got {item!r}")
        xacro_args[name.strip()] = value
    package_paths = []
    for d in getattr(args, "package_path", []):
        if not Path(d).is_dir():
            raise UsageError(f"--package-path: not a folder: {d}")
        package_paths.append(Path(d))
    if not args.urdf:
        if xacro_args or package_paths:
            raise UsageError("--xacro-arg/--package-path: only with --urdf")
        return load_robot(tip=args.tip) if args.tip else load_robot()
    path = Path(args.urdf)
    if not path.is_file():
        raise UsageError(f"--urdf: file not found: {path}")
    if xacro_args and path.suffix.lower() != ".xacro":
        raise UsageError(f"--xacro-arg: --urdf {path.name} is not a .xacro file")
    return load_robot(path, tip=args.tip, package_paths=package_paths, xacro_args=xacro_args)


def _fmt_q(q: np.ndarray) -> str:
    return "[" + ", ".join(f"{v: .6f}" for v in q) + "]"


def cmd_ik(args: argparse.Namespace, out: Any) -> int:
    import numpy as np

    robot = _robot_from_args(args)
    T = _pose_from_args(args)
    psi = math.radians(args.psi) if args.degrees else args.psi
    if not math.isfinite(psi):
        raise UsageError(f"--psi: expected a finite angle, got {args.psi}")
    if abs(psi) > _MAX_ANGLE_RAD:
        raise UsageError(f"--psi: expected an angle within +-{_MAX_ANGLE_RAD:g} rad, got {psi:g}")
    if args.all:
        sols = robot.ik_all(T, psi)
        if args.json:
            payload = {
                "psi": psi,
                "solutions": [
                    {
                        "gc": list(g),
                        "q": q.tolist(),
                        "within_limits": bool(robot.within_limits(q)),
                    }
                    for g, q in sols
                ],
            }
            print(json.dumps(payload), file=out)
        else:
            print(f"psi = {psi:.6f} rad; joint angles [rad]:", file=out)
            for g, q in sols:
                flag = "" if robot.within_limits(q) else "  (outside limits)"
                print(f"  gc {tuple(g)!s:>12}: {_fmt_q(q)}{flag}", file=out)
        return EXIT_OK
    gc = _gc_from_args(args.gc)
    q = robot.ik(T, psi, gc)
    ok = bool(robot.within_limits(q))
    if args.json:
        print(
            json.dumps({"q": q.tolist(), "gc": list(gc), "psi": psi, "within_limits": ok}), file=out
        )
    else:
        print(f"q [rad]  = {_fmt_q(q)}", file=out)
        print(f"q [deg]  = {_fmt_q(np.degrees(q))}", file=out)
        print(f"gc = {tuple(gc)}, psi = {psi:.6f} rad", file=out)
        if not ok:
            bad = [robot.joint_names[j] for j in np.flatnonzero(~robot.within_limits(q[:, None]))]
            print(f"note: outside the joint limits: {', '.join(bad)}", file=out)
    return EXIT_OK


def cmd_intervals(args: argparse.Namespace, out: Any, err: Any) -> int:
    T = _pose_from_args(args)
    gc = _gc_from_args(args.gc)
    collision = None
    if args.scene:
        from planner.app.pipeline import robot_for_scene
        from planner.app.scene import load_scene
        from planner.sets.collision import CollisionModel

        if args.urdf or args.tip:
            raise UsageError("--scene: the scene names the robot; drop --urdf/--tip")
        scene = load_scene(args.scene)
        robot = robot_for_scene(scene)
        collision = CollisionModel.from_scene(scene, robot)
    else:
        robot = _robot_from_args(args)
    from planner.sets.feasible import feasible_set

    per = robot.joint_limit_intervals(T, gc, per_joint=True)  # raises UnreachableError
    fs = feasible_set(robot, collision, T, gc, free_everywhere=True)
    limits, feasible = fs.limits, fs.feasible
    payload: dict[str, Any] = {
        "gc": list(gc),
        "per_joint": {str(j): s.to_list() for j, s in per.items()},
        "joint_limits": limits.to_list(),
    }
    if collision is not None:
        payload["collision_free"] = fs.free.to_list()
    payload["feasible"] = feasible.to_list()
    if args.json:
        print(json.dumps(payload), file=out)
    else:
        print(f"arm-angle sets [rad] for gc {tuple(gc)}:", file=out)
        for j, s in per.items():
            print(f"  joint {j} ({robot.joint_names[j - 1]}): {_fmt_set(s)}", file=out)
        print(f"  joint limits:   {_fmt_set(limits)}", file=out)
        if collision is not None:
            print(f"  collision-free: {_fmt_set(fs.free)}", file=out)
        print(f"  feasible:       {_fmt_set(feasible)}", file=out)
        print(f"  feasible measure: {feasible.measure():.4f} rad", file=out)
    if feasible.is_empty:
        why = str(fs.blocker) if fs.blocker is not None else "empty"
        print(f"planner: no feasible arm angle for gc {tuple(gc)}: {why}", file=err)
        return EXIT_NO_SOLUTION
    return EXIT_OK


def _fmt_set(s: Any) -> str:
    if s.is_empty:
        return "(empty)"
    return " U ".join(f"[{lo:.4f}, {hi:.4f}]" for lo, hi in s.intervals)


class _ProgressBar:
    """A one-line progress bar on a terminal (stderr)."""

    def __init__(self, stream: Any, width: int = 30) -> None:
        self.stream, self.width, self.label = stream, width, ""

    def __call__(self, label: str, fraction: float) -> None:
        n = round(self.width * min(max(fraction, 0.0), 1.0))
        bar = "#" * n + "." * (self.width - n)
        self.stream.write(f"\r{label:<24} [{bar}] {100 * fraction:5.1f}%")
        self.stream.flush()
        self.label = label

    def close(self) -> None:
        if self.label:
            self.stream.write("\r" + " " * (self.width + 36) + "\r")
            self.stream.flush()


def _seed(seed: int | None) -> int | None:
    """The --seed value, checked like a scene's planner.seed."""
    if seed is not None and not 0 <= seed <= 2**32 - 1:
        raise UsageError(f"--seed: expected an integer in [0, 4294967295], got {seed}")
    return seed


def cmd_plan(args: argparse.Namespace, out: Any, err: Any) -> int:
    from planner.app.outputs import prepare_out_dir, release_out_dir  # light: before numpy

    # --out is checked and locked first (an unwritable or busy --out is refused before any
    # planning); its old files stay until the new set replaces them (planner.app.outputs.atomic).
    seed = _seed(args.seed)
    if args.scene == "":
        raise UsageError("scene: expected a scene file, got an empty name")
    if args.out == "":
        raise UsageError("--out: expected a folder, got an empty name")
    out_dir = prepare_out_dir(Path(args.out)) if args.out is not None else None
    try:
        return _plan(args, out, err, out_dir, seed)
    finally:
        if out_dir is not None:
            release_out_dir(out_dir)


def _plan(args: argparse.Namespace, out: Any, err: Any, out_dir: Path | None, seed: Any) -> int:
    from planner.app.plan_folder import FolderOptions, plan_into_folder
    from planner.app.scene import load_scene, packaged_scene_path

    path = Path(args.scene) if args.scene is not None else packaged_scene_path("default")
    if args.scene is not None and not path.is_file():
        raise UsageError(f"scene: file not found: {path}")
    scene = load_scene(path)
    options = FolderOptions(
        plots=not args.no_plots, view=not args.no_view, seed=seed, objective=args.objective,
        bag=not args.no_bag,
    )  # fmt: skip
    show = not args.quiet and bool(getattr(err, "isatty", lambda: False)())
    bar = _ProgressBar(err) if show else None
    try:
        result = plan_into_folder(scene, out_dir, options, progress=bar)
    finally:
        if bar is not None:
            bar.close()
    summary = result.summary()
    if args.json:
        print(json.dumps(summary), file=out)
    else:
        print(result.report(verbose=args.verbose), file=out)
    return EXIT_OK


def cmd_view(args: argparse.Namespace, out: Any) -> int:
    import os
    import webbrowser

    page = Path(args.dir) / "scene.html"
    if not page.is_file():
        raise UsageError(f"view: no scene.html in {args.dir} (run `planner plan --out DIR`)")
    page = page.resolve()
    display = sys.platform in ("darwin", "win32") or any(
        os.environ.get(k) for k in ("DISPLAY", "WAYLAND_DISPLAY")
    )
    if not (display and webbrowser.open(page.as_uri())):
        print(page, file=out)  # no display (or no browser): say where the page is
    return EXIT_OK


def cmd_batch(args: argparse.Namespace, out: Any, err: Any) -> int:
    from planner.app.batch import run_batch

    if args.out == "":
        raise UsageError("--out: expected a folder, got an empty name")
    show = not args.quiet and bool(getattr(err, "isatty", lambda: False)())
    bar = _ProgressBar(err) if show else None

    def done(row: Any, n: int, total: int) -> None:
        if bar is not None:
            bar(f"{n}/{total} {row.folder}"[:24], n / total)

    try:
        result = run_batch(
            args.scenes,
            Path(args.out),
            workers=args.workers,
            ray_address=args.ray,
            seed=_seed(args.seed),
            plots=not args.no_plots,
            view=not args.no_view,
            objective=args.objective,
            debug=args.debug,
            bag=not args.no_bag,
            on_done=done,
        )
    finally:
        if bar is not None:
            bar.close()
    if args.json:
        print((Path(args.out) / "results.json").read_text().strip(), file=out)
    else:
        for r in result.rows:
            what = f"gc {r.gc}, {r.planning_time_s:.2f} s" if r.success else one_line(r.reason)
            print(f"{r.folder}: {r.status.value} ({what})", file=out)
        if args.debug:
            for r in result.rows:
                if r.traceback:
                    print(f"{r.folder}: {r.traceback.rstrip()}", file=err)
        n_ok = sum(r.success for r in result.rows)
        table = one_line(str(Path(args.out) / "results.csv"))
        print(f"{n_ok}/{len(result.rows)} planned -> {table}", file=out)
    return result.exit_code


def cmd_place(args: argparse.Namespace, out: Any, err: Any) -> int:
    """`planner place`: the base in the scene's placement region, then the plan from it."""
    if args.out == "":
        raise UsageError("--out: expected a folder, got an empty name")
    path = Path(args.scene)
    if not path.is_file():
        raise UsageError(f"scene: file not found: {path}")
    from planner.app.placement import place_base
    from planner.app.scene import load_scene

    scene = load_scene(path)
    show = not args.quiet and bool(getattr(err, "isatty", lambda: False)())
    bar = _ProgressBar(err) if show else None
    try:
        result = place_base(scene, workers=args.workers, ray_address=args.ray, progress=bar,
                            out_dir=Path(args.out), plots=not args.no_plots,
                            view=not args.no_view, bag=not args.no_bag)  # fmt: skip
    finally:
        if bar is not None:
            bar.close()
    if args.json:
        print((Path(args.out) / "placement.json").read_text().strip(), file=out)
    else:
        print(result.report(), file=out)
        if result.plan is not None:
            print(result.plan.report(), file=out)
        print(f"  placement: {Path(args.out) / 'placement.json'}", file=out)
    return EXIT_OK
