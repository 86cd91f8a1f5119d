"""The `planner` command: ik, intervals, plan, view, batch and place (docs/cli.md)."""

from __future__ import annotations

import argparse
import errno
import logging
import os
import sys
import warnings
from collections.abc import Sequence
from typing import Any, NoReturn

from planner.app.commands import (  # light: numpy & co. are imported by the commands
    EXIT_BUG,
    EXIT_INPUT,
    EXIT_NO_SOLUTION,
    EXIT_OK,
    UsageError,
    cmd_batch,
    cmd_ik,
    cmd_intervals,
    cmd_place,
    cmd_plan,
    cmd_view,
    one_line,
)
from planner.app.held_warnings import HeldWarnings
from planner.errors import InternalError, OutputError, PlannerError

log = logging.getLogger(__name__)

__all__ = [
    "EXIT_BUG",
    "EXIT_INPUT",
    "EXIT_NO_SOLUTION",
    "EXIT_OK",
    "build_parser",
    "main",
    "main_entry",
]


#: `planner plan --objective` (planner.planning.search.types.OBJECTIVE_TYPES, not imported here:
#: the CLI parses its arguments before numpy and the planning modules are loaded).
OBJECTIVE_CHOICES = ("margin", "length", "feasible")

SEED_HELP = (
    "seed of the sampling-based searches (OMPL: free motions, reaches, and paths the grid "
    "programme does not settle); a plan that needs none is the same for every seed "
    "(default: the scene's planner.seed)"
)


#: errno values of an OSError that is about the user's files or disk, not a bug (exit 2).
_FILE_ERRNOS = frozenset(
    getattr(errno, name)
    for name in ("ENOSPC", "EDQUOT", "EROFS", "EACCES", "EPERM", "ENAMETOOLONG", "EFBIG",
                 "ENOENT", "ENOTDIR", "EISDIR", "EEXIST", "ELOOP", "EIO", "EMFILE", "ENFILE")
    if hasattr(errno, name)
)  # fmt: skip


class _Parser(argparse.ArgumentParser):
    """ArgumentParser that raises instead of printing usage and exiting."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{self.prog}: {message}")


def _add_pose_args(p: argparse.ArgumentParser) -> None:
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--matrix", nargs=16, type=float, metavar="M", help="4x4 pose, row-major [m]")
    g.add_argument(
        "--pose",
        nargs=6,
        type=float,
        metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"),
        help="position [m] and fixed-axis roll-pitch-yaw, R = Rz(yaw) Ry(pitch) Rx(roll)",
    )
    p.add_argument("--degrees", action="store_true", help="--pose angles are in degrees")


def _add_robot_args(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--urdf", help="URDF or .xacro file of an SRS arm (default: the packaged iiwa14)"
    )
    p.add_argument("--tip", help="frame that follows the pose (default: last link of the chain)")
    p.add_argument(
        "--package-path",
        action="append",
        default=[],
        metavar="DIR",
        help="folder holding ROS packages, for $(find pkg) and package:// (repeatable; "
        "searched before ROS_PACKAGE_PATH)",
    )
    p.add_argument(
        "--xacro-arg",
        action="append",
        default=[],
        metavar="NAME:=VALUE",
        help="value of a <xacro:arg> of a .xacro --urdf (repeatable)",
    )


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the `planner` command."""
    ap = _Parser(prog="planner", description=__doc__)
    ap.add_argument("--debug", action="store_true", help="show tracebacks and debug logging")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)

    ik = sub.add_parser("ik", help="analytic IK at an arm angle")
    _add_pose_args(ik)
    ik.add_argument("--psi", type=float, required=True, help="arm angle [rad] (deg with --degrees)")
    which = ik.add_mutually_exclusive_group(required=True)
    which.add_argument("--gc", nargs=3, type=int, metavar=("ARM", "ELBOW", "WRIST"),
                       help="the configuration: three values of +1 or -1")  # fmt: skip
    which.add_argument("--all", action="store_true", help="all eight configurations")
    _add_robot_args(ik)
    ik.add_argument("--json", action="store_true", help="JSON on stdout")

    iv = sub.add_parser("intervals", help="feasible arm-angle sets of a pose")
    _add_pose_args(iv)
    iv.add_argument("--gc", nargs=3, type=int, required=True, metavar=("ARM", "ELBOW", "WRIST"))
    iv.add_argument("--scene", help="scene YAML: robot, obstacles and margin")
    _add_robot_args(iv)
    iv.add_argument("--json", action="store_true", help="JSON on stdout")

    pl = sub.add_parser("plan", help="plan a scene's task (default: the packaged default scene)")
    pl.add_argument("scene", nargs="?", help="scene YAML (default: the packaged default.yaml)")
    pl.add_argument("--out", help="folder for trajectory.csv, summary.json, the plots and "
                    "the 3-D view (without --out nothing is written)")  # fmt: skip
    pl.add_argument("--json", action="store_true", help="JSON summary on stdout")
    pl.add_argument("--seed", type=int, help=SEED_HELP)
    pl.add_argument("--objective", choices=OBJECTIVE_CHOICES,
                    help="what Ψ(s) optimises (default: the scene's planner.objective.type); "
                    "feasible: the first feasible path, fastest")  # fmt: skip
    pl.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    pl.add_argument("--quiet", action="store_true", help="no progress on stderr")
    pl.add_argument("--no-view", action="store_true", help="skip the 3-D view (scene.html)")
    pl.add_argument("--no-bag", action="store_true",
                    help="skip the ROS 2 bag (trajectory_bag/) and trajectory.yaml")  # fmt: skip
    pl.add_argument("--verbose", action="store_true",
                    help="also say why each other configuration was not planned")  # fmt: skip

    vw = sub.add_parser("view", help="open DIR/scene.html (from `plan --out DIR`) in a browser")
    vw.add_argument("dir", help="output folder of `planner plan --out`")

    ba = sub.add_parser("batch", help="plan many scenes in parallel (local processes or Ray)")
    ba.add_argument("scenes", nargs="+", metavar="SCENE.yaml", help="scene files")
    ba.add_argument("--out", required=True, help="folder: one subfolder per scene, results.csv")
    ba.add_argument("--workers", type=int, help="local worker processes (default: CPU count)")
    ba.add_argument("--ray", metavar="ADDRESS", help="run on Ray: auto, ray://HOST:PORT, HOST:PORT")
    ba.add_argument("--seed", type=int, help=SEED_HELP + ", for every scene")
    ba.add_argument("--objective", choices=OBJECTIVE_CHOICES,
                    help="what Ψ(s) optimises in every scene (default: each scene's "
                    "planner.objective.type)")  # fmt: skip
    ba.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    ba.add_argument("--no-view", action="store_true", help="skip the 3-D views (scene.html)")
    ba.add_argument("--no-bag", action="store_true",
                    help="skip the ROS 2 bags (trajectory_bag/) and trajectory.yaml")  # fmt: skip
    ba.add_argument("--json", action="store_true", help="results.json's content on stdout")
    ba.add_argument("--quiet", action="store_true", help="no progress on stderr")

    pc = sub.add_parser("place", help="find the base pose in the scene's placement region "
                        "that maximises the exact margin optimum, and plan from it")  # fmt: skip
    pc.add_argument("scene", help="scene YAML with a placement key (docs/placement.md)")
    pc.add_argument("--out", required=True, help="folder: placement.json, placement.png, "
                    "scene.yaml and the plan's outputs")  # fmt: skip
    where = pc.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, help="local worker processes (default: CPU count)")
    where.add_argument("--ray", metavar="ADDRESS",
                       help="evaluate on Ray: auto, ray://HOST:PORT, HOST:PORT")  # fmt: skip
    pc.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    pc.add_argument("--no-view", action="store_true", help="skip the 3-D view (scene.html)")
    pc.add_argument("--no-bag", action="store_true",
                    help="skip the ROS 2 bag (trajectory_bag/) and trajectory.yaml")  # fmt: skip
    pc.add_argument("--json", action="store_true", help="placement.json's content on stdout")
    pc.add_argument("--quiet", action="store_true", help="no progress on stderr")
    return ap


def main(argv: Sequence[str] | None = None, *, out: Any = None, err: Any = None) -> int:
    """Run the command; return the exit code (0 ok, 2 bad input, 3 no solution, 1 bug).

    Every refusal is exactly one line on ``err``; warnings (logging and Python warnings, numpy's
    floating-point ones included) are held back and printed, one line each, only when the
    command succeeds. ``--debug`` streams everything and re-raises errors with the traceback.
    """
    out = _Stdout(sys.stdout) if out is None else out
    err = sys.stderr if err is None else err
    if err is None:  # stderr closed (`2>&-`): the refusals have nowhere to go
        err = open(os.devnull, "w")  # noqa: SIM115 (the process's lifetime)
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    root = logging.getLogger()
    held = HeldWarnings()
    stream: logging.Handler = logging.StreamHandler(err)
    stream.setFormatter(logging.Formatter("%(levelname)s %(name)s: %(message)s"))
    handler = stream if debug else held
    root.addHandler(handler)
    old_level = root.level
    root.setLevel(logging.DEBUG if debug else logging.WARNING)
    logging.captureWarnings(True)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("default")
            # other packages' deprecations (matplotlib calling pyparsing's old names) are
            # their business, not the user's: only the planner's own are shown
            warnings.filterwarnings("ignore", category=DeprecationWarning)
            warnings.filterwarnings("ignore", category=PendingDeprecationWarning)
            warnings.filterwarnings("default", category=DeprecationWarning, module="planner")
            code = _run(argv, out, err, debug)
        if code == EXIT_OK:
            for line in held.lines:
                print(line, file=err)
        return code
    finally:
        logging.captureWarnings(False)
        root.removeHandler(handler)
        root.setLevel(old_level)


class _Stdout:
    """The process's stdout for the commands: closed (``>&-``) reads as a stream that drops
    what is written; a write or flush that fails (``>/dev/full``) is an `OutputError` naming
    stdout (exit 2, one line). A reader that went away stays a BrokenPipeError."""

    def __init__(self, stream: Any) -> None:
        self.stream = stream

    def write(self, text: str) -> int:
        if self.stream is None:
            return len(text)
        try:
            return int(self.stream.write(text))
        except BrokenPipeError:
            raise
        except OSError as exc:
            raise OutputError(f"stdout: cannot write: {exc.strerror or exc}") from None

    def flush(self) -> None:
        if self.stream is None:
            return
        try:
            self.stream.flush()
        except BrokenPipeError:
            raise
        except OSError as exc:
            raise OutputError(f"stdout: cannot write: {exc.strerror or exc}") from None

    def isatty(self) -> bool:
        return bool(self.stream is not None and self.stream.isatty())


def _run(argv: list[str], out: Any, err: Any, debug: bool) -> int:
    try:
        code = _command(argv, out, err)
        if hasattr(out, "flush"):
            out.flush()  # here: a full disk under stdout is a refusal, not a shutdown error
        return code
    except UsageError as exc:
        msg = one_line(f"planner: error: {exc}".replace("planner: error: planner", "planner"))
        print(msg, file=err)
        return EXIT_INPUT
    except InternalError as exc:
        if debug:
            raise
        print(
            f"planner: internal error (a bug, please report it): {one_line(str(exc))}; "
            "rerun with --debug for the traceback",
            file=err,
        )
        return EXIT_BUG
    except PlannerError as exc:
        if debug:
            raise
        first = str(exc).splitlines()[0] if str(exc).strip() else type(exc).__name__
        print(f"planner: error: {one_line(first)}", file=err)
        return exc.exit_code
    except SystemExit as exc:  # --help
        return int(exc.code or 0) if not isinstance(exc.code, str) else EXIT_INPUT
    except BrokenPipeError:  # the reader went away (e.g. `| head`): not an error of ours
        return EXIT_OK
    except KeyboardInterrupt:  # in-process use; the console entry ends the process itself
        print("planner: interrupted", file=err)
        return 130
    except RecursionError:  # input nested beyond what a parser or validator can walk
        if debug:
            raise
        print("planner: error: input nested too deeply to be read", file=err)
        return EXIT_INPUT
    except OSError as exc:  # the system refused a file (a full disk, permissions, a name)
        if debug:
            raise
        if exc.errno not in _FILE_ERRNOS:
            return _bug(exc, err)
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"planner: error: {one_line(where + (exc.strerror or str(exc)))}", file=err)
        return EXIT_INPUT
    except MemoryError:
        if debug:
            raise
        print("planner: error: out of memory (input too large?)", file=err)
        return EXIT_INPUT
    except Exception as exc:  # a bug: one line, exit 1 (--debug shows the traceback)
        if debug:
            raise
        return _bug(exc, err)


def _command(argv: list[str], out: Any, err: Any) -> int:
    args = build_parser().parse_args(argv)
    if args.command == "plan":
        return cmd_plan(args, out, err)
    if args.command == "intervals":
        return cmd_intervals(args, out, err)
    if args.command == "batch":
        return cmd_batch(args, out, err)
    if args.command == "place":
        return cmd_place(args, out, err)
    cmd = {"ik": cmd_ik, "view": cmd_view}[args.command]
    return int(cmd(args, out))


def _bug(exc: BaseException, err: Any) -> int:
    print(
        f"planner: internal error (a bug, please report it): {type(exc).__name__}: "
        f"{one_line(str(exc))[:300]}; rerun with --debug for the traceback",
        file=err,
    )
    return EXIT_BUG


def main_entry() -> None:
    """Console-script entry point (`planner._entry` installs the signal handler before it is
    imported): run the command, flush, end the process with its exit code.

    Native libraries' writes to stderr are held back and dropped on a refusal
    (`planner.app.native_stderr`), so that a refusal is exactly one line.
    """
    from planner.app.interrupts import install

    install()
    if "--debug" in sys.argv[1:]:
        code = main()
    else:
        from planner.app.native_stderr import hold_native_stderr

        with hold_native_stderr() as keep:  # C++ libraries' own prints: see that module
            code = main()
            keep[0] = code == EXIT_OK
    for stream in (sys.stdout, sys.stderr):
        try:
            if stream is not None:
                stream.flush()
        except (OSError, ValueError):  # the reader went away, a full disk (reported): quiet
            pass
    # No interpreter shutdown: it restores the default signal handlers first (a Ctrl-C in
    # its ~0.5 s of C++ destructors would be lost or kill without the line), then runs the
    # destructors of OMPL, coal and Pinocchio objects. The outputs are committed already.
    os._exit(code)
