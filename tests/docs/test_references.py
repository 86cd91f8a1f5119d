"""No file refers outside the repository, and the Fig. 27 set is quoted as `planner intervals`
prints it."""

from __future__ import annotations

import io
import re
import subprocess
from pathlib import Path

from planner.app.cli import main

ROOT = Path(__file__).resolve().parents[2]
#: Spelled in pieces so that this file does not match itself.
OUTSIDE = ("../" + "shared", "DESIGN" + ".md")
SKIP_DIRS = {".git", ".venv", "site", "out", "__pycache__", ".mypy_cache", ".ruff_cache"}


def _repo_files() -> list[Path]:
    try:
        names = subprocess.run(
            ["git", "ls-files", "--cached", "--others", "--exclude-standard"],
            cwd=ROOT, capture_output=True, text=True, check=True,
        ).stdout.split()  # fmt: skip
        return [ROOT / n for n in names if (ROOT / n).is_file()]
    except (OSError, subprocess.CalledProcessError):  # not a git checkout (an sdist)
        return [p for p in ROOT.rglob("*") if p.is_file() and not SKIP_DIRS & set(p.parts)]


def test_no_file_refers_outside_the_repository() -> None:
    hits = []
    for path in _repo_files():
        try:
            text = path.read_text()
        except (UnicodeDecodeError, OSError):
            continue  # binary
        for n, line in enumerate(text.splitlines(), 1):
            for needle in OUTSIDE:
                if needle in line:
                    hits.append(f"{path.relative_to(ROOT)}:{n}: {line.strip()[:100]}")
    assert not hits, "files refer outside the repository:\n" + "\n".join(hits)


#: The Fig. 27 pose: the end of configs/scenes/paper_fig27.yaml's path, its configuration.
FIG27_SCENE = ROOT / "configs" / "scenes" / "paper_fig27.yaml"
FIG27 = ["intervals", "--pose", "0.5", "-0.2", "0.5", "0", "1.5707963267948966", "0",
         "--gc", "1", "1", "-1", "--scene", str(FIG27_SCENE)]  # fmt: skip
PAPER = "[1.5584, 2.1784]"  # the paper's own set, quoted beside ours
QUOTED = re.compile(r"\[1\.55\d\d, 2\.17\d\d\]")


def test_fig27_set_is_quoted_as_planner_intervals_prints_it() -> None:
    out, err = io.StringIO(), io.StringIO()
    assert main(FIG27, out=out, err=err) == 0, err.getvalue()
    m = re.search(r"collision-free: (\[[-\d.]+, [-\d.]+\])\n", out.getvalue())
    assert m, out.getvalue()
    printed = m.group(1)
    places = [ROOT / "README.md", ROOT / "configs/scenes/paper_fig27.yaml",
              *sorted((ROOT / "docs").rglob("*.md"))]  # fmt: skip
    wrong, found = [], []
    for path in places:
        for quoted in QUOTED.findall(path.read_text()):
            if quoted == printed:
                found.append(path.name)
            elif quoted != PAPER:
                wrong.append(f"{path.relative_to(ROOT)}: {quoted}, planner intervals: {printed}")
    assert not wrong, "\n".join(wrong)
    assert {"paper_fig27.yaml", "scenes.md"} <= set(found), f"quoted in {found} only"
