"""`planner batch`: shipped scenes plus a blocked and a malformed one, locally and on a Ray head.

The Ray head is started once for the module (``ray.init`` in a subprocess on 127.0.0.1, two
CPUs: its start-up takes several seconds) and shut down at the end; the test checks that every
process it had started is gone.
"""

from __future__ import annotations

import csv
import io
import json
import os
import signal
import subprocess
import sys
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
import yaml
from ray_head import LOOPBACK  # type: ignore[import-not-found]
from ray_head import ray_head as start_ray_head

from planner.app.batch import CSV_COLUMNS, folder_names, run_batch
from planner.app.batch.jobs import SceneJob, SceneRow, Status, models_for, plan_job
from planner.app.cli import main
from planner.app.pipeline import plan_scene
from planner.app.scene import load_scene

REPO = Path(__file__).resolve().parents[2]
#: The fast shipped scenes (the others take 10-20 s each on 2 shared cores).
SHIPPED = [REPO / "configs" / "scenes" / f"{n}.yaml" for n in ("paper_fig27", "mesh_bin")]
HERE = str(Path(__file__).resolve().parent)


@pytest.fixture(scope="module")
def scenes(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    """The fast shipped scenes, a blocked one (a ball on the tool path) and a malformed one."""
    d = tmp_path_factory.mktemp("scenes")
    data = yaml.safe_load(SHIPPED[0].read_text())
    ball = {"name": "block", "type": "sphere", "radius": 0.08, "pose": {"xyz": [0.5, -0.2, 0.56]}}
    data["obstacles"].append(ball)
    data["planner"]["time_limit"] = 1.0
    blocked = d / "blocked.yaml"
    blocked.write_text(yaml.safe_dump(data))
    malformed = d / "malformed.yaml"
    malformed.write_text("robot: {urdf: iiwa14\nobstacles: [\n")
    return [*SHIPPED, blocked, malformed]


class _Terminal(io.StringIO):
    """A stderr that says it is a terminal (the progress bar is drawn on terminals only)."""

    def isatty(self) -> bool:
        return True


def _batch(argv: list[str], *, tty: bool = False) -> tuple[int, str, str]:
    out, err = io.StringIO(), _Terminal() if tty else io.StringIO()
    code = main(["batch", *argv], out=out, err=err)
    return code, out.getvalue(), err.getvalue()


def _csv_rows(out: Path) -> list[dict[str, str]]:
    with (out / "results.csv").open() as fh:
        reader = csv.DictReader(fh)
        assert tuple(reader.fieldnames or ()) == CSV_COLUMNS
        return list(reader)


def _key(rows: list[dict[str, str]]) -> list[tuple[str, str, str, str]]:
    return [(r["folder"], r["status"], r["gc"], r["duration_s"]) for r in rows]


@pytest.fixture(scope="module")
def local(scenes: list[Path], tmp_path_factory: pytest.TempPathFactory) -> tuple[int, Path, str]:
    out = tmp_path_factory.mktemp("local")
    argv = [*map(str, scenes), "--out", str(out), "--workers", "2", "--no-plots", "--no-view"]
    code, stdout, err = _batch(argv, tty=True)
    return code, out, stdout + err


# ----------------------------------------------------------------------------- the Ray head
@pytest.fixture(scope="module")
def ray_head(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    if "ray" in sys.modules and sys.modules["ray"] is not None and os.environ.get(LOOPBACK) != "0":
        raise RuntimeError("Ray was imported before the test could keep it on 127.0.0.1")
    log = tmp_path_factory.mktemp("ray") / "head.log"
    with start_ray_head(log, os.pathsep.join([HERE, str(REPO)])) as address:
        pytest.importorskip(
            "ray", reason="the cluster extra (pip install '.[cluster]') is required"
        )
        assert address.startswith("127.0.0.1:"), address
        yield address


# -------------------------------------------------------------------------------- the tests
def test_local_batch_plans_scenes_and_reports_failures(
    local: tuple[int, Path, str], scenes: list[Path]
) -> None:
    code, out, text = local
    assert code == 3, text
    assert "\r4/4 " in text and "[" + "#" * 30 + "] 100.0%" in text  # the progress bar
    assert "2/4 planned" in text
    rows = _csv_rows(out)
    assert [r["scene"] for r in rows] == [str(s) for s in scenes]
    by = {r["folder"]: r for r in rows}
    # Oracle for the planned rows: the scene's own plan in this process (same seed).
    direct = plan_scene(load_scene(SHIPPED[0]), plots=False).summary()
    fig = by["paper_fig27"]
    assert (fig["status"], fig["success"]) == ("planned", "True")
    assert fig["gc"] == " ".join(map(str, direct["gc"])) == "1 1 -1"  # the scene's fixed gc
    assert float(fig["duration_s"]) == pytest.approx(direct["duration_s"], abs=1e-9)
    assert by["mesh_bin"]["status"] == "planned"
    for name in ("paper_fig27", "mesh_bin"):
        traj = (out / name / "trajectory.csv").read_text().splitlines()
        assert traj[0].startswith("t,s,psi,q1") and len(traj) > 10
        assert json.loads((out / name / "summary.json").read_text())["success"] is True
    assert by["blocked"]["status"] == "no plan"
    assert "collision with block" in by["blocked"]["reason"]
    assert by["malformed"]["status"] == "bad input"
    assert "YAML" in by["malformed"]["reason"] and "malformed.yaml" in by["malformed"]["reason"]
    failed = json.loads((out / "malformed" / "summary.json").read_text())
    assert failed == {"success": False, "status": "bad input", "reason": by["malformed"]["reason"]}
    js = json.loads((out / "results.json").read_text())
    assert js["exit_code"] == 3 and js["planned"] == 2 and js["total"] == 4
    assert [s["folder"] for s in js["scenes"]] == [r["folder"] for r in rows]
    assert js["scenes"][0]["gc"] == [1, 1, -1]


def test_ray_batch_gives_the_local_results(
    local: tuple[int, Path, str], scenes: list[Path], ray_head: str, tmp_path: Path
) -> None:
    code, stdout, err = _batch(
        [*map(str, scenes), "--out", str(tmp_path), "--ray", ray_head, "--no-plots", "--no-view"]
    )
    assert code == 3, stdout + err
    assert err == ""  # no progress bar when stderr is not a terminal, and no Ray chatter
    assert _key(_csv_rows(tmp_path)) == _key(_csv_rows(local[1]))
    assert json.loads((tmp_path / "results.json").read_text())["executor"] == f"ray {ray_head}"


def _plan_or_die(job: SceneJob) -> SceneRow:
    """Plan the job, except that the worker planning `victim.yaml` is killed (SIGKILL)."""
    if Path(job.path).name == "victim.yaml":
        os.kill(os.getpid(), signal.SIGKILL)
    return plan_job(job)


@pytest.mark.parametrize("executor", ["local", "ray"])
def test_a_killed_worker_loses_only_its_scene(
    executor: str, request: pytest.FixtureRequest, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    victim = tmp_path / "victim.yaml"
    victim.write_text(SHIPPED[0].read_text())
    # Locally the pool replaces the killed worker and plans the third scene; on Ray (whose
    # workers start per connection, several seconds each) two scenes show the same.
    scenes = [SHIPPED[0], victim, SHIPPED[0]]
    kw: dict[str, object] = {"workers": 2}
    if executor == "ray":
        scenes = scenes[:2]
        kw = {"ray_address": request.getfixturevalue("ray_head")}
        # The Ray workers import this module (for _plan_or_die) through the job's PYTHONPATH.
        monkeypatch.setenv("PYTHONPATH", os.pathsep.join([HERE, os.environ.get("PYTHONPATH", "")]))
    res = run_batch(scenes, tmp_path / "out", plots=False, view=False, plan=_plan_or_die, **kw)  # type: ignore[arg-type]
    rows = res.rows
    assert [r.folder for r in rows] == ["paper_fig27", "victim", "paper_fig27-2"][: len(scenes)]
    assert rows[1].status is Status.FAILED and "worker process died" in rows[1].reason
    assert not rows[1].success
    for r in (rows[0], *rows[2:]):
        assert r.status is Status.PLANNED and r.gc == (1, 1, -1)
        assert (tmp_path / "out" / r.folder / "trajectory.csv").is_file()
    assert res.exit_code == 3
    assert _csv_rows(tmp_path / "out")[1]["status"] == "failed"


def test_folder_names_are_unique_for_equal_file_names() -> None:
    names = folder_names(["a/s.yaml", "b/s.yaml", "s-2.yaml", "c/S.yaml", "t.yaml"])
    assert names == ["s", "s-2", "s-2-2", "S-3", "t"]
    assert len({n.lower() for n in names}) == len(names)


def test_models_are_built_once_per_worker(scenes: list[Path]) -> None:
    a, same, blocked = (load_scene(p) for p in (scenes[0], scenes[0], scenes[2]))
    robot, collision = models_for(a)
    assert models_for(same) == (robot, collision)  # a second load of the file: reused
    robot_b, collision_b = models_for(blocked)  # same robot, one more obstacle
    assert robot_b is robot and collision_b is not collision


def test_missing_ray_is_bad_input(
    scenes: list[Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` raises ImportError
    code, _, err = _batch([str(scenes[0]), "--out", str(tmp_path), "--ray", "auto"])
    assert code == 2
    assert err.strip() == (
        "planner: error: --ray: Ray is not installed; install the cluster extra: "
        "pip install 'planner[cluster]'"
    )


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--ray", "nohost"], "--ray: expected auto, ray://HOST:PORT or HOST:PORT, got 'nohost'"),
        (["--workers", "0"], "--workers: expected at least 1, got 0"),
    ],
)
def test_bad_options_exit_2(
    argv: list[str], message: str, scenes: list[Path], tmp_path: Path
) -> None:
    code, _, err = _batch([str(scenes[0]), "--out", str(tmp_path), *argv])
    assert code == 2 and err.strip() == f"planner: error: {message}"


def test_only_bad_scenes_exit_2(scenes: list[Path], tmp_path: Path) -> None:
    code, stdout, _ = _batch([str(scenes[3]), str(tmp_path / "nope.yaml"), "--out", str(tmp_path)])
    assert code == 2
    rows = _csv_rows(tmp_path)
    assert [(r["folder"], r["status"]) for r in rows] == [
        ("malformed", "bad input"),
        ("nope", "bad input"),
    ]
    assert rows[1]["reason"] == f"file not found: {tmp_path / 'nope.yaml'}"
    assert "0/2 planned" in stdout


#: Keys of summary.json that measure the run, not the plan (times; where the files went).
_RUN_KEYS = ("planning_time_s", "stage_times_s", "files")


def _plan_summary(folder: Path) -> dict[str, object]:
    s = json.loads((folder / "summary.json").read_text())
    for seg in s.get("segments", []):
        for key in _RUN_KEYS:
            seg.pop(key, None)
    return {k: v for k, v in s.items() if k not in _RUN_KEYS}


def _cli(*argv: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    """The installed command in a fresh process (as a user runs it)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    if "PYTHONPATH" in os.environ:  # a checkout under test, not the installed package
        env["PYTHONPATH"] = os.environ["PYTHONPATH"]
    return subprocess.run(
        [sys.executable, "-m", "planner", *argv], cwd=cwd, capture_output=True, text=True, env=env
    )


@pytest.mark.slow
def test_batch_of_every_shipped_scene_equals_plan(tmp_path: Path) -> None:
    """Every shipped scene: batch plans it, into the files and summary `planner plan` writes.

    Both run in fresh processes, one scene each: coal's distances differ in the last digits
    (~1e-11 m) with the queries made earlier in a process (see docs/reliability.md), which can
    tip the margin objective between two near-equal paths; a batch worker that planned another
    scene first is such a process. The batch of all scenes together must plan every one.
    """
    objective = None
    shipped = sorted((REPO / "configs" / "scenes").glob("*.yaml"))
    assert len(shipped) >= 7
    extra = ["--objective", objective] if objective else []
    every = _cli("batch", *map(str, shipped), "--out", "all", "--workers", "2", "--no-view",
                 *extra, cwd=tmp_path)  # fmt: skip
    assert every.returncode == 0, every.stdout + every.stderr
    assert f"{len(shipped)}/{len(shipped)} planned" in every.stdout
    rows = {r["folder"]: r for r in _csv_rows(tmp_path / "all")}

    def both(scene: Path) -> tuple[Path, Path, subprocess.CompletedProcess[str], ...]:
        one, b = tmp_path / "plan" / scene.stem, tmp_path / "b" / scene.stem
        return (one, b,
                _cli("plan", str(scene), "--out", str(one), *extra, cwd=tmp_path),
                _cli("batch", str(scene), "--out", str(b), "--workers", "1", *extra,
                     cwd=tmp_path))  # fmt: skip

    with ThreadPoolExecutor(2) as pool:  # each process alone, two at a time (2 cores)
        runs = list(pool.map(both, shipped))
    for scene, (one, b, planned, batched) in zip(shipped, runs, strict=True):
        assert planned.returncode == 0, planned.stderr
        assert batched.returncode == 0, batched.stderr
        folder = b / scene.stem
        assert sorted(p.name for p in folder.iterdir()) == sorted(p.name for p in one.iterdir())
        assert "scene.html" in {p.name for p in folder.iterdir()}
        assert _plan_summary(folder) == _plan_summary(one), scene.stem
        summary = _plan_summary(one)
        row = _csv_rows(b)[0]
        assert row["gc"] == " ".join(map(str, summary["gc"]))  # type: ignore[call-overload]
        value = (summary.get("objective") or {}).get("value")  # type: ignore[attr-defined]
        assert row["objective"] == ("" if value is None else str(value)), scene.stem
        assert rows[scene.stem]["status"] == "planned", scene.stem
        assert rows[scene.stem]["gc"] == row["gc"], scene.stem


@pytest.mark.slow
def test_batch_of_every_shipped_scene_with_the_feasible_objective(tmp_path: Path) -> None:
    """`--objective feasible` in batch as in plan (it crashed on the value the objective lacks)."""
    shipped = sorted((REPO / "configs" / "scenes").glob("*.yaml"))
    code, stdout, err = _batch([*map(str, shipped), "--out", str(tmp_path), "--workers", "2",
                                "--objective", "feasible", "--no-view"])  # fmt: skip
    assert code == 0, stdout + err
    for row in _csv_rows(tmp_path):
        assert row["status"] == "planned" and row["objective"] == "", row
        summary = json.loads((tmp_path / row["folder"] / "summary.json").read_text())
        if summary["objective"]:  # tasks with a path
            assert summary["objective"]["type"] == "feasible", row


def test_failed_scene_keeps_no_old_trajectory(scenes: list[Path], tmp_path: Path) -> None:
    """A scene that planned in an earlier batch and fails now: summary and pictures, no
    trajectory (the old run's trajectory.csv and joints.png are gone)."""
    out = tmp_path / "b"
    good = tmp_path / "noplan.yaml"
    good.write_text(SHIPPED[0].read_text())
    assert _batch([str(good), "--out", str(out), "--no-view"])[0] == 0
    assert (out / "noplan" / "trajectory.csv").is_file()
    good.write_text(scenes[2].read_text())  # the blocked scene, under the same name
    code, stdout, err = _batch([str(good), "--out", str(out)])
    assert code == 3, stdout + err
    names = {p.name for p in (out / "noplan").iterdir()}
    assert "trajectory.csv" not in names and "joints.png" not in names, names
    assert {"summary.json", "feasibility_map.png", "scene.html"} <= names, names
    summary = json.loads((out / "noplan" / "summary.json").read_text())
    assert summary["success"] is False and "collision with block" in summary["reason"]


def test_debug_shows_the_traceback_of_a_bug(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """--debug: an unexpected error in a scene prints its traceback (the batch still ends)."""
    import planner.app.plan_folder as plan_folder

    def broken(*args: object, **kw: object) -> object:
        raise KeyError("value")

    monkeypatch.setattr(plan_folder, "plan_into_folder", broken)
    row = plan_job(SceneJob(0, "x", str(SHIPPED[0]), str(tmp_path / "x"), debug=True))
    assert row.status is Status.FAILED and row.reason == "KeyError: 'value'"
    assert "Traceback (most recent call last)" in row.traceback and "broken" in row.traceback
    assert "traceback" not in row.to_dict()
    quiet = plan_job(SceneJob(0, "x", str(SHIPPED[0]), str(tmp_path / "y")))
    assert quiet.traceback == "" and quiet.status is Status.FAILED
