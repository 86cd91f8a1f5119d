"""`planner batch`: plan many scenes in parallel, one folder each, and a results table."""

from __future__ import annotations

import csv
import dataclasses
import json
import logging
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from planner.app.batch.jobs import SceneJob, SceneRow, Status, init_worker, plan_job, write_failure
from planner.app.batch.runner import (
    ItemOutcome,
    check_ray_address,
    default_workers,
    import_ray,
    reach_ray_address,
    run_items,
)
from planner.app.outputs.atomic import AtomicFiles, prepare_folder, release_folder
from planner.app.outputs.folder import remove_stale_lock
from planner.errors import OutputError, PlannerError

log = logging.getLogger(__name__)

__all__ = [
    "CSV_COLUMNS",
    "BatchResult",
    "SceneRow",
    "Status",
    "folder_names",
    "run_batch",
    "write_results",
]

#: Columns of results.csv (one row per scene, in the order given).
CSV_COLUMNS: tuple[str, ...] = (
    "scene",
    "folder",
    "status",
    "success",
    "gc",
    "planning_time_s",
    "duration_s",
    "min_clearance_m",
    "objective",
    "reason",
)


@dataclass(frozen=True)
class BatchResult:
    """What `run_batch` produced.

    Attributes:
        rows: one per scene, in the order given.
        executor: ``local`` or ``ray ADDRESS``.
        workers: local worker processes (None on Ray).
        wall_time_s: from the first submission to the last result [s].
    """

    rows: tuple[SceneRow, ...]
    executor: str
    workers: int | None
    wall_time_s: float

    @property
    def exit_code(self) -> int:
        """0 if every scene was planned, 3 if some were not, 2 if none was even valid input."""
        if all(r.success for r in self.rows):
            return 0
        if all(r.status is Status.BAD_INPUT for r in self.rows):
            return 2
        return 3


#: Longest scene folder name [characters] (file systems allow 255 bytes; room for ``-N``).
MAX_FOLDER_NAME = 64
#: Names of the batch folder's own files, never a scene folder's (case-insensitive).
_RESERVED = ("results.csv", "results.json")


def _safe_stem(scene: str | Path) -> str:
    """The scene file's stem as a plain folder name: letters, digits, ``-``, ``_`` and inner
    ``.`` kept, anything else (separators, control characters, lone surrogates) ``_``, no
    leading dot (never ``.``, ``..`` or hidden), at most MAX_FOLDER_NAME characters."""
    stem = Path(str(scene)).stem
    chars = [c if (c.isascii() and c.isalnum()) or c in "-_." else "_" for c in stem]
    text = "".join(chars).lstrip(".").rstrip(". ")[:MAX_FOLDER_NAME].rstrip(". ")
    if not text.strip("_") or text.lower() in _RESERVED or text.lower().startswith(".planner"):
        text = f"scene_{text}" if text.strip("_") else "scene"
    return text


def folder_names(scenes: Sequence[str | Path]) -> list[str]:
    """One folder name per scene: the file's stem made safe, ``-2``, ``-3``... on repeats.

    The names are unique (case-insensitively: also on case-insensitive file systems), plain
    (no path separator, never ``.``, ``..``, hidden or the batch's own ``results.csv``), so
    every scene folder is a distinct child of the batch folder; two scenes of the same stem
    from different folders get ``stem`` and ``stem-2``.
    """
    used: set[str] = set()
    names = []
    for s in scenes:
        stem = _safe_stem(s)
        name, k = stem, 1
        while name.lower() in used:
            k += 1
            name = f"{stem}-{k}"
        used.add(name.lower())
        names.append(name)
    return names


def _batch_folder(out: Path) -> Path:
    """The batch folder, created, checked writable and locked (`release_folder` after).

    Raises:
        OutputError: it cannot be created, written or locked (another batch writes there),
            or results.csv/.json is a folder.
    """
    return prepare_folder(out, _RESERVED)


def _check_input(job: SceneJob) -> SceneRow | None:
    """A bad-input row if the scene file is missing or does not parse, else None."""
    from planner.app.scene import load_scene

    folder = Path(job.out_dir).name
    path = Path(job.path)
    if not path.is_file():
        return SceneRow(job.scene, folder, Status.BAD_INPUT, reason=f"file not found: {job.scene}")
    if Path(job.out_dir).exists() and not Path(job.out_dir).is_dir():
        reason = f"--out: {job.out_dir} exists and is not a folder"
        return SceneRow(job.scene, folder, Status.BAD_INPUT, reason=reason)
    try:
        load_scene(path)
    except PlannerError as exc:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        return SceneRow(job.scene, folder, Status.BAD_INPUT, reason=reason)
    except RecursionError:
        return SceneRow(job.scene, folder, Status.BAD_INPUT, reason="nested too deeply to read")
    except MemoryError:
        return SceneRow(job.scene, folder, Status.BAD_INPUT, reason="out of memory reading it")
    except Exception as exc:  # a bug on this scene: its row says so, the others still run
        detail = traceback.format_exc() if job.debug else ""
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
        reason = f"{type(exc).__name__}: {first}"[:300]
        return SceneRow(job.scene, folder, Status.FAILED, reason=reason, traceback=detail)
    return None


def run_batch(
    scenes: Sequence[str | Path],
    out: Path,
    *,
    workers: int | None = None,
    ray_address: str | None = None,
    seed: int | None = None,
    plots: bool = True,
    view: bool = True,
    objective: str | None = None,
    debug: bool = False,
    bag: bool = True,
    on_done: Callable[[SceneRow, int, int], None] | None = None,
    plan: Callable[[SceneJob], SceneRow] = plan_job,
) -> BatchResult:
    """Plan every scene into ``out/<folder>/`` and write ``out/results.csv`` and ``results.json``.

    A scene that does not parse or has no plan is a row, not an error: the others still run.

    Args:
        scenes: scene YAML files.
        out: batch folder (created).
        workers: local worker processes (default: the CPU count).
        ray_address: run on Ray instead (``auto``, ``ray://HOST:PORT`` or ``HOST:PORT``).
        seed: planner seed for every scene (default: each scene's own).
        plots: write the PNG plots of each plan.
        view: write each scene's 3-D view (scene.html).
        objective: ``planner.objective.type`` for every scene (default: each scene's own).
        debug: keep the traceback of a scene's unexpected error in its row.
        bag: write each plan's ROS 2 bag and trajectory.yaml.
        on_done: called with (row, scenes done, scenes in all) as each scene finishes.
        plan: the module-level function that plans one job in a worker (`plan_job`).

    Raises:
        PlannerError: no scene given, `workers` < 1, a bad Ray address, Ray missing or not
            reachable (exit code 2).
    """
    if not scenes:
        raise PlannerError("batch: expected at least one SCENE.yaml")
    if workers is not None and workers < 1:
        raise PlannerError(f"--workers: expected at least 1, got {workers}")
    if ray_address is not None:
        check_ray_address(ray_address)
        import_ray()  # a missing Ray, then an unreachable head: refused before any scene
        reach_ray_address(ray_address)
    out = _batch_folder(out)  # locked: one batch at a time in a folder
    try:
        _remove_old_results(out)
        options = SceneJob(-1, "", "", "", seed, plots, view, objective, debug, bag)
        result = _run(out, scenes, workers, ray_address, options, on_done, plan)
    finally:
        for folder in _scene_folders(out):  # a worker stopped by Ctrl-C leaves its lock file
            remove_stale_lock(folder)
        release_folder(out)
    return result


def _scene_folders(out: Path) -> list[Path]:
    try:
        return [p for p in out.iterdir() if p.is_dir() and not p.is_symlink()]
    except OSError:
        return []


def _remove_old_results(out: Path) -> None:
    """Remove an earlier batch's results.csv and results.json: from here on the folder holds
    this batch's scene folders, and a results table only once every scene is done."""
    for name in _RESERVED:
        try:
            (out / name).unlink(missing_ok=True)
        except OSError as exc:
            raise OutputError(
                f"--out: cannot remove the old {out / name}: {exc.strerror}", str(out / name)
            ) from None


def _run(
    out: Path,
    scenes: Sequence[str | Path],
    workers: int | None,
    ray_address: str | None,
    options: SceneJob,
    on_done: Callable[[SceneRow, int, int], None] | None,
    plan: Callable[[SceneJob], SceneRow],
) -> BatchResult:
    """Plan the scenes; `options` holds the options of every job (its other fields unused)."""
    jobs = [
        dataclasses.replace(
            options, index=i, scene=str(s), path=str(Path(s).resolve()), out_dir=str(out / name)
        )
        for i, (s, name) in enumerate(zip(scenes, folder_names(scenes), strict=True))
    ]
    rows: dict[int, SceneRow] = {}
    done = 0

    def finish(i: int, row: SceneRow) -> None:
        nonlocal done
        rows[i] = row
        done += 1
        if on_done is not None:
            on_done(row, done, len(jobs))

    todo: list[SceneJob] = []
    for job in jobs:
        bad = _check_input(job)
        if bad is None:
            todo.append(job)
        else:
            write_failure(bad, Path(job.out_dir))
            finish(job.index, bad)

    def collect(o: ItemOutcome) -> None:
        job = todo[o.index]
        row = o.value
        if o.error is not None:
            row = SceneRow(job.scene, Path(job.out_dir).name, Status.FAILED, reason=o.error)
            write_failure(row, Path(job.out_dir))
        finish(job.index, row)

    t0 = time.perf_counter()
    n_workers = None if ray_address else min(workers or default_workers(), max(len(todo), 1))
    run_items(
        plan,
        todo,
        workers=n_workers,
        ray_address=ray_address,
        initializer=init_worker,
        on_done=collect,
    )
    result = BatchResult(
        rows=tuple(rows[i] for i in range(len(jobs))),
        executor=f"ray {ray_address}" if ray_address else "local",
        workers=n_workers,
        wall_time_s=time.perf_counter() - t0,
    )
    write_results(result, out)
    return result


def _cell(value: Any) -> Any:
    if value is None:
        return ""
    if isinstance(value, tuple):
        return " ".join(str(v) for v in value)
    return value


def write_results(result: BatchResult, out: Path) -> None:
    """Write ``out/results.csv`` (CSV_COLUMNS; gc as ``1 1 -1``) and ``out/results.json``,
    together or not at all (`planner.app.outputs.atomic.AtomicFiles`).

    Raises:
        OutputError: they cannot be written (a full disk): neither is left.
    """
    with AtomicFiles(out, replaces=_RESERVED) as files:
        _write_tables(result, files.path("results.csv"), files.path("results.json"))
        files.commit()


def _write_tables(result: BatchResult, csv_path: Path, json_path: Path) -> None:
    with csv_path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(CSV_COLUMNS)
        for row in result.rows:
            d = row.to_dict()
            d["gc"] = row.gc
            w.writerow([_cell(d[c]) for c in CSV_COLUMNS])
    payload = {
        "scenes": [r.to_dict() for r in result.rows],
        "planned": sum(r.success for r in result.rows),
        "total": len(result.rows),
        "exit_code": result.exit_code,
        "executor": result.executor,
        "workers": result.workers,
        "wall_time_s": round(result.wall_time_s, 3),
    }
    json_path.write_text(json.dumps(payload, indent=2) + "\n")
