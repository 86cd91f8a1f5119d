"""Hostile input to `planner batch`: scene names that would leave `--out`, scenes that fail to
load in any position, reruns, an interrupted batch and a full disk (issue 30, items 1, 3, 5).

The scenes are planned by a stand-in (`_fake_plan`, a worker-side function writing a plan's
set) where the test is about the folders, not the planning: a batch then takes the pool's
start-up, a few seconds.
"""

from __future__ import annotations

import csv
import errno
import io
import json
from pathlib import Path

import pytest

from planner.app import batch as batch_mod
from planner.app.batch import MAX_FOLDER_NAME, folder_names, run_batch
from planner.app.batch.jobs import SceneJob, SceneRow, Status
from planner.app.cli import main
from planner.app.outputs.atomic import LOCK_NAME, TMP_PREFIX, AtomicFiles
from planner.errors import OutputError

GOOD = "robot: {self_collision: false}\n"  # loads; `_fake_plan` plans it


def _fake_plan(job: SceneJob) -> SceneRow:
    """A worker's plan of one scene: the set `plan` writes (trajectory last but one)."""
    from planner.app.outputs import output_names, prepare_out_dir, release_out_dir

    folder = prepare_out_dir(Path(job.out_dir))
    try:
        with AtomicFiles(folder, replaces=output_names(folder)) as files:
            files.path("trajectory.csv").write_text(f"t\n0 # {job.scene}\n")
            files.path("summary.json").write_text('{"success": true}\n')
            files.commit()
    finally:
        release_out_dir(folder)
    return SceneRow(job.scene, folder.name, Status.PLANNED, gc=(1, 1, 1), planning_time_s=0.1,
                    duration_s=1.0, min_clearance_m=0.1)  # fmt: skip


def _rows(out: Path) -> list[dict[str, str]]:
    with (out / "results.csv").open() as fh:
        return list(csv.DictReader(fh))


def _listing(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


def test_folder_names_are_plain_unique_children() -> None:
    """Item 1: no stem leaves the batch folder, hides, or takes the batch's own files."""
    scenes = ["d/...yaml", "d/..yaml", "d/.yaml", "d/results.csv.yaml", "d/RESULTS.JSON.yaml",
              "x/s.yaml", "y/s.yaml", "d/a\x1b[31mb.yaml", "d/\udcff.yaml", "d/.planner.lock.yaml",
              "d/" + "n" * 250 + ".yaml", "d/.hidden.yaml", "d/t .yaml"]  # fmt: skip
    names = folder_names(scenes)
    assert len({n.lower() for n in names}) == len(names), names
    for n in names:
        assert n == Path(n).name and n not in ("", ".", "..") and not n.startswith("."), n
        assert n.isascii() and n.isprintable() and len(n) <= MAX_FOLDER_NAME + 4, n
        assert n.lower() not in ("results.csv", "results.json"), n
    assert names[5:7] == ["s", "s-2"]  # same stem, different folders
    assert names[7] == "a__31mb" and names[11] == "hidden"


def test_batch_writes_nothing_outside_out(tmp_path: Path) -> None:
    """Item 1 end to end: `...yaml` and `..yaml` next to the batch folder's parent files."""
    d = tmp_path / "d"
    d.mkdir()
    (d / "summary.json").write_text("the user's own\n")
    (d / "trajectory.csv").write_text("the user's own\n")
    scenes = [d / "...yaml", d / "..yaml", d / "results.csv.yaml", d / "s.yaml"]
    (d / "sub").mkdir()
    scenes.append(d / "sub" / "s.yaml")
    for s in scenes:
        s.write_text(GOOD)
    before = {p: p.read_bytes() for p in d.rglob("*") if p.is_file()}
    res = run_batch(scenes, d / "b", workers=1, plan=_fake_plan)
    assert res.exit_code == 0, res.rows
    for p, data in before.items():
        assert p.read_bytes() == data, p
    folders = [r.folder for r in res.rows]
    assert folders == ["scene", "scene-2", "scene_results.csv", "s", "s-2"], folders
    top = sorted(p.name for p in (d / "b").iterdir())
    assert top == sorted([*folders, "results.csv", "results.json"]), top
    for name in folders:
        assert sorted(p.name for p in (d / "b" / name).iterdir()) == [
            "summary.json", "trajectory.csv"]  # fmt: skip
    assert [r["folder"] for r in _rows(d / "b")] == folders


def _hostile_scenes(d: Path) -> dict[str, str]:
    return {
        "seed5000": "planner: {seed: " + "9" * 5000 + "}\n",  # over Python's 4,300 digits
        "margin400": "robot: {margin: " + "9" * 400 + "}\n",  # beyond a float
        "missing": "",  # no file
        "octal": "planner: {seed: 010}\n",
        "syntax": "robot: {urdf: [\n",
    }


@pytest.mark.parametrize("position", ["first", "middle", "last"])
def test_bad_scenes_anywhere_sink_nothing(tmp_path: Path, position: str) -> None:
    """Item 5: bad scenes before, between or after the good ones: every good scene planned,
    every row at its own index, results.csv written, exit 3."""
    d = tmp_path / "d"
    d.mkdir()
    bad = []
    for name, text in _hostile_scenes(d).items():
        if text:
            (d / f"{name}.yaml").write_text(text)
        bad.append(d / f"{name}.yaml")
    good = []
    for name in ("g1", "g2"):
        (d / f"{name}.yaml").write_text(GOOD)
        good.append(d / f"{name}.yaml")
    scenes = {"first": [*bad, *good], "middle": [good[0], *bad, good[1]],
              "last": [*good, *bad]}[position]  # fmt: skip
    out = tmp_path / "b"
    res = run_batch(scenes, out, workers=1, plan=_fake_plan)
    assert res.exit_code == 3
    for scene, row in zip(scenes, res.rows, strict=True):
        assert row.scene == str(scene) and row.folder == scene.stem
        if scene in good:
            assert row.status is Status.PLANNED, row
            assert (out / row.folder / "trajectory.csv").read_text().endswith(f"# {scene}\n")
        else:
            assert row.status is Status.BAD_INPUT, row
            summary = json.loads((out / row.folder / "summary.json").read_text())
            assert summary["success"] is False and summary["reason"] == row.reason
            assert not (out / row.folder / "trajectory.csv").exists()
    reasons = {r.folder: r.reason for r in res.rows}
    assert "an integer of 5,000 digits (at most 100)" in reasons["seed5000"]
    assert "an integer of 400 digits (at most 100)" in reasons["margin400"]
    assert "planner.seed: expected an integer, got '010' (a leading zero" in reasons["octal"]
    assert [(r["folder"], r["status"]) for r in _rows(out)] == [
        (r.folder, r.status.value) for r in res.rows
    ]


def test_a_bug_while_loading_one_scene_is_its_row(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Item 5, the net under it: an unexpected error loading one scene fails that row only."""
    import planner.app.scene as scene_mod

    real = scene_mod.load_scene

    def load(path: object) -> object:
        if Path(str(path)).name == "buggy.yaml":
            raise ValueError("Exceeds the limit (4300 digits) for integer string conversion")
        return real(path)  # type: ignore[arg-type]

    monkeypatch.setattr(scene_mod, "load_scene", load)
    for name in ("buggy", "good"):
        (tmp_path / f"{name}.yaml").write_text(GOOD)
    scenes = [tmp_path / "buggy.yaml", tmp_path / "good.yaml"]
    res = run_batch(scenes, tmp_path / "b", workers=1, plan=_fake_plan)
    assert [r.status for r in res.rows] == [Status.FAILED, Status.PLANNED]
    assert res.rows[0].reason.startswith("ValueError: Exceeds the limit")
    assert (tmp_path / "b" / "results.csv").is_file()


def test_rerun_never_shows_an_old_results_table(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Item 3: a rerun interrupted after its first scene leaves no results.csv of the earlier
    batch next to its new folders; scene folders hold their old set or their new one."""
    for name in ("a", "b"):
        (tmp_path / f"{name}.yaml").write_text(GOOD)
    scenes = [tmp_path / "a.yaml", tmp_path / "b.yaml"]
    out = tmp_path / "out"
    run_batch(scenes, out, workers=1, plan=_fake_plan)
    assert len(_rows(out)) == 2
    (out / "a" / "trajectory.csv").write_text("the earlier batch's\n")
    (out / "b" / "trajectory.csv").write_text("the earlier batch's\n")

    def interrupt(row: SceneRow, n: int, total: int) -> None:
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_batch(scenes, out, workers=1, plan=_fake_plan, on_done=interrupt)
    assert not (out / "results.csv").exists() and not (out / "results.json").exists()
    texts = {(out / n / "trajectory.csv").read_text() for n in ("a", "b")}
    assert texts <= {"the earlier batch's\n", f"t\n0 # {scenes[0]}\n", f"t\n0 # {scenes[1]}\n"}
    left = [p for p in out.rglob("*") if p.name.startswith(TMP_PREFIX) or p.name == LOCK_NAME]
    assert left == []


def test_results_table_is_atomic_on_a_full_disk(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Item 3 and 9: a disk full while results.csv is written: exit 2, one line naming the
    file, neither results.csv nor results.json (not a table of 0 rows), no temporary file."""
    (tmp_path / "a.yaml").write_text(GOOD)
    real = batch_mod._write_tables

    def full(result: object, csv_path: Path, json_path: Path) -> None:
        real(result, csv_path, json_path)  # type: ignore[arg-type]
        raise OSError(errno.ENOSPC, "No space left on device", str(json_path))

    monkeypatch.setattr(batch_mod, "_write_tables", full)
    with pytest.raises(OutputError, match="No space left on device"):
        run_batch([tmp_path / "a.yaml"], tmp_path / "b", workers=1, plan=_fake_plan)
    names = sorted(p.name for p in (tmp_path / "b").iterdir())
    assert names == ["a"], names


@pytest.mark.parametrize(
    ("setup", "needle"),
    [
        ("file", "exists and is not a folder"),
        ("proc", "cannot create folder"),
        ("long", "cannot create folder"),
        ("readonly", "cannot write in"),
        ("results-folder", "is a folder, expected a file name"),
        ("empty", "--out: expected a folder, got an empty name"),
    ],
)
def test_unusable_batch_folder_is_one_line(tmp_path: Path, setup: str, needle: str) -> None:
    """Item 9: `batch --out` a file, under /proc, a 300-character name, read-only (as root, where
    chmod does not stop a write: sysfs's /sys/kernel, which refuses root too), or with a folder
    named results.csv: exit 2, one line, no scene planned."""
    import os

    (tmp_path / "a.yaml").write_text(GOOD)
    out: Path | str = {"file": tmp_path / "f", "proc": Path("/proc/planner-batch"),
           "long": tmp_path / ("x" * 300), "readonly": tmp_path / "ro",
           "results-folder": tmp_path / "rf", "empty": ""}[setup]  # fmt: skip
    if setup == "file":
        Path(out).write_text("x")
    if setup == "readonly":
        Path(out).mkdir()
        Path(out).chmod(0o555)
        if os.access(out, os.W_OK):  # root: a folder no one may write in, not even root
            Path(out).chmod(0o755)
            out = Path("/sys/kernel")
            if not out.is_dir():
                pytest.skip("running as root, and no /sys/kernel to stand for a read-only folder")
    if setup == "results-folder":
        (Path(out) / "results.csv").mkdir(parents=True)
    err = io.StringIO()
    code = main(["batch", str(tmp_path / "a.yaml"), "--out", str(out)], out=io.StringIO(), err=err)
    assert code == 2, err.getvalue()
    text = err.getvalue()
    assert text.count("\n") == 1 and needle in text and "Traceback" not in text, text
    if setup == "readonly" and Path(out).is_relative_to(tmp_path):
        Path(out).chmod(0o755)


def test_a_file_where_a_scene_folder_goes_is_its_row(tmp_path: Path) -> None:
    """Item 9: `out/a` is a file: scene a is a bad-input row naming it, b is planned."""
    for name in ("a", "b"):
        (tmp_path / f"{name}.yaml").write_text(GOOD)
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "a").write_text("not a folder")
    scenes = [tmp_path / "a.yaml", tmp_path / "b.yaml"]
    res = run_batch(scenes, tmp_path / "out", workers=1, plan=_fake_plan)
    assert [r.status for r in res.rows] == [Status.BAD_INPUT, Status.PLANNED]
    assert "exists and is not a folder" in res.rows[0].reason
    assert (tmp_path / "out" / "a").read_text() == "not a folder"


def _closed_port() -> int:
    """A local port nothing listens on (bound, then released)."""
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.mark.parametrize(
    ("address", "needle"),
    [
        ("127.0.0.1:{port}", "cannot connect (Connection refused)"),
        ("ray://127.0.0.1:{port}", "cannot connect (Connection refused)"),
        ("127.0.0.1:0", "the port must be in 1-65535, got 0"),
        ("127.0.0.1:99999", "the port must be in 1-65535, got 99999"),
        ("nohost.invalid:6379", "cannot connect (unknown host 'nohost.invalid')"),
    ],
)
def test_unreachable_ray_is_refused_before_any_scene(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, address: str, needle: str
) -> None:
    """Item 7: exit 2, one line, no scene folder; Ray itself is never asked (a stand-in
    replaces it: Ray retries an unreachable head for minutes)."""
    monkeypatch.setattr(batch_mod, "import_ray", lambda: None)
    (tmp_path / "a.yaml").write_text(GOOD)
    address = address.format(port=_closed_port())
    err = io.StringIO()
    argv = ["batch", str(tmp_path / "a.yaml"), "--out", str(tmp_path / "b"), "--ray", address]
    code = main(argv, out=io.StringIO(), err=err)
    assert code == 2, err.getvalue()
    assert err.getvalue() == f"planner: error: --ray {address}: {needle}\n"
    assert not (tmp_path / "b").exists()


def test_silent_ray_head_is_refused_within_the_bound(monkeypatch: pytest.MonkeyPatch) -> None:
    """Item 7: a head that never answers: the wait is bounded by RAY_CONNECT_TIMEOUT_S (the
    connection attempt is given that timeout; a resolver that hangs is abandoned after it)."""
    import socket
    import threading

    from planner.app.batch import runner as batch_runner
    from planner.errors import PlannerError

    seen: list[float] = []
    release = threading.Event()

    def silent(addr: object, timeout: float) -> None:
        seen.append(timeout)
        release.wait(30)  # a resolver or SYN that never answers
        raise TimeoutError("timed out")

    monkeypatch.setattr(socket, "create_connection", silent)
    try:
        with pytest.raises(PlannerError, match=r"no answer within 0.2 s"):
            batch_runner.reach_ray_address("10.0.0.1:6379", timeout=0.2)
    finally:
        release.set()
    assert seen == [0.2]
    assert batch_runner.RAY_CONNECT_TIMEOUT_S <= 5.0
