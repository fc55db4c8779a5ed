"""Sweep tasks: one (point, method) each, named by a hash of what it computes, written as a point
file in the work folder; running them on an engine with resume and progress.

Crash safety: every task writes its own netCDF file atomically into ``<output>.parts/`` as soon
as it finishes; the file name carries a hash of the task (scene, method, preset, seed, DSMC
settings, package version), so a rerun skips exactly the finished tasks and recomputes changed
ones.  A failed task is recorded (status 2 and the message) and the sweep goes on.

Continuation (default; ``continuation = false`` or ``--no-continuation`` turns it off): the
grid tasks are handed out in the order of :mod:`.schedule`, each starting from its parent
point's solution (:mod:`.continuation`); the other methods' tasks fill idle workers.
"""
from __future__ import annotations

import hashlib
import os
import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from ..engines import make_engine, run_task
from .assemble import assemble
from .model import Sweep, point_seed
from .schedule import Schedule

__all__ = ["work_folder", "make_tasks", "run_sweep", "SweepSummary"]


def _task_key(scene_json, method, preset, seed, dsmc) -> str:
    from .. import __version__
    spec = {"scene": json.loads(scene_json), "method": method, "version": __version__}
    if method == "grid":
        spec["preset"] = preset
    if method == "dsmc":
        spec.update(seed=seed, dsmc=dsmc)
    text = json.dumps(spec, sort_keys=True)
    return hashlib.sha1(text.encode()).hexdigest()[:12]


def work_folder(output) -> Path:
    """The work folder of a sweep writing ``output``: ``<output>.parts`` next to it."""
    output = Path(output)
    return output.with_name(output.name + ".parts")


def make_tasks(sw: Sweep, folder: Path) -> list:
    """One task dict per (point, method), with its point file path in ``folder``."""
    tasks = []
    for i in range(sw.n_points):
        scene = sw.point_scene(i)
        sj = scene.to_json()
        seed = point_seed(sw.seed, i)
        for m in sw.methods:
            key = _task_key(sj, m, sw.preset, seed, sw.dsmc)
            tasks.append({
                "index": i, "method": m, "scene": sj, "name": scene.name,
                "preset": sw.preset, "seed": seed, "particles": sw.dsmc.get("particles"),
                "time": sw.dsmc.get("time"),
                "path": str(folder / f"p{i:05d}-{m}-{key}.nc"),
                "attrs": {"sweep_name": sw.name, "sweep_point": i, "sweep_task_key": key,
                          "point_seed": seed,
                          "sweep_point_values": json.dumps(sw.point_values(i))},
            })
    return tasks


def _finished(path: str, retry_failed: bool) -> bool:
    if not os.path.isfile(path):
        return False
    if not retry_failed:
        return True
    try:
        from ..dataset import open_dataset
        return int(open_dataset(path)["status"].values) != 2
    except Exception:  # noqa: BLE001 - unreadable: recompute
        return False


class _TaskBar:
    """Tasks done and failed on the project's progress bar (:class:`kinetic.progress.Bar`)."""

    def __init__(self, total: int, enabled: bool):
        from ..progress import Bar
        self.bar, self.total, self.n, self.failed = Bar(total, enabled, label="  ", every=0.0), \
            total, 0, 0

    def update(self, failed: bool) -> None:
        self.n += 1
        self.failed += bool(failed)
        self.bar.update(self.n, f"{self.n}/{self.total} tasks, {self.failed} failed,")

    def close(self) -> None:
        if self.n:
            self.bar.close()


@dataclass
class SweepSummary:
    """Counts of a sweep run: computed (done), skipped (finished before), failed, wall time (s)."""

    total: int
    done: int
    skipped: int
    failed: int
    lost: int
    wall_time: float
    engine: str
    output: str = ""
    continuation: bool = False

    def __str__(self) -> str:
        s = (f"sweep: {self.total} tasks: {self.done} done, {self.skipped} skipped (finished "
             f"before), {self.failed} failed")
        if self.lost:
            s += f" ({self.lost} lost to a worker error; rerun to retry them)"
        s += f"; wall time {self.wall_time:.1f} s; engine {self.engine}"
        if self.continuation:
            s += "; continuation"
        if self.output:
            s += f"; wrote {self.output}"
        return s


def run_sweep(sw: Sweep, output, engine=None, progress: bool | None = None,
              retry_failed: bool = False, log=None, continuation: bool | None = None):
    """Run (or resume) sweep ``sw``; write the assembled dataset to ``output``.

    engine: an engine from :mod:`kinetic.engines` (default: process pool on all cores).
    continuation: each grid point starts from its neighbour's solution
    (:mod:`kinetic.sweep.schedule`; default: the sweep's ``continuation`` setting, on).
    Returns (dataset, SweepSummary).  Finished tasks in the work folder are skipped; stale
    temporary files of killed writers in it are removed.
    """
    t0 = time.perf_counter()
    output = Path(output)
    folder = work_folder(output)
    folder.mkdir(parents=True, exist_ok=True)
    from ..dataset import remove_stale_temporaries
    remove_stale_temporaries(folder)
    tasks = make_tasks(sw, folder)
    todo = [t for t in tasks if not _finished(t["path"], retry_failed)]
    skipped = len(tasks) - len(todo)
    own_engine = engine is None
    if engine is None:
        engine = make_engine("pool")
    cont = sw.continuation if continuation is None else bool(continuation)
    feed = Schedule(sw, todo, tasks, continuation=cont)
    bar = _TaskBar(len(todo), sys.stderr.isatty() if progress is None else progress)
    done = failed = lost = 0
    results: dict = {}
    try:
        for task, res, err in engine.run(run_task, feed):
            if res is not None and res.get("dataset") is not None:
                results[(task["index"], task["method"])] = res.pop("dataset")
            if err is not None:
                lost += 1
                failed += 1
                if log:
                    log(f"task {task['index']} ({task['method']}) lost: {err}")
            else:
                done += 1
                failed += res["status"] == 2
            bar.update(err is not None or res["status"] == 2)
    finally:
        bar.close()
        if own_engine:
            engine.close()
    ds = assemble(sw, tasks, results)
    from ..dataset import write_dataset
    write_dataset(ds, output)
    summ = SweepSummary(total=len(tasks), done=done, skipped=skipped, failed=failed, lost=lost,
                        wall_time=time.perf_counter() - t0, engine=engine.describe(),
                        output=str(output), continuation=cont and feed.used_continuation)
    return ds, summ
