"""Xacro expansion in a child process under CPU-time and memory limits (xacro evaluates Python)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from planner.errors import PlannerError

__all__ = ["XACRO_CPU_S", "XACRO_MEMORY_BYTES", "expand_guarded"]

#: CPU time one xacro expansion may use [s] (``${10**10**8}`` would compute for minutes).
XACRO_CPU_S = 30
#: Address space of the expanding process [bytes] (``${'x' * 10**10}`` would take 10 GB).
XACRO_MEMORY_BYTES = 1024**3

# Run by ``python -c``: leaves the working folder off sys.path (``-P`` needs Python 3.11), sets
# its own limits first, imports only xacrodoc, answers in JSON.
_CHILD = r"""
import sys
if sys.path and sys.path[0] == "":
    del sys.path[0]
import contextlib, io, json, resource
job = json.loads(sys.stdin.read())
resource.setrlimit(resource.RLIMIT_CPU, (job["cpu"], job["cpu"] + 1))
resource.setrlimit(resource.RLIMIT_AS, (job["memory"], job["memory"]))
said = io.StringIO()
try:
    with contextlib.redirect_stderr(said), contextlib.redirect_stdout(said):
        import xacrodoc
        from xacrodoc import packages
        packages.update_package_cache(job["packages"])
        doc = xacrodoc.XacroDoc.from_file(job["path"], subargs=job["args"], resolve_packages=False)
        answer = {"urdf": doc.to_urdf_string(use_protocols=True, pretty=False)}
except BaseException as exc:
    cause = exc
    while cause is not None and not isinstance(cause, MemoryError):
        cause = cause.__cause__ or cause.__context__
    lines = [ln for ln in str(exc).splitlines() if ln.strip()] or [type(exc).__name__]
    answer = {"memory": True} if cause is not None else {"error": lines[0]}
answer["said"] = said.getvalue().strip()
sys.stdout.write(json.dumps(answer))
"""


def expand_guarded(path: Path, packages: dict[str, str], args: dict[str, str]) -> tuple[str, str]:
    """(URDF text, what xacro printed) of a xacro file, expanded by xacrodoc in a child process
    limited to :data:`XACRO_CPU_S` of CPU time and :data:`XACRO_MEMORY_BYTES` of memory.

    Raises:
        PlannerError: the file does not expand, or its expansion exceeds a limit (exit 2).
    """
    job = {"path": str(path), "packages": packages, "args": args, "cpu": int(XACRO_CPU_S),
           "memory": int(XACRO_MEMORY_BYTES)}  # fmt: skip
    where = f"urdf: cannot expand {path.name}"
    try:
        run = subprocess.run(
            [sys.executable, "-c", _CHILD], input=json.dumps(job), capture_output=True,
            text=True, timeout=4 * XACRO_CPU_S + 10, check=False,
        )  # fmt: skip
    except subprocess.TimeoutExpired:
        raise PlannerError(f"{where}: still expanding after {4 * XACRO_CPU_S + 10} s") from None
    except OSError as exc:
        raise PlannerError(f"{where}: cannot start the expanding process ({exc})") from exc
    try:
        answer = json.loads(run.stdout) if run.returncode == 0 else {}
    except ValueError:
        answer = {}
    if "urdf" in answer:
        return str(answer["urdf"]), str(answer.get("said", ""))
    if "error" in answer:
        raise PlannerError(f"{where}: {answer['error']}")
    if answer.get("memory"):
        raise PlannerError(
            f"{where}: it needs more than {XACRO_MEMORY_BYTES / 1024**2:,.0f} MB of memory "
            "(an expression too large?)"
        )
    if run.returncode in (-24, -9):  # SIGXCPU at the soft limit, SIGKILL at the hard one
        raise PlannerError(
            f"{where}: it needs more than {XACRO_CPU_S} s of CPU time (an expression too large?)"
        )
    tail = [ln for ln in run.stderr.splitlines() if ln.strip()][-1:] or [f"exit {run.returncode}"]
    raise PlannerError(f"{where}: the expanding process failed ({tail[0]})")
