"""A scratch venv that sees this interpreter's packages, however this interpreter was installed.

``python -m venv --system-site-packages`` exposes the *base* interpreter's site-packages, not
those of the venv (or conda environment) the caller runs in: inside a venv the scratch venv
then misses every dependency. Instead the scratch venv is a plain venv with a ``.pth`` file
that adds the calling interpreter's own site-packages folders (and their ``.pth`` files) to
its ``sys.path``, after its own: a package installed into the scratch venv (the wheel under
test) wins over the same package outside, and everything else comes from outside.
"""

from __future__ import annotations

import site
import subprocess
import sys
import sysconfig
from pathlib import Path

__all__ = ["outer_site_dirs", "overlay_venv"]


def outer_site_dirs() -> list[str]:
    """The calling interpreter's site-packages folders (purelib, platlib, site's), in order."""
    dirs = [sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]]
    dirs += site.getsitepackages() if hasattr(site, "getsitepackages") else []
    seen: list[str] = []
    for d in dirs:
        if d not in seen and Path(d).is_dir():
            seen.append(d)
    return seen


def overlay_venv(venv: Path) -> Path:
    """Create ``venv`` seeing the caller's packages after its own; returns its python.

    Raises:
        subprocess.CalledProcessError: ``python -m venv`` failed.
    """
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, capture_output=True)
    python = venv / "bin" / "python"
    probe = [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"]
    own = Path(subprocess.run(probe, check=True, capture_output=True, text=True).stdout.strip())
    # `import` lines of a .pth file run at start-up: site.addsitedir also reads the outer
    # folders' own .pth files (cmeel's, which put Pinocchio and coal on the path)
    lines = [f"import site; site.addsitedir({d!r})" for d in outer_site_dirs()]
    (own / "_outer_environment.pth").write_text("\n".join(lines) + "\n")
    return python
