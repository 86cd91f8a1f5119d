"""Hostile input, in real processes: Ctrl-C (SIGINT) and SIGTERM at several moments of
`python -m planner plan`, and the console entry, end with 128 + N, exactly one stderr line and
the old run's files as they were (no file of the interrupted run, no temporary file).

Each case is one process (about 1-2 s of imports on an idle machine). The moment is found from
the process itself, not from a clock, so the cases hold on a loaded machine: "installed" is when
/proc/PID/status shows SIGTERM caught (the handler of planner.app.interrupts, the first thing
the entry points do); "started" is when the run has locked its output folder (right after
reading its arguments, before numpy is imported); "planning" is when the OMPL library is
mapped into the process (the map and search stages). Timeouts are hang guards, not speed
assertions.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from ray_head import alive  # type: ignore[import-not-found]

import planner
from planner.app.outputs.atomic import LOCK_NAME

REPO = Path(planner.__file__).resolve().parents[1]
GUARD_S = 120.0
OLD_RUN = {"trajectory.csv": "t,s,psi\n0,0,0\n", "summary.json": '{"success": true}\n'}

pytestmark = pytest.mark.skipif(
    not Path("/proc/self/status").is_file(), reason="needs Linux /proc to find the moment"
)


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return env


def _caught(pid: int) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("SigCgt:"):
            return int(line.split()[1], 16)
    return 0


def _mapped(pid: int, needle: str) -> bool:
    try:
        return needle in Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return False


def _wait_for(proc: subprocess.Popen[bytes], ready: object, out: Path, what: str) -> None:
    t0 = time.monotonic()
    while not ready(proc.pid, out):  # type: ignore[operator]
        if proc.poll() is not None:
            _, err = proc.communicate()
            pytest.fail(f"exited ({proc.returncode}) before {what}: {err.decode()[-500:]}")
        if time.monotonic() - t0 > GUARD_S:
            proc.kill()
            pytest.fail(f"not {what} after {GUARD_S} s")
        time.sleep(0.005)


def _installed(pid: int, out: Path) -> bool:
    """The signal handler is installed (the run has not necessarily started)."""
    return bool(_caught(pid) & (1 << (signal.SIGTERM - 1)))


def _started(pid: int, out: Path) -> bool:
    """The run has started: it locked the output folder (before importing numpy & co.)."""
    return _installed(pid, out) and (out / LOCK_NAME).exists()


def _planning(pid: int, out: Path) -> bool:
    """The search stage: OMPL is loaded (imported when the search starts)."""
    return _mapped(pid, "libompl")


def _old_run(folder: Path) -> Path:
    folder.mkdir(parents=True)
    for name, text in OLD_RUN.items():
        (folder / name).write_text(text)
    return folder


def _signal_run(
    tmp_path: Path, argv: list[str], moment: object, delay: float, sig: int
) -> tuple[int, str, Path]:
    out = _old_run(tmp_path / "out")
    scene = tmp_path / "line.yaml"
    scene.write_text(LINE_SCENE)
    proc = subprocess.Popen(
        [*argv, str(scene), "--out", str(out), "--no-plots", "--quiet"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=_env(),
        cwd=tmp_path,
    )
    _wait_for(proc, moment, out, "ready")
    time.sleep(delay)
    proc.send_signal(sig)
    try:
        _, err = proc.communicate(timeout=GUARD_S)
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail("no exit after the signal")
    return proc.returncode, err.decode(), out


def _assert_clean_exit(code: int, err: str, out: Path, sig: int) -> None:
    word = {signal.SIGINT: "interrupted", signal.SIGTERM: "terminated", signal.SIGHUP: "hung up"}
    word = word[sig]
    assert code == 128 + sig, err
    assert err == f"planner: {word}\n", err
    left = sorted(p.name for p in out.iterdir() if p.name != LOCK_NAME)  # killed: lock stays
    assert left == sorted(OLD_RUN), left
    assert all((out / n).read_text() == OLD_RUN[n] for n in left)


PLAN = [sys.executable, "-m", "planner", "plan"]
# A 5 cm line: a short map stage, so that OMPL is reached quickly (its search takes ~1 s).
LINE_SCENE = """\
robot: {self_collision: false}
task:
  path:
    type: line
    from: {xyz: [0.5, 0, 0.5], rpy: [3.14159, 0, 0]}
    to: {xyz: [0.5, 0.05, 0.5], rpy: [3.14159, 0, 0]}
  gc: [1, 1, 1]
planner: {time_limit: 2.0, objective: {type: length}}  # OMPL runs (the margin DP may not)
"""
# The console script runs `from planner._entry import main; sys.exit(main())`.
ENTRY = [sys.executable, "-c", "import sys; from planner._entry import main; sys.exit(main())"]


@pytest.mark.parametrize(
    ("argv", "moment", "delay", "sig"),
    [
        (PLAN, _started, 0.0, signal.SIGINT),  # during the imports of numpy, Pinocchio, coal...
        (PLAN, _started, 0.2, signal.SIGINT),
        (PLAN, _started, 1.0, signal.SIGINT),
        (PLAN, _planning, 0.1, signal.SIGINT),  # inside the OMPL search (C++ calling Python)
        (PLAN, _planning, 0.1, signal.SIGTERM),
        (PLAN, _started, 0.5, signal.SIGHUP),
        (ENTRY + ["plan"], _started, 0.0, signal.SIGINT),
    ],
    ids=["imports", "0.2s", "1s", "planning", "sigterm", "sighup", "console-entry"],
)
def test_signal_ends_with_one_line_and_no_output(
    tmp_path: Path, argv: list[str], moment: object, delay: float, sig: int
) -> None:
    code, err, out = _signal_run(tmp_path, argv, moment, delay, sig)
    _assert_clean_exit(code, err, out, sig)


def test_signal_before_the_run_starts_leaves_the_folder_as_it_was(tmp_path: Path) -> None:
    """Ctrl-C while the interpreter starts, before the arguments are read: one line, exit
    130, and the folder untouched."""
    code, err, out = _signal_run(tmp_path, PLAN, _installed, 0.0, signal.SIGINT)
    _assert_clean_exit(code, err, out, signal.SIGINT)


def test_signal_during_the_commit_removes_the_renamed_files(tmp_path: Path) -> None:
    """SIGINT between two renames of the commit: the new file already in place goes, the old
    set comes back whole."""
    _old_run(tmp_path / "o")
    script = f"""
import os, signal
from planner.app.interrupts import install
install()
from planner.app.outputs import atomic
real = os.replace
def replace(a, b):
    real(a, b)
    os.kill(os.getpid(), signal.SIGINT)  # handled before the next rename
atomic.os.replace = replace
files = atomic.AtomicFiles({str(tmp_path / "o")!r})
files.path("trajectory.csv").write_text("t\\n")
files.path("summary.json").write_text("{{}}")
files.commit()
print("not reached")
"""
    proc = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, env=_env(), timeout=GUARD_S
    )
    assert proc.returncode == 130, proc.stderr
    assert proc.stderr.decode() == "planner: interrupted\n" and proc.stdout == b""
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == sorted(OLD_RUN)
    assert all((tmp_path / "o" / n).read_text() == t for n, t in OLD_RUN.items())


def test_unwritable_out_in_a_process_is_one_line(tmp_path: Path) -> None:
    """No native library output either (the process-level stderr, not only Python's)."""
    a_file = tmp_path / "file"
    a_file.write_text("x")
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot")  # urdfdom prints its own two lines before Pinocchio raises
    for argv, needle in [
        ([*PLAN, "--out", str(a_file / "sub")], "cannot create folder"),
        (
            [sys.executable, "-m", "planner", "ik", "--pose", "0.5", "0", "0.5", "0", "0", "0",
             "--psi", "0", "--gc", "1", "1", "1", "--urdf", str(bad)],
            "is not valid XML",
        ),
    ]:  # fmt: skip
        proc = subprocess.run(argv, capture_output=True, env=_env(), timeout=GUARD_S)
        err = proc.stderr.decode()
        assert proc.returncode == 2, err
        assert err.count("\n") == 1 and needle in err, err


def test_entry_modules_import_no_numpy() -> None:
    """The handler is installed before numpy & co. and the output folder locked before them:
    only if the CLI module and the output module import nothing heavy at module level."""
    code = (
        "import sys, planner.app.cli, planner.app.outputs, planner.app.outputs.atomic; "
        "heavy = [m for m in ('numpy', 'pinocchio', 'coal', 'ompl', 'scipy') if m in sys.modules]; "
        "print(heavy)"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, env=_env(), timeout=GUARD_S, check=True
    )
    assert proc.stdout.decode().strip() == "[]"


IK = [sys.executable, "-m", "planner", "ik", "--pose", "0.5", "0", "0.5", "0", "0", "0",
      "--psi", "0", "--gc", "1", "1", "1"]  # fmt: skip


def test_closed_or_full_stdout_is_no_traceback() -> None:
    """Item 9: stdout closed (``>&-``): the command runs, exit 0, nothing on stderr; stdout on
    a full disk (/dev/full): exit 2 and one line naming stdout."""
    import shlex

    cmd = " ".join(map(shlex.quote, IK))
    closed = subprocess.run(["sh", "-c", cmd + " >&-"], capture_output=True, env=_env(),
                            timeout=GUARD_S)  # fmt: skip
    assert closed.returncode == 0 and closed.stderr == b"", closed.stderr
    if not Path("/dev/full").exists():
        pytest.skip("no /dev/full")
    with open("/dev/full", "w") as full:
        proc = subprocess.run(IK, stdout=full, stderr=subprocess.PIPE, env=_env(), timeout=GUARD_S)
    err = proc.stderr.decode()
    assert proc.returncode == 2, err
    assert err == "planner: error: stdout: cannot write: No space left on device\n", err


def test_entry_module_installs_the_handler_before_anything_else() -> None:
    """Item 10: the console script's module installs the handler on import, having imported
    only the interrupts module: no argparse, logging or importlib.metadata before it (their
    50-150 ms were a window in which Ctrl-C printed a KeyboardInterrupt traceback)."""
    import tomllib

    scripts = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["scripts"]
    assert scripts["planner"] == "planner._entry:main"
    code = (
        "import sys, signal; import planner._entry; "
        "h = signal.getsignal(signal.SIGINT); "
        "print(h.__module__, [m for m in ('argparse', 'logging', 'importlib.metadata', "
        "'planner.app.cli', 'numpy') if m in sys.modules])"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, env=_env(), timeout=GUARD_S, check=True
    )
    assert proc.stdout.decode().split() == ["planner.app.interrupts", "[]"], proc.stdout


def _committed(pid: int, out: Path) -> bool:
    """The run has committed its outputs (a new summary.json): its last moments."""
    try:
        return (out / "summary.json").read_text() != OLD_RUN["summary.json"]
    except OSError:
        return False


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_signal_in_the_last_moments_is_handled(tmp_path: Path, sig: int) -> None:
    """Item 10: a signal right after the commit (what was the interpreter's shutdown, with
    the default handlers back) ends the run as planned (0) or with its one line (128 + N),
    never killed by the default action, never a traceback; the new set complete either way."""
    code, err, out = _signal_run(tmp_path, PLAN, _committed, 0.0, sig)
    assert code in (0, 128 + sig), (code, err)
    word = "terminated" if sig == signal.SIGTERM else "interrupted"
    assert err in ("", f"planner: {word}\n"), err
    names = sorted(p.name for p in out.iterdir())
    assert "summary.json" in names, (code, err, names)
    assert "success" in (out / "summary.json").read_text()
    assert (out / "trajectory.csv").read_text() != OLD_RUN["trajectory.csv"]


_SLEEPY = """
import os, time
from pathlib import Path

def plan(job):
    Path(job.out_dir + ".started-" + str(os.getpid())).write_text("")
    time.sleep(120)
"""


def test_interrupted_batch_leaves_no_worker(tmp_path: Path) -> None:
    """Item 10: SIGTERM to a batch whose two workers are planning: the batch ends with its
    line, and its workers are gone with it (they outlived it by up to 10 s)."""
    (tmp_path / "sleepy.py").write_text(_SLEEPY)
    for name in ("a", "b"):
        (tmp_path / f"{name}.yaml").write_text("robot: {self_collision: false}\n")
    argv = ["planner", "batch", str(tmp_path / "a.yaml"), str(tmp_path / "b.yaml"), "--out",
            str(tmp_path / "out"), "--workers", "2"]  # fmt: skip
    script = (  # the console entry, with the stand-in planner
        "import sys; import planner._entry\n"
        "import sleepy, planner.app.batch as batch\n"
        "batch.run_batch.__kwdefaults__['plan'] = sleepy.plan\n"
        f"sys.argv = {argv!r}; planner._entry.main()\n"
    )
    env = _env()
    env["PYTHONPATH"] = os.pathsep.join([str(tmp_path), env["PYTHONPATH"]])
    proc = subprocess.Popen([sys.executable, "-c", script], stderr=subprocess.PIPE, env=env)
    t0 = time.monotonic()
    while len(list((tmp_path / "out").glob("*.started-*"))) < 2:
        if proc.poll() is not None or time.monotonic() - t0 > GUARD_S:
            proc.kill()
            pytest.fail(f"the workers did not start: {proc.communicate()[1].decode()[-500:]}")
        time.sleep(0.05)
    workers = [int(p.name.rsplit("-", 1)[1]) for p in (tmp_path / "out").glob("*.started-*")]
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=GUARD_S)
    assert proc.returncode == 143 and err.decode() == "planner: terminated\n", err
    t1 = time.monotonic()
    while any(alive(p) for p in workers) and time.monotonic() - t1 < 2.0:  # being reaped
        time.sleep(0.05)
    assert not [p for p in workers if alive(p)]
