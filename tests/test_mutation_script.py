"""scripts/mutation.py's own logic: the table, stale / ambiguous snippets, and a tiny real run."""

from __future__ import annotations

from pathlib import Path

import mutation  # scripts/ is on sys.path (tests/conftest.py)
import pytest

REPO = Path(__file__).resolve().parents[1]


def test_every_mutant_applies_exactly_once_to_this_tree() -> None:
    """A stale table would report its mutants as stale, not killed: keep it in step."""
    ids = [m.id for m in mutation.MUTANTS]
    assert len(ids) == len(set(ids))
    assert 30 <= len(ids) <= 60
    for m in mutation.MUTANTS:
        status, text = mutation.apply_mutant((REPO / m.file).read_text(), m)
        assert status == "ok", (m.id, status)
        assert text is not None and text != (REPO / m.file).read_text()
        compile(text, m.file, "exec")  # a mutant is a plausible bug, not a syntax error
        for t in m.tests:
            assert (REPO / t.split("::")[0]).exists(), (m.id, t)


def test_apply_mutant_stale_and_ambiguous() -> None:
    m = mutation.Mutant("x", "f.py", "a + b", "a - b", ("t",), "")
    assert mutation.apply_mutant("return a + b\n", m) == ("ok", "return a - b\n")
    assert mutation.apply_mutant("return a * b\n", m) == ("stale", None)
    assert mutation.apply_mutant("a + b; a + b\n", m) == ("ambiguous", None)


def _tiny_tree(root: Path) -> Path:
    (root / "pkg").mkdir(parents=True)
    (root / "pkg" / "__init__.py").write_text("")
    (root / "pkg" / "mod.py").write_text("def add(a, b):\n    return a + b\n")
    (root / "tests").mkdir()
    (root / "tests" / "test_mod.py").write_text(
        "from pkg.mod import add\n\ndef test_add():\n    assert add(2, 3) == 5\n"
    )
    return root


@pytest.mark.parametrize(
    ("original", "replacement", "status"),
    [
        ("return a + b", "return a - b", "killed"),  # the test sees it
        ("return a + b", "return b + a", "survived"),  # an equivalent mutant
        ("return a * b", "return a - b", "stale"),  # the code changed: not counted as killed
        ("def add", "def add(", "killed"),  # a syntax error fails collection: killed, not error
    ],
)
def test_run_mutant_on_a_tiny_tree(
    tmp_path: Path, original: str, replacement: str, status: str
) -> None:
    pristine = _tiny_tree(tmp_path / "pristine")
    work = tmp_path / "work"
    work.mkdir()
    m = mutation.Mutant("m", "pkg/mod.py", original, replacement, ("tests/test_mod.py",), "")
    r = mutation.run_mutant(pristine, work, m, timeout=120.0, marker="")
    assert r.status == status, r
    # the pristine tree is never modified, and the mutant's copy is gone
    assert (pristine / "pkg" / "mod.py").read_text() == "def add(a, b):\n    return a + b\n"
    assert not (work / "m").exists()


def test_missing_tests_and_timeout(tmp_path: Path) -> None:
    pristine = _tiny_tree(tmp_path / "pristine")
    (pristine / "tests" / "test_slow.py").write_text(
        "import time\n\ndef test_sleeps():\n    time.sleep(60)\n"
    )
    work = tmp_path / "work"
    work.mkdir()
    gone = mutation.Mutant("g", "pkg/mod.py", "a + b", "a - b", ("tests/test_gone.py",), "")
    assert mutation.run_mutant(pristine, work, gone, 60.0, "").status == "error"
    slow = mutation.Mutant("s", "pkg/mod.py", "a + b", "a - b", ("tests/test_slow.py",), "")
    r = mutation.run_mutant(pristine, work, slow, timeout=3.0, marker="")
    assert r.status == "timeout" and r.seconds < 30.0


def test_kill_rate_counts_only_killed_and_survived() -> None:
    R = mutation.Result
    rs = [R("a", "f", "killed", 1), R("b", "f", "timeout", 1), R("c", "f", "survived", 1)]
    rs += [R("d", "f", "stale", 0), R("e", "f", "error", 0)]
    assert mutation.kill_rate(rs) == (2, 1, pytest.approx(2 / 3))


def test_export_tree_copies_the_parts_without_caches(tmp_path: Path) -> None:
    out = mutation.export_tree(REPO, tmp_path / "copy")
    assert (out / "planner" / "robot" / "ik.py").is_file()
    assert (out / "pyproject.toml").is_file()
    assert not list(out.rglob("__pycache__"))


def test_slow_oracles_run_only_when_the_quick_tests_pass(tmp_path: Path) -> None:
    pristine = _tiny_tree(tmp_path / "pristine")
    (pristine / "tests" / "test_more.py").write_text(
        "from pkg.mod import add\n\ndef test_one_plus_one():\n    assert add(1, 1) == 2\n"
    )
    work = tmp_path / "work"
    work.mkdir()
    # 2 a + 1 equals a + b at (2, 3), the quick test's only point, but not at (1, 1)
    m = mutation.Mutant("w", "pkg/mod.py", "a + b", "2 * a + 1", ("tests/test_mod.py",), "")
    assert mutation.run_mutant(pristine, work, m, 120.0, "").status == "survived"
    m2 = mutation.Mutant(
        "w2",
        "pkg/mod.py",
        "a + b",
        "2 * a + 1",
        ("tests/test_mod.py",),
        "",
        slow=("tests/test_more.py::test_one_plus_one",),
    )
    r = mutation.run_mutant(pristine, work, m2, 120.0, "")
    assert r.status == "killed" and "slow oracles" in r.detail
