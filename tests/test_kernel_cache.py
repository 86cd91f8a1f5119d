"""The wheel ships numba's kernel cache (hatch_build.py); numba uses it only where it is valid.

Built with pip as `pip install .` builds it, installed without dependencies into a fresh venv
that sees the calling environment's packages through a .pth file (whatever kind of environment
runs the tests: a venv, a system Python, conda). The oracle is numba's own cache log
(``NUMBA_DEBUG_CACHE=1``: a line per entry loaded or saved): the first plan after installing
loads the kernels and compiles none; on a foreign CPU (``NUMBA_CPU_NAME``) or a changed kernel
source the shipped entries are not used (everything it needs is compiled, and the plan is the
same).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from bench.scratch_venv import overlay_venv

REPO = Path(__file__).resolve().parents[1]
KERNELS = (
    "planner/robot/__pycache__/kernels_ik.prepare_pose-",
    "planner/robot/__pycache__/kernels_ik.joints_one-",
    "planner/robot/__pycache__/kernels_ik.joints_indexed-",
    "planner/robot/__pycache__/kernels_ik.prepare_flanges-",
    "planner/robot/__pycache__/kernels_limits.joint_limit_sets-",
    "planner/planning/strategies/margin/__pycache__/lazy_dp._forward-",
    "planner/planning/strategies/margin/__pycache__/lazy_dp._back-",
)


def _env(**extra: str) -> dict[str, str]:
    drop = ("PYTHONPATH", "PYTHONHOME")
    env = {k: v for k, v in os.environ.items() if k not in drop and not k.startswith("NUMBA_")}
    return {**env, **extra}


def _run(cmd: list[str], **kw: object) -> subprocess.CompletedProcess[str]:
    return subprocess.run(cmd, capture_output=True, text=True, timeout=1800, **kw)  # type: ignore[call-overload, no-any-return]


def _plan(venv: Path, cwd: Path, **env: str) -> tuple[str, list[str], list[str]]:
    """`planner plan` in the venv: (its result lines, cache entries loaded, entries saved)."""
    proc = _run(
        [str(venv / "bin" / "planner"), "plan", "--seed", "0"],
        cwd=cwd,
        env=_env(NUMBA_DEBUG_CACHE="1", **env),
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    lines = proc.stdout.splitlines()
    plan = [ln for ln in lines if not ln.startswith("[cache]")]
    loaded = [ln for ln in lines if ln.startswith("[cache] data loaded")]
    saved = [ln for ln in lines if ln.startswith("[cache] data saved")]
    return "\n".join(plan[:1] + plan[2:3]), loaded, saved  # plan found ..., trajectory ...


@pytest.mark.slow
def test_wheel_ships_a_cache_that_is_used_only_where_valid(
    tmp_path: Path, built_wheel: Path
) -> None:
    wheel = built_wheel  # built once for this and tests/test_install.py
    names = zipfile.ZipFile(wheel).namelist()
    tag = f".py{sys.version_info[0]}{sys.version_info[1]}"
    for prefix in KERNELS:
        assert any(n.startswith(prefix) and n.endswith(tag + ".nbi") for n in names), prefix
        assert any(n.startswith(prefix) and n.endswith(".nbc") for n in names), prefix

    venv = tmp_path / "venv"
    overlay_venv(venv)  # sees this interpreter's packages: a venv, a system Python or conda
    # --ignore-installed: the outer environment's planner (an install of the same version,
    # visible through the overlay) would otherwise satisfy the requirement
    inst = _run([str(venv / "bin" / "python"), "-m", "pip", "install", "--quiet", "--no-deps",
                 "--ignore-installed", str(wheel)], env=_env())  # fmt: skip
    assert inst.returncode == 0, inst.stderr
    work = tmp_path / "elsewhere"  # not the checkout: its planner would be imported
    work.mkdir()
    site = _run(
        [str(venv / "bin" / "python"), "-c", "import planner; print(planner.__file__)"],
        env=_env(),
        cwd=work,
    )
    assert site.stdout.strip().startswith(str(venv)), site.stdout  # the wheel, not the checkout

    first, loaded, saved = _plan(venv, work)  # the very first run after installing
    assert "gc (-1, -1, -1)" in first and re.search(r"trajectory \d+\.\d{3} s", first), first
    assert saved == []  # nothing compiled
    assert len(loaded) >= len(KERNELS)

    foreign, loaded, saved = _plan(venv, work, NUMBA_CPU_NAME="generic")  # another CPU model
    assert loaded == []  # no shipped entry used
    assert len(saved) >= len(KERNELS)  # compiled instead (written next to the shipped ones)
    assert foreign == first

    source = Path(site.stdout.strip()).parent / "robot" / "kernels_ik.py"
    source.write_text(source.read_text() + "\n# edited after installing\n")  # a stale cache
    stale, loaded, saved = _plan(venv, work)
    assert stale == first
    assert any("kernels_ik.prepare_pose" in ln for ln in saved)  # recompiled: source changed
    assert not any("kernels_ik." in ln for ln in loaded)
    assert any("kernels_limits.joint_limit_sets" in ln for ln in loaded)  # unchanged: loaded
    assert not any("kernels_limits." in ln for ln in saved)
