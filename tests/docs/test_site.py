"""The documentation site builds with ``mkdocs build --strict`` (the `docs` extra)."""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_mkdocs_build_strict(tmp_path: Path) -> None:
    assert importlib.util.find_spec("mkdocs") and importlib.util.find_spec("material"), (
        "mkdocs-material is not installed: pip install '.[docs]'"
    )
    env = dict(os.environ, NO_MKDOCS_2_WARNING="1")
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), env.get("PYTHONPATH")) if p)
    site = tmp_path / "site"
    proc = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(site)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    assert proc.returncode == 0, f"mkdocs build --strict failed:\n{proc.stdout}\n{proc.stderr}"
    for page in ("index.html", "scenes/index.html", "cli/index.html", "api/index.html"):
        assert (site / page).is_file(), f"the site has no {page}"
    cli = (site / "cli" / "index.html").read_text()
    assert "cli-reference" not in cli and "planner plan" in cli, (
        "the CLI reference was not generated"
    )
    api = (site / "api" / "index.html").read_text()
    assert "load_scene" in api and "plan_scene" in api, "the API reference is empty"


def test_api_page_documents_every_public_name() -> None:
    import planner

    page = (ROOT / "docs" / "api.md").read_text()
    documented = set(re.findall(r"^::: planner\.(\w+)\s*$", page, flags=re.M))
    missing = sorted(set(planner.__all__) - documented)
    unknown = sorted(documented - set(planner.__all__))
    assert not missing, f"docs/api.md lacks ::: planner.NAME for {missing}"
    assert not unknown, f"docs/api.md documents names planner does not export: {unknown}"
