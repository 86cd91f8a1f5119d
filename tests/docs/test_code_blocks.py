"""Every fenced code block of README.md and docs/ is executed (or visibly marked as not run).

- ``bash`` blocks run as one script (``bash -e -o pipefail``, line by line in order) with
  ``planner`` and ``python`` being this interpreter (``python -m planner``, the same command,
  with the repository first on ``PYTHONPATH``), in a scratch copy of the repository's
  ``configs/`` and ``urdf/`` (so ``out/`` and other outputs land there), one copy per page, the
  page's blocks in order.
- ``python`` blocks run with this interpreter in the same folder.
- ``yaml`` blocks are scenes loaded with ``planner.load_scene`` from ``configs/scenes/`` of the
  copy (so ``meshes/bin.stl`` resolves as in the shipped scenes); a block preceded by
  ``<!-- scene fragment: a.b -->`` is placed under that dotted key first.
- ``json`` blocks must parse; ``text`` blocks are output listings or diagrams, not code.
- A block preceded by ``<!-- not run: reason -->`` is reported as a skipped test with that
  reason, never left out silently; README's first block (the install lines that CI runs
  verbatim) must be exactly those two lines and is reported the same way.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
RUN = ("bash", "python", "yaml")
SHOWN = ("text", "json")
NOT_RUN = re.compile(r"^<!--\s*not run:\s*(.*?)\s*-->$")
FRAGMENT = re.compile(r"^<!--\s*scene fragment:\s*([\w.]+)\s*-->$")
FENCE = re.compile(r"^```(\S*)\s*$")

#: README's first block, extracted and run verbatim by CI: it must not change.
INSTALL_LINES = (
    "python3 -m venv .venv && . .venv/bin/activate && pip install . && planner plan --out out",
    'python3 -m venv .venv && . .venv/bin/activate && pip install ".[test]" && python -m pytest -q',
)
INSTALL_REASON = "README's install lines: CI runs them verbatim in a fresh venv"


@dataclass(frozen=True)
class Block:
    page: Path
    line: int  # 1-based line of the opening fence
    lang: str
    code: str
    not_run: str | None  # the reason, when marked
    fragment: str | None  # dotted key of a scene fragment

    @property
    def where(self) -> str:
        return f"{self.page.relative_to(ROOT).as_posix()}:{self.line}"


def blocks_of(page: Path) -> list[Block]:
    lines = page.read_text().splitlines()
    out: list[Block] = []
    i = 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if m is None:
            i += 1
            continue
        start, lang = i, m.group(1)
        j = i + 1
        while j < len(lines) and lines[j].rstrip() != "```":
            j += 1
        assert j < len(lines), f"{page}:{start + 1}: unclosed code block"
        k = start - 1
        while k >= 0 and not lines[k].strip():
            k -= 1
        before = lines[k].strip() if k >= 0 else ""
        nr, fr = NOT_RUN.match(before), FRAGMENT.match(before)
        out.append(
            Block(
                page,
                start + 1,
                lang,
                "\n".join(lines[start + 1 : j]) + "\n",
                nr.group(1) if nr else None,
                fr.group(1) if fr else None,
            )
        )
        i = j + 1
    return out


ALL = [b for page in PAGES for b in blocks_of(page)]


def _is_install_block(b: Block) -> bool:
    return b.page.name == "README.md" and b.page.parent == ROOT and b == blocks_of(b.page)[0]


def test_readme_starts_with_the_install_lines() -> None:
    lines = (ROOT / "README.md").read_text().splitlines()
    assert lines[0].startswith("# "), "README.md starts with its title line"
    rest = lines[1:]
    if rest and not rest[0].strip():
        rest = rest[1:]
    assert rest[:4] == ["```bash", *INSTALL_LINES, "```"], (
        "README.md must start, right after the title (and at most a blank line), with exactly "
        "the two install lines CI extracts"
    )


def test_every_block_has_a_known_language_and_markers_have_reasons() -> None:
    bad = [f"{b.where}: language {b.lang!r}" for b in ALL if b.lang not in RUN + SHOWN]
    bad += [f"{b.where}: 'not run' without a reason" for b in ALL if b.not_run == ""]
    bad += [f"{b.where}: a fragment marker on a {b.lang} block" for b in ALL
            if b.fragment and b.lang != "yaml"]  # fmt: skip
    assert not bad, "fenced blocks must be bash, python, yaml, json or text:\n" + "\n".join(bad)


@pytest.mark.parametrize(
    "block",
    [b for b in ALL if b.not_run is not None or _is_install_block(b)],
    ids=lambda b: b.where,
)
def test_blocks_marked_not_run(block: Block) -> None:
    reason = INSTALL_REASON if _is_install_block(block) else block.not_run
    pytest.skip(f"not run ({block.where}): {reason}")


def _scratch(tmp: Path) -> Path:
    work = tmp / "repo"
    work.mkdir()
    for name in ("configs", "urdf"):
        shutil.copytree(ROOT / name, work / name)
    # `planner` and `python` of the blocks: this interpreter (wherever pip put the scripts)
    bin_dir = tmp / "bin"
    bin_dir.mkdir()
    for name, argv in (
        ("planner", f'"{sys.executable}" -m planner'),
        ("python", f'"{sys.executable}"'),
    ):
        shim = bin_dir / name
        shim.write_text(f'#!/bin/sh\nexec {argv} "$@"\n')
        shim.chmod(0o755)
    return work


def _env(cwd: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["PATH"] = f"{cwd.parent / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), env.get("PYTHONPATH")) if p)
    env["MPLBACKEND"] = "Agg"
    for k in ("DISPLAY", "WAYLAND_DISPLAY"):  # `planner view` would open a browser
        env.pop(k, None)
    return env


def _run(block: Block, argv: list[str], cwd: Path) -> None:
    proc = subprocess.run(
        argv, cwd=cwd, env=_env(cwd), capture_output=True, text=True, timeout=900, check=False
    )
    if proc.returncode != 0:
        tail = "\n".join((proc.stdout + proc.stderr).splitlines()[-30:])
        pytest.fail(f"{block.where}: {block.lang} block exited {proc.returncode}:\n{tail}")


def _load_yaml_scene(block: Block, cwd: Path) -> None:
    import planner

    data = yaml.safe_load(block.code)
    if block.fragment:
        for key in reversed(block.fragment.split(".")):
            data = {key: data}
    path = cwd / "configs" / "scenes" / f"_doc_block_{block.line}.yaml"
    path.write_text(yaml.safe_dump(data) if block.fragment else block.code)
    try:
        planner.load_scene(path)
    except planner.SceneError as exc:
        pytest.fail(f"{block.where}: the scene is refused: {exc}")


def _runs(b: Block) -> bool:
    return b.lang != "text" and b.not_run is None and not _is_install_block(b)


PAGES_WITH_CODE = [p for p in PAGES if any(_runs(b) for b in blocks_of(p))]


@pytest.mark.parametrize("page", PAGES_WITH_CODE, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_code_blocks_run(page: Path, tmp_path: Path) -> None:
    cwd = _scratch(tmp_path)
    for n, block in enumerate(blocks_of(page)):
        if not _runs(block):
            continue
        if block.lang == "bash":
            script = tmp_path / f"block{n}.sh"
            script.write_text(block.code)
            _run(block, ["bash", "-e", "-o", "pipefail", str(script)], cwd)
        elif block.lang == "json":
            json.loads(block.code)
        elif block.lang == "python":
            script = tmp_path / f"block{n}.py"
            script.write_text(block.code)
            _run(block, [sys.executable, str(script)], cwd)
        else:
            _load_yaml_scene(block, cwd)
