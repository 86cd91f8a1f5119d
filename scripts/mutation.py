"""Mutation run over the core modules: hand-picked plausible bugs, each tested on a fresh copy.

    python scripts/mutation.py                       # every mutant, the working tree's tests
    python scripts/mutation.py --rev 376ec5e         # the same mutants, tests as of a commit
    python scripts/mutation.py --only ik-euler-sign,limits-reversed-arc --json out.json
    python scripts/mutation.py --list                # the table, nothing run

Each mutant (`MUTANTS` in scripts/mutants.py: file, exact original snippet, replacement, the
tests that should catch it) is applied to a fresh copy of the tree (`planner/`, `tests/`,
`scripts/`, `urdf/`, `configs/`, `pyproject.toml`) in a temporary folder, never to the tree
itself; then ``pytest -x -q -m "not slow"`` runs the mutant's tests there with a timeout, and,
if they pass and the mutant names slow oracles, those oracles (no marker filter). Outcomes:

* killed   -- the tests failed (or timed out: reported as "timeout", counted as killed);
* survived -- the tests passed with the bug in place;
* stale    -- the original snippet is not in the file (the code changed: fix the table);
* ambiguous-- the snippet occurs more than once (make it longer);
* error    -- pytest could not run the tests (none collected, usage error).

Kill rate = killed / (killed + survived); stale, ambiguous and error mutants are listed, not
counted. Before the mutants, the union of their tests runs once on an unmutated copy and must
pass (else exit 2: a failing suite would "kill" every mutant). Exit code 0 when every mutant
was run (survivors are data, not an error), 2 on bad usage or a failing baseline.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

from mutants import MUTANTS, Mutant  # scripts/ is on sys.path when run as a script

REPO = Path(__file__).resolve().parents[1]
#: What a copy holds (enough to import the package and run its tests).
TREE_PARTS = ("planner", "tests", "scripts", "urdf", "configs", "pyproject.toml")
DEFAULT_TIMEOUT_S = 900.0


@dataclass(frozen=True)
class Result:
    """Outcome of one mutant (status as in the module docstring; seconds of its pytest run)."""

    id: str
    file: str
    status: str
    seconds: float
    detail: str = ""


# -------------------------------------------------------------------------------- the runner
def apply_mutant(text: str, m: Mutant) -> tuple[str, str | None]:
    """(status, mutated text): "ok", "stale" (snippet absent) or "ambiguous" (several)."""
    n = text.count(m.original)
    if n == 0:
        return "stale", None
    if n > 1:
        return "ambiguous", None
    return "ok", text.replace(m.original, m.replacement, 1)


def export_tree(src: Path, dest: Path, rev: str | None = None) -> Path:
    """Copy the parts of tree `src` (or of its git revision `rev`) into dest; return dest."""
    dest.mkdir(parents=True, exist_ok=True)
    if rev is None:
        ignore = shutil.ignore_patterns("__pycache__", "*.pyc", ".pytest_cache", ".hypothesis")
        for part in TREE_PARTS:
            p = src / part
            if p.is_dir():
                shutil.copytree(p, dest / part, ignore=ignore)
            elif p.is_file():
                shutil.copy2(p, dest / part)
        return dest
    archive = subprocess.run(
        ["git", "-C", str(src), "archive", rev, *TREE_PARTS], capture_output=True, check=False
    )
    if archive.returncode != 0:
        raise SystemExit(f"mutation: git archive {rev} failed: {archive.stderr.decode().strip()}")
    subprocess.run(["tar", "-x", "-C", str(dest)], input=archive.stdout, check=True)
    return dest


def _run_pytest(
    tree: Path, tests: Sequence[str], timeout: float, marker: str
) -> tuple[int | None, str]:
    """pytest -x on tests inside tree; (return code or None on timeout, output tail)."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(tree), str(tree / "scripts")])
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-n", "0", "-p", "no:cacheprovider"]
    if marker:
        cmd += ["-m", marker]
    cmd += list(tests)
    proc = subprocess.Popen(
        cmd,
        cwd=tree,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        start_new_session=True,
    )
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)  # the whole session: pytest and its children
        proc.communicate()
        return None, ""
    lines = out.decode(errors="replace").strip().splitlines()
    return proc.returncode, "\n".join(lines[-3:])


def present_tests(tree: Path, tests: Iterable[str]) -> tuple[list[str], list[str]]:
    """(tests whose file exists in tree, tests that do not) -- node ids by their file."""
    have, missing = [], []
    for t in tests:
        (have if (tree / t.split("::")[0]).exists() else missing).append(t)
    return have, missing


def run_mutant(
    pristine: Path, work: Path, m: Mutant, timeout: float, marker: str = "not slow"
) -> Result:
    """Apply m to a fresh copy of `pristine` under `work`, run its tests, classify."""
    target = pristine / m.file
    if not target.is_file():
        return Result(m.id, m.file, "stale", 0.0, "file not found")
    status, mutated = apply_mutant(target.read_text(), m)
    if mutated is None:
        return Result(
            m.id,
            m.file,
            status,
            0.0,
            "snippet not found" if status == "stale" else "snippet occurs more than once",
        )
    tests, missing = present_tests(pristine, m.tests)
    if not tests:
        return Result(m.id, m.file, "error", 0.0, f"none of its tests exist: {missing}")
    tree = work / m.id
    if tree.exists():
        shutil.rmtree(tree)
    shutil.copytree(pristine, tree)
    (tree / m.file).write_text(mutated)
    slow, missing_slow = present_tests(pristine, m.slow)
    missing += missing_slow
    stages = [(tests, marker)] + ([(slow, "")] if slow else [])
    t0 = time.monotonic()
    try:
        for stage, (paths, mark) in enumerate(stages):
            code, tail = _run_pytest(tree, paths, timeout, mark)
            where = " (by the slow oracles)" if stage else ""
            if code is None:
                return Result(
                    m.id, m.file, "timeout", time.monotonic() - t0, f"no result after {timeout:g} s"
                )
            if code in (1, 2):  # failures, or an import / collection error the mutant caused
                last = tail.splitlines()[-1] if tail else ""
                return Result(m.id, m.file, "killed", time.monotonic() - t0, last + where)
            if code != 0:
                return Result(
                    m.id, m.file, "error", time.monotonic() - t0, f"pytest exit {code}: {tail}"
                )
    finally:
        shutil.rmtree(tree, ignore_errors=True)
    note = f"tests not in this tree: {missing}" if missing else ""
    return Result(m.id, m.file, "survived", time.monotonic() - t0, note)


def kill_rate(results: Sequence[Result]) -> tuple[int, int, float]:
    """(killed incl. timeouts, survived, killed / (killed + survived)); nan if none ran."""
    killed = sum(r.status in ("killed", "timeout") for r in results)
    survived = sum(r.status == "survived" for r in results)
    n = killed + survived
    return killed, survived, (killed / n if n else float("nan"))


def _table(mutants: Sequence[Mutant]) -> str:
    rows = [f"{m.id:28s} {m.file:36s} {m.why}" for m in mutants]
    return "\n".join(rows)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tree", type=Path, default=REPO, help="source tree (default: this repo)")
    ap.add_argument("--rev", help="take the tree (code and tests) from this git revision")
    ap.add_argument("--only", help="comma-separated mutant ids")
    ap.add_argument("--timeout", type=float, default=DEFAULT_TIMEOUT_S, help="per mutant [s]")
    ap.add_argument("--marker", default="not slow", help='pytest -m expression ("" for all)')
    ap.add_argument("--json", type=Path, help="write the results here")
    ap.add_argument("--list", action="store_true", help="print the table and exit")
    ap.add_argument("--no-baseline", action="store_true", help="skip the unmutated run")
    args = ap.parse_args(argv)
    mutants: Sequence[Mutant] = MUTANTS
    if args.only:
        want = [s.strip() for s in args.only.split(",") if s.strip()]
        known = {m.id for m in MUTANTS}
        unknown = [w for w in want if w not in known]
        if unknown:
            print(f"mutation: unknown mutant ids: {', '.join(unknown)}", file=sys.stderr)
            return 2
        mutants = [m for m in MUTANTS if m.id in want]
    if args.list:
        print(_table(mutants))
        return 0
    t_start = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="mutation-") as tmp:
        pristine = export_tree(args.tree, Path(tmp) / "pristine", args.rev)
        work = Path(tmp) / "work"
        work.mkdir()
        if not args.no_baseline:
            union = sorted({t for m in mutants for t in m.tests})
            union_slow = sorted({t for m in mutants for t in m.slow})
            have, _ = present_tests(pristine, union)
            have_slow, _ = present_tests(pristine, union_slow)
            base = work / "baseline"
            shutil.copytree(pristine, base)
            for paths, mark in ((have, args.marker), (have_slow, "")):
                code, tail = (
                    (0, "") if not paths else _run_pytest(base, paths, 4 * args.timeout, mark)
                )
                if code != 0:
                    print(
                        f"mutation: the unmutated tests fail (exit {code}):\n{tail}",
                        file=sys.stderr,
                    )
                    return 2
            shutil.rmtree(base, ignore_errors=True)
            print(
                f"baseline: {len(have)} + {len(have_slow)} slow test paths pass unmutated",
                flush=True,
            )
        results = []
        for m in mutants:
            r = run_mutant(pristine, work, m, args.timeout, args.marker)
            results.append(r)
            print(f"{r.status:9s} {r.seconds:7.1f} s  {m.id:28s} {r.detail}", flush=True)
    killed, survived, rate = kill_rate(results)
    other = [r for r in results if r.status not in ("killed", "timeout", "survived")]
    total = time.monotonic() - t_start
    print(
        f"\nkilled {killed}, survived {survived}, kill rate {rate:.1%}; "
        f"not counted: {len(other)} ({', '.join(f'{r.id}: {r.status}' for r in other) or '-'}); "
        f"{total:.0f} s"
    )
    survivors = [r.id for r in results if r.status == "survived"]
    if survivors:
        print("survivors: " + ", ".join(survivors))
    if args.json:
        args.json.write_text(
            json.dumps(
                {
                    "rev": args.rev,
                    "killed": killed,
                    "survived": survived,
                    "kill_rate": rate,
                    "seconds": total,
                    "results": [asdict(r) for r in results],
                },
                indent=1,
            )
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
