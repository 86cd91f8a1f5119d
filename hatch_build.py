"""Hatch build hook: compile the numba kernels while the wheel is built, ship numba's cache in it.

`pip install .` builds the wheel on the installing machine, so the kernels can be compiled
there once, at install time, instead of on the first `planner plan` (about 9 s). The hook
copies the package into a scratch directory, runs `planner.app.kernels.compile_all` there in a
subprocess (numba's default in-tree cache: ``__pycache__/*.nbi`` index and ``*.nbc`` object
files next to each kernel module), and adds those files to the wheel at the same places.

numba uses a cache entry only if it is fresh and native to the process that loads it: the index
records the numba version and a SHA-256 of the module's source (a changed file or another numba
drops it), and each entry is keyed by the signature, the function's bytecode hash and the CPU
(LLVM target triple, CPU name and features; "Cache sharing" in numba's caching notes). A wheel
built elsewhere, copied to another CPU or another numba, therefore just compiles on first use
as before, and writes its own entries next to the shipped ones.

Never fails the build: if the compile fails (numba missing with ``--no-build-isolation``, a
timeout), the wheel is built without the cache and a warning says so. ``PLANNER_NO_KERNEL_CACHE=1``
skips the hook (e.g. for a wheel meant for other machines). Editable installs are left alone.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

from hatchling.builders.hooks.plugin.interface import BuildHookInterface

#: Run in the scratch copy: refuse a `planner` imported from anywhere else, then compile.
_COMPILE = """
import sys
from pathlib import Path
import planner
if Path(planner.__file__).resolve().parent != Path(sys.argv[1]).resolve() / "planner":
    sys.exit(f"planner imported from {planner.__file__}, not the build copy")
from planner.app.kernels import compile_all
compile_all()
"""
_TIMEOUT_S = 900


class KernelCacheHook(BuildHookInterface):  # type: ignore[misc]
    """Adds numba's on-disk cache of the package's kernels to the wheel."""

    PLUGIN_NAME = "custom"

    def initialize(self, version: str, build_data: dict[str, Any]) -> None:
        """Compile the kernels in a scratch copy; force-include the cache files it wrote."""
        self._scratch: Path | None = None
        if self.target_name != "wheel" or version == "editable":
            return
        if os.environ.get("PLANNER_NO_KERNEL_CACHE", "") not in ("", "0"):
            self.app.display_info("planner: PLANNER_NO_KERNEL_CACHE set, no kernel cache shipped")
            return
        scratch = Path(tempfile.mkdtemp(prefix="planner-kernel-cache-"))
        self._scratch = scratch
        shutil.copytree(
            Path(self.root) / "planner",
            scratch / "planner",
            ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "*.nbi", "*.nbc"),
        )
        # numba's settings off (a NUMBA_CACHE_DIR would move the cache out of the copy, a
        # NUMBA_OPT or NUMBA_CPU_NAME would bake other code into it); the build env's imports
        env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
        env["PYTHONPATH"] = os.pathsep.join(p for p in (str(scratch), env.get("PYTHONPATH")) if p)
        env["PYTHONDONTWRITEBYTECODE"] = "1"
        try:
            proc = subprocess.run(
                [sys.executable, "-c", _COMPILE, str(scratch)],
                cwd=scratch,
                env=env,
                capture_output=True,
                text=True,
                timeout=_TIMEOUT_S,
                check=False,
            )
        except (OSError, subprocess.TimeoutExpired) as exc:
            self.app.display_warning(f"planner: kernels not precompiled ({exc}); they compile "
                                     "on first use")  # fmt: skip
            return
        if proc.returncode != 0:
            tail = (proc.stderr.strip().splitlines() or ["no output"])[-1]
            self.app.display_warning(f"planner: kernels not precompiled ({tail}); they compile "
                                     "on first use")  # fmt: skip
            return
        files = sorted(p for p in (scratch / "planner").rglob("*") if p.suffix in (".nbi", ".nbc"))
        for path in files:
            build_data["force_include"][str(path)] = path.relative_to(scratch).as_posix()
        self.app.display_info(f"planner: numba kernel cache shipped ({len(files)} files)")

    def finalize(self, version: str, build_data: dict[str, Any], artifact_path: str) -> None:
        """Remove the scratch copy (the wheel holds the files now)."""
        if getattr(self, "_scratch", None) is not None:
            shutil.rmtree(self._scratch, ignore_errors=True)
