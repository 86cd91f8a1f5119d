"""scripts/bench_compare.py: the --quick run (CI), its outputs, and the suite parser."""

from __future__ import annotations

import csv
import importlib.util
import math
import os
import subprocess
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest
from bench.suite import PEER_METHODS

from planner.errors import SceneError

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "scripts" / "bench_compare.py"
SUITE = REPO / "configs" / "benchmarks" / "default.yaml"
REQUIRED = ("method", "task", "seed", "success")


def _load_script() -> ModuleType:
    spec = importlib.util.spec_from_file_location("bench_compare", SCRIPT)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules["bench_compare"] = mod
    spec.loader.exec_module(mod)
    return mod


bc = _load_script()


@pytest.fixture(scope="module")
def quick_run(
    tmp_path_factory: pytest.TempPathFactory,
) -> tuple[Path, subprocess.CompletedProcess[str]]:
    out = tmp_path_factory.mktemp("bench")
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), "--quick", "--workers", "2", "--out", str(out)],
        capture_output=True,
        text=True,
        env=env,
        timeout=900,  # a guard against a hang, not a speed budget (that failed under load)
        check=False,
    )
    return out, proc


def _rows(out: Path) -> list[dict[str, str]]:
    with (out / "results.csv").open() as fh:
        return list(csv.DictReader(fh))


def test_quick_run_succeeds_with_clean_output(
    quick_run: tuple[Path, subprocess.CompletedProcess[str]],
) -> None:
    out, proc = quick_run
    assert proc.returncode == 0, proc.stderr[-2000:]
    noise = [
        w
        for w in ("Traceback", "leaked", "Warning", "WARNING", "nanobind", "bench_compare:")
        if w in proc.stderr + proc.stdout
    ]
    assert not noise, (noise, proc.stderr[-2000:])
    assert "runs" in proc.stdout and "results.csv" in proc.stdout
    for name in (
        "results.csv",
        "results.md",
        "environment.json",
        "success_rate.png",
        "planning_time.png",
        "adjustments.png",
        "goal_adjustments.png",
        "tool_deviation.png",
    ):
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name


def test_quick_csv_columns_coverage_and_numbers(
    quick_run: tuple[Path, subprocess.CompletedProcess[str]],
) -> None:
    out, proc = quick_run
    assert proc.returncode == 0, proc.stderr[-2000:]
    rows = _rows(out)
    with (out / "results.csv").open() as fh:
        header = next(csv.reader(fh))
    assert list(header) == list(bc.COLUMNS)
    assert set(REQUIRED) <= set(header)
    suite, jobs = bc.select(bc.load_suite(SUITE), quick=True)
    skipped = set(PEER_METHODS["pyroboplan"])  # not among the default --peers (a notice says so)
    jobs = [j for j in jobs if j[1] not in skipped]
    assert "pyroboplan peer skipped" in proc.stderr
    # every method attempted every task and seed, exactly once
    got = sorted((r["task"], r["method"], int(r["seed"])) for r in rows)
    assert got == sorted(jobs)
    kinds = {t.name: t.kind for t in suite.tasks}
    for r in rows:
        assert r["kind"] == kinds[r["task"]]
        assert r["success"] in ("true", "false")
        assert not r["reason"].startswith("error"), r
        for col in bc.ALWAYS_NUMERIC:
            assert math.isfinite(float(r[col])), (col, r)
        if r["success"] == "true":
            assert r["reason"] == ""
            for col in bc.SUCCESS_NUMERIC:
                assert math.isfinite(float(r[col])), (col, r)
            assert float(r["min_clearance_mm"]) >= 0.0
            assert float(r["duration_s"]) > 0.0 and float(r["path_fraction"]) == 1.0
            assert int(r["adjustments"]) == (
                int(r["ik_solves"]) + int(r["set_computations"]) + int(r["collision_checks"])
            )
        else:
            assert r["reason"], r  # failures are reported with their reason
            assert r["duration_s"] == ""
        if r["kind"] == "reach":
            assert int(r["goal_adjustments"]) >= 1
            if r["success"] == "true":  # the motion ends on the goal pose
                assert float(r["tool_dev_mm"]) < 0.1


def test_quick_results_match_known_outcomes(
    quick_run: tuple[Path, subprocess.CompletedProcess[str]],
) -> None:
    out, proc = quick_run
    assert proc.returncode == 0, proc.stderr[-2000:]
    rows = {(r["task"], r["method"]): r for r in _rows(out) if r["seed"] == "0"}
    # the arm-angle planner follows every shipped path and keeps the tool on it
    for task in ("default_ellipse", "tabletop_line", "fig27_line", "shelf_line", "bin_line"):
        r = rows[(task, "armangle")]
        assert r["success"] == "true", r
        assert float(r["tool_dev_mm"]) < 0.1
    # a goal no configuration reaches: the exact sets prove it in 8 set computations,
    # the rejection loop exhausts its 1000 attempts
    blocked = {m: r for (t, m), r in rows.items() if t == "shelf_blocked"}
    assert all(r["success"] == "false" for r in blocked.values())
    assert int(blocked["armangle+RRTConnect"]["goal_adjustments"]) == 8
    assert int(blocked["numik+RRTConnect"]["ik_solves"]) == 1000
    # (no wall-clock comparison here: the counts above are the claim; benchmarks measure speed)
    md = (out / "results.md").read_text()
    assert "## Results" in md and "| task | method | success" in md
    assert "python scripts/bench_compare.py --quick" in md


# ------------------------------------------------------------------------------ suite parsing


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "suite.yaml"
    p.write_text(text)
    return p


MINIMAL = f"""
name: t
seeds: 2
tasks:
  - {{name: line, scene: {REPO}/configs/scenes/tabletop.yaml}}
  - name: reach
    scene: {REPO}/configs/scenes/tabletop.yaml
    start: {{q: [0, 0.5, 0, -1.2, 0, 1.0, 0]}}
    goal: {{xyz: [0.5, 0.0, 0.4], rpy: [3.14159, 0, 0]}}
"""


def test_load_suite_and_select(tmp_path: Path) -> None:
    suite = bc.load_suite(_write(tmp_path, MINIMAL))
    assert [t.kind for t in suite.tasks] == ["path", "reach"]
    assert suite.seeds == (0, 1) and suite.baselines.ompl_range == 0.5
    _, jobs = bc.select(suite)
    assert len(jobs) == 2 * (len(bc.PATH_METHODS) + len(bc.REACH_METHODS))
    assert jobs[0][2] == 0 and jobs[-1][2] == 1  # seed-major order
    _, jobs = bc.select(suite, seeds=1, tasks=["reach"], methods=["numik+RRTConnect", "ladder"])
    assert jobs == [("reach", "numik+RRTConnect", 0)]
    default = bc.load_suite(SUITE)
    names = {t.name for t in default.tasks}
    assert {"shelf_blocked", "fig27_reach", "default_ellipse"} <= names
    quick, qjobs = bc.select(default, quick=True)
    assert quick.seeds == (0,) and quick.time_limit < default.time_limit and qjobs


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        ("seeds: 2", "seeds: 0"),
        ("name: t", "name: t\nbogus: 1"),
        ("name: line,", "name: reach,"),
        ("tabletop.yaml}", "missing.yaml}"),
        ("start: {q: [0, 0.5, 0, -1.2, 0, 1.0, 0]}", "start: {q: [0, 0.5]}"),
        ("start: {q: [0, 0.5, 0, -1.2, 0, 1.0, 0]}", "start: {pose: {xyz: [0.5, 0, 0.4]}}"),
    ],
)
def test_load_suite_rejects_bad_fields(tmp_path: Path, edit: str, field: str) -> None:
    text = MINIMAL.replace(edit, field, 1)
    assert text != MINIMAL
    with pytest.raises(SceneError):
        bc.load_suite(_write(tmp_path, text))


def test_main_exit_codes(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert bc.main([str(tmp_path / "nope.yaml"), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("bench_compare: suite: file not found") and "Traceback" not in err
    bad_start = MINIMAL.replace("[0, 0.5, 0, -1.2, 0, 1.0, 0]", "[0, 0, 0, 0, 0, 0, 3.5]")
    assert bc.main([str(_write(tmp_path, bad_start)), "--out", str(tmp_path)]) == 2
    assert "start configuration" in capsys.readouterr().err
    assert (
        bc.main(
            [
                str(_write(tmp_path, MINIMAL)),
                "--methods",
                "ladder",
                "--tasks",
                "reach",
                "--out",
                str(tmp_path),
            ]
        )
        == 2
    )
    assert "no job" in capsys.readouterr().err


def test_summaries_and_markdown_of_synthetic_rows(tmp_path: Path) -> None:
    suite = bc.load_suite(_write(tmp_path, MINIMAL))
    suite, jobs = bc.select(suite, seeds=2, tasks=["line"], methods=["armangle", "greedy"])
    rows: list[dict[str, Any]] = []
    for task, method, seed in jobs:
        ok = method == "armangle" or seed == 0
        row = {c: None for c in bc.COLUMNS}
        row.update(
            method=method,
            task=task,
            kind="path",
            scene="tabletop",
            seed=seed,
            success=ok,
            reason="" if ok else "collision at s = 0.5",
            planning_time_s=1.0 + seed,
            adjustments=10,
            ik_solves=5,
            set_computations=0,
            collision_checks=5,
            coal_queries=50,
            path_fraction=1.0 if ok else 0.5,
        )
        if ok:
            row.update(
                joint_path_length_rad=2.0,
                max_joint_step_rad=0.1,
                tool_dev_mm=0.01,
                tool_dev_rad=1e-5,
                min_clearance_mm=12.0,
                duration_s=1.5,
                waypoints=50,
            )
        rows.append(row)
    summary = bc.summarize(rows, suite)
    by_method = {s["method"]: s for s in summary}
    assert by_method["armangle"]["success"] == 2 and by_method["greedy"]["success"] == 1
    assert by_method["armangle"]["time_median"] == "1.500"
    assert by_method["greedy"]["failures"] == "collision at s = 0.5"
    bc.write_csv(rows, tmp_path / "r.csv")
    back = list(csv.DictReader((tmp_path / "r.csv").open()))
    assert len(back) == 4 and back[0]["success"] in ("true", "false")
    env = bc.environment()
    bc.write_markdown(
        rows, suite, tmp_path / "r.md", command="cmd", env=env, wall_s=60.0, workers=1, plots=[]
    )
    md = (tmp_path / "r.md").read_text()
    assert "| line | armangle | 2/2 |" in md and "greedy: 1 of 2 failed" in md


def test_ray_option_errors_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    suite = str(_write(tmp_path, MINIMAL))
    base = [suite, "--methods", "greedy", "--tasks", "line", "--out", str(tmp_path), "--no-plots"]
    assert bc.main([*base, "--ray", "no-port"]) == 2
    err = capsys.readouterr().err
    assert err.strip() == (
        "bench_compare: --ray: expected auto, ray://HOST:PORT or HOST:PORT, got 'no-port'"
    )
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` raises ImportError
    assert bc.main([*base, "--ray", "auto", "--no-progress"]) == 2
    assert "Ray is not installed" in capsys.readouterr().err
